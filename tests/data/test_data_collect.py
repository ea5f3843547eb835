"""herd.collect with a fake world and demonstrator: counts, reproducibility, append, interruption, the CLI."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from data_fakes import FakeWorld
from hydra import compose, initialize_config_dir

from herd.collect import collect, drop_reason, run
from herd.data.storage import DemoStorage

CONF = str(Path(__file__).resolve().parents[2] / "conf")


def _arrays(path) -> dict[str, np.ndarray]:
    return {k: v.numpy() for k, v in DemoStorage.open(path).read().items()}


def test_kept_and_dropped_drives_are_counted_and_stored(tmp_path, fake_demonstrator):
    result = collect(tmp_path / "ds", episodes=60, seed=0, **fake_demonstrator)
    assert result.kept + sum(result.dropped.values()) == 60
    assert result.dropped["too_short"] and result.dropped["too_long"] and result.dropped["unreached"]
    storage = DemoStorage.open(tmp_path / "ds")
    assert len(storage) == result.kept == result.stored
    n = storage.read(["num_points"])["num_points"]
    assert ((n >= 3) & (n <= 32)).all()
    meta = storage.metadata(0)
    assert meta["source"] == "fake" and meta["settings"] == {"fail_at": None} and meta["seed"] == 0
    assert result.info_means["path_length"] > 0 and "kept" in result.line()


def test_same_seed_same_dataset_and_another_seed_another(tmp_path, fake_demonstrator):
    for name, seed in (("a", 4), ("b", 4), ("c", 5)):
        collect(tmp_path / name, episodes=20, seed=seed, **fake_demonstrator)
    a, b, c = (_arrays(tmp_path / n) for n in "abc")
    for k in a:
        if k != "run":
            assert np.array_equal(a[k], b[k]), k
    assert not np.array_equal(a["world_seed"], c["world_seed"])


def test_running_again_appends_new_rooms(tmp_path, fake_demonstrator):
    first = collect(tmp_path / "ds", episodes=15, seed=0, **fake_demonstrator)
    before = _arrays(tmp_path / "ds")
    second = collect(tmp_path / "ds", episodes=15, seed=0, **fake_demonstrator)
    after = _arrays(tmp_path / "ds")
    assert second.stored == first.kept + second.kept and second.run == 1
    for k, v in before.items():
        assert np.array_equal(after[k][: first.kept], v), k
    assert after["world_seed"][first.kept] != before["world_seed"][0]  # not the same rooms again
    assert set(after["run"][first.kept :]) == {1}


def test_rooms_are_reset_after_drives_per_reset_or_when_their_episode_ends(tmp_path, fake_demonstrator):
    worlds = []

    def world_factory(cfg):
        worlds.append(FakeWorld(episode_drives=7))
        return worlds[-1]

    args = {**fake_demonstrator, "world_factory": world_factory}
    collect(tmp_path / "a", episodes=20, drives_per_reset=5, **args)
    assert len(worlds[-1].resets) == 4  # 5 drives per room
    collect(tmp_path / "b", episodes=20, drives_per_reset=None, **args)
    assert len(worlds[-1].resets) == 3  # the fake room's episode ends after 7 drives
    drive_index = _arrays(tmp_path / "b")["drive_index"]
    assert drive_index.max() <= 6


@pytest.mark.parametrize("error", [KeyboardInterrupt, RuntimeError])
def test_an_interrupted_collection_keeps_every_finished_demonstration(tmp_path, fake_demonstrator, monkeypatch, error):
    full = collect(tmp_path / "full", episodes=30, seed=2, **fake_demonstrator)
    from data_fakes import FakeDemonstrator

    from herd.collect import DEMONSTRATORS

    monkeypatch.setitem(DEMONSTRATORS, "fake", lambda **kw: FakeDemonstrator(fail_at=17, error=error, **kw))
    if error is KeyboardInterrupt:
        result = collect(tmp_path / "cut", episodes=30, seed=2, **fake_demonstrator)
        assert result.interrupted and "interrupted" in result.line()
    else:
        with pytest.raises(RuntimeError):
            collect(tmp_path / "cut", episodes=30, seed=2, **fake_demonstrator)
    cut, whole = _arrays(tmp_path / "cut"), _arrays(tmp_path / "full")
    n = len(cut["path"])
    assert 0 < n < full.kept
    assert n == (whole["drive_index"] < 17).sum()  # every drive kept before the 18th (one room here)
    for k in ("path", "mask", "state", "goal", "world_seed", "drive_index"):
        assert np.array_equal(cut[k], whole[k][:n]), k
    # a later run appends after them
    monkeypatch.setitem(DEMONSTRATORS, "fake", FakeDemonstrator)
    more = collect(tmp_path / "cut", episodes=5, seed=2, **fake_demonstrator)
    assert more.stored == n + more.kept


def _compose(*overrides: str):
    with initialize_config_dir(version_base="1.3", config_dir=CONF):
        return compose("collect", overrides=list(overrides))


def test_config_defaults_are_the_reference_collection():
    cfg = _compose("out=x")
    assert cfg.demonstrator == "scripted" and cfg.episodes == 1000 and cfg.seed == 0
    assert cfg.env.layout == "large_empty" and cfg.env.inactivity_cutoff == 10000
    assert cfg.checkpoint is None and cfg.epsilon == 0.1


def test_the_command_collects_and_reports(tmp_path, fake_demonstrator, capsys):
    factories = {k: fake_demonstrator[k] for k in ("world_factory", "goal_source_factory")}
    cfg = _compose("demonstrator=fake", "episodes=12", f"out={tmp_path / 'ds'}", "seed=3", "progress_bar=false")
    assert run(cfg, **factories) == 0
    out = capsys.readouterr().out
    assert "of 12 drives kept" in out and str(tmp_path / "ds") in out
    assert DemoStorage.open(tmp_path / "ds").meta["runs"][0]["world_config"]["inactivity_cutoff"] == 10000


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["demonstrator=nobody", "out=OUT"], "unknown demonstrator 'nobody'"),
        (["demonstrator=fake"], "out=<folder> is required"),
        (["demonstrator=fake", "episodes=0", "out=OUT"], "episodes must be at least 1"),
        (["demonstrator=fake", "checkpoint=/no/such/folder", "out=OUT"], "checkpoint /no/such/folder does not exist"),
        (["demonstrator=fake", "env.layout=nowhere", "out=OUT"], "unknown layout"),
    ],
)
def test_bad_arguments_give_one_error_line_and_write_nothing(tmp_path, fake_demonstrator, capsys, overrides, message):
    factories = {k: fake_demonstrator[k] for k in ("world_factory", "goal_source_factory")}
    overrides = [o.replace("OUT", str(tmp_path / "ds")) for o in overrides]
    assert run(_compose(*overrides), **factories) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not (tmp_path / "ds").exists()


def test_a_damaged_out_is_reported_not_overwritten(tmp_path, fake_demonstrator, capsys):
    collect(tmp_path / "ds", episodes=10, **fake_demonstrator)
    (tmp_path / "ds" / "meta.json").write_text("{")
    factories = {k: fake_demonstrator[k] for k in ("world_factory", "goal_source_factory")}
    assert run(_compose("demonstrator=fake", f"out={tmp_path / 'ds'}"), **factories) == 1
    assert "meta.json is corrupt" in capsys.readouterr().err
    assert (tmp_path / "ds" / "meta.json").read_text() == "{"


def test_drop_reasons():
    rng = np.random.default_rng(0)
    from data_fakes import random_drive

    assert drop_reason(None, False) == "discarded"
    assert drop_reason(random_drive(rng, n=2), False) == "too_short"
    assert drop_reason(random_drive(rng, n=33), False) == "too_long"
    assert drop_reason(random_drive(rng, n=5, reached=False), False) == "unreached"
    assert drop_reason(random_drive(rng, n=5, reached=False), True) is None
    assert drop_reason(random_drive(rng, n=5), False) is None


def test_overhead_is_stored_when_asked_for(tmp_path, fake_demonstrator):
    result = collect(tmp_path / "ds", episodes=8, overhead=True, **fake_demonstrator)
    data = DemoStorage.open(tmp_path / "ds").read(["overhead", "mask"])
    assert data["overhead"].shape == (result.kept, 32, 96, 96) and data["overhead"].dtype == torch.uint8
    assert data["overhead"][data["mask"]].float().mean() > 50  # the fake's random frames, not zeros


def test_a_failure_while_building_writes_nothing(tmp_path, fake_demonstrator):
    def broken_goals(*args):
        raise ValueError("no such checkpoint policy")

    with pytest.raises(ValueError, match="no such checkpoint"):
        collect(tmp_path / "ds", episodes=3, **{**fake_demonstrator, "goal_source_factory": broken_goals})
    assert not (tmp_path / "ds").exists()
    collect(tmp_path / "ds", episodes=3, **fake_demonstrator)
    before = {p: p.read_bytes() for p in (tmp_path / "ds").rglob("*") if p.is_file()}
    with pytest.raises(ValueError, match="settings.overhead"):
        collect(tmp_path / "ds", episodes=3, settings={"overhead": True}, **fake_demonstrator)
    assert before == {p: p.read_bytes() for p in (tmp_path / "ds").rglob("*") if p.is_file()}
