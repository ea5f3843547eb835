"""herd.evaluation.shipped: the shipped checkpoints copied into a run folder of one's own, never read back from
experiments/ once copied; a copy is kept while its source is unchanged and made again when it changes."""

import json
import shutil

import pytest

from herd.evaluation import shipped


def test_every_shipped_checkpoint_is_in_the_repository():
    assert shipped.missing() == []


def test_the_copies_point_at_each_other_not_at_experiments(tmp_path):
    runs = shipped.copy_shipped(tmp_path / "shipped")
    assert set(runs) == {"sam", "herd", "diffusion"}
    for name, run_dir in runs.items():
        best = shipped.checkpoint_folder(run_dir)
        assert {p.name for p in best.iterdir()} == set(shipped.FILES), name
    herd = json.loads((shipped.checkpoint_folder(runs["herd"]) / "config.json").read_text())
    assert herd["policy"]["checkpoints"]["diffusion"] == str(shipped.checkpoint_folder(runs["diffusion"]).resolve())
    assert herd["trainer"]["init_qnet"] == ""  # trained from scratch in large rooms, as the paper's HeRD
    for run_dir in runs.values():
        assert "experiments/" not in (shipped.checkpoint_folder(run_dir) / "config.json").read_text()
    assert "best at step 30,024" in shipped.footnote(runs) and "best at step 40,165" in shipped.footnote(runs)


def fake_repo(root, payload: bytes):
    """A repository with the three shipped checkpoints as small files (a HeRD config naming its diffusion)."""
    for s in shipped.SHIPPED:
        folder = root / s.source
        folder.mkdir(parents=True)
        (folder / "state.pt").write_bytes(payload)
        (folder / "score.json").write_text('{"step": 7}')
        config = {"policy": {"checkpoints": {"diffusion": shipped.DIFFUSION.source}}} if s is shipped.HERD else {}
        (folder / "config.json").write_text(json.dumps(config))
    return root


def test_a_copy_is_kept_with_its_evaluations_until_its_source_changes(tmp_path):
    repo = fake_repo(tmp_path / "repo", b"one")
    dest = tmp_path / "out"
    runs = shipped.copy_shipped(dest, repo)
    evaluation = runs["herd"] / "eval" / "best_step_00000007"
    evaluation.mkdir(parents=True)
    shipped.copy_shipped(dest, repo)
    assert evaluation.is_dir()  # unchanged source: copy and evaluation kept

    (repo / shipped.HERD.source / "state.pt").write_bytes(b"two")
    shipped.copy_shipped(dest, repo)
    assert not evaluation.exists()  # another checkpoint: its old evaluation is not its own
    assert (shipped.checkpoint_folder(runs["herd"]) / "state.pt").read_bytes() == b"two"
    assert (shipped.checkpoint_folder(runs["sam"]) / "state.pt").read_bytes() == b"one"


def test_a_missing_source_is_named_before_anything_is_copied(tmp_path):
    repo = fake_repo(tmp_path / "repo", b"one")
    shutil.rmtree(repo / shipped.DIFFUSION.source)
    assert shipped.missing(repo) == [shipped.DIFFUSION.source]
    with pytest.raises(FileNotFoundError, match="diffusion_paths"):
        shipped.copy_shipped(tmp_path / "out", repo)
    assert not (tmp_path / "out").exists()
