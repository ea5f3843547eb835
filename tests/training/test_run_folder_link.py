"""`runs/<name>/latest` names the newest run folder and is replaced, never left half-made."""

import os

from herd.train import link_latest


def test_latest_points_at_the_newest_run_folder_and_is_relative(tmp_path):
    first, second = tmp_path / "sam" / "seed=0", tmp_path / "sam" / "seed=1"
    first.mkdir(parents=True)
    second.mkdir()
    link = link_latest(first)
    assert link == tmp_path / "sam" / "latest" and link.resolve() == first.resolve()
    assert link_latest(second).resolve() == second.resolve()
    assert os.readlink(link) == "seed=1"  # relative: the runs tree can move
    assert sorted(p.name for p in (tmp_path / "sam").iterdir()) == ["latest", "seed=0", "seed=1"]
