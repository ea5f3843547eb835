import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch

from herd.io.checkpoint import (
    Checkpointer,
    CheckpointError,
    config_differences,
    load_checkpoint,
    resolve_checkpoint,
    rng_state,
    set_rng_state,
)

CONFIG = {
    "trainer": {"lr": 0.01},
    "run": {"progress_bar": True},
    "qnet": {"name": "lite"},
    "logger": {"backend": "csv"},
}


class FakeBuffer:
    def dumps(self, path):
        path.mkdir()
        (path / "meta.json").write_text("{}")
        (path / "prefetch.pkl").write_bytes(b"\x80\x04N.")  # TorchRL writes one; herd must drop it


def test_save_writes_numbered_folders_a_last_pointer_and_keeps_the_buffer_in_the_latest_only(tmp_path):
    ckpt = Checkpointer(tmp_path, keep=2)
    for step in (10, 20, 30):
        ckpt.save(step, {"w": torch.full((2,), float(step))}, CONFIG, FakeBuffer())
    assert sorted(p.name for p in tmp_path.glob("step_*")) == ["step_00000020", "step_00000030"]
    assert (tmp_path / "last").is_symlink() and os.readlink(tmp_path / "last") == "step_00000030"  # relative
    assert (tmp_path / "step_00000030" / "buffer").is_dir()
    assert not (tmp_path / "step_00000020" / "buffer").exists()
    assert not (tmp_path / "step_00000030" / "buffer" / "prefetch.pkl").exists()
    state, config = load_checkpoint(resolve_checkpoint(tmp_path), expected_config=CONFIG)
    assert torch.equal(state["w"], torch.full((2,), 30.0)) and config == CONFIG


def test_an_unfinished_write_never_becomes_last(tmp_path):
    ckpt = Checkpointer(tmp_path)
    ckpt.save(5, {"w": torch.zeros(1)}, CONFIG)
    (tmp_path / ".tmp_step_00000009").mkdir()  # a save killed half-way
    assert ckpt.latest().name == "step_00000005"


def test_corrupt_state_gives_one_clear_error(tmp_path):
    folder = Checkpointer(tmp_path).save(1, {"w": torch.zeros(3)}, CONFIG)
    (folder / "state.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="corrupt"):
        load_checkpoint(folder)


def test_pickled_objects_are_refused(tmp_path):
    folder = Checkpointer(tmp_path).save(1, {"w": torch.zeros(3)}, CONFIG)
    torch.save({"w": Path("anything")}, folder / "state.pt")  # an arbitrary class: needs unpickling
    with pytest.raises(CheckpointError, match="corrupt or not a herd checkpoint"):
        load_checkpoint(folder)


def test_another_config_is_named_in_the_error_but_free_keys_may_change(tmp_path):
    folder = Checkpointer(tmp_path).save(1, {"w": torch.zeros(1)}, CONFIG)
    other = json.loads(json.dumps(CONFIG))
    other["logger"]["backend"] = "none"
    other["run"]["progress_bar"] = False
    load_checkpoint(folder, expected_config=other)  # logging and the bar do not change the run
    other["trainer"]["lr"] = 0.1
    with pytest.raises(CheckpointError, match="trainer.lr: 0.01 -> 0.1"):
        load_checkpoint(folder, expected_config=other)
    assert config_differences(CONFIG, CONFIG) == []


def test_the_keys_free_on_resume_are_the_ones_left_out_of_the_run_folder_name(tmp_path):
    from herd.io.checkpoint import run_free_keys

    yaml_file = tmp_path / "config.yaml"
    yaml_file.write_text("hydra:\n  job:\n    config:\n      override_dirname:\n        exclude_keys: [a, b.c]\n")
    assert run_free_keys(yaml_file) == ("a", "b.c")
    # the real list: every key conf/config.yaml leaves out of the run name may change on resume
    saved = {"eval": {"layouts": ["small_empty"], "episodes": 20}, "run": {"threads": 0}, "trainer": {"lr": 0.01}}
    resumed = {"eval": {"layouts": ["large_columns"], "episodes": 5}, "run": {"threads": 1}, "trainer": {"lr": 0.01}}
    assert config_differences(saved, resumed) == []
    resumed["trainer"]["lr"] = 0.1
    assert config_differences(saved, resumed) == ["trainer.lr: 0.01 -> 0.1"]


def test_missing_checkpoint_is_a_clear_error(tmp_path):
    with pytest.raises(CheckpointError, match="no checkpoint found"):
        resolve_checkpoint(tmp_path)


def test_rng_states_round_trip_through_a_weights_only_file(tmp_path):
    torch.manual_seed(3)
    np.random.seed(3)
    saved = rng_state()
    torch.save(saved, tmp_path / "rng.pt")
    want = (torch.rand(3), np.random.rand(3))
    set_rng_state(torch.load(tmp_path / "rng.pt", weights_only=True))
    assert torch.equal(torch.rand(3), want[0]) and np.array_equal(np.random.rand(3), want[1])


SCORE = {"step": 10, "boxes": 2.0, "distance": 5.0, "episodes": 1, "layouts": ["small_empty"], "eval_seed": 1000}


def test_best_is_never_pruned_nor_taken_for_last(tmp_path):
    ckpt = Checkpointer(tmp_path, keep=2)
    ckpt.save(10, {"w": torch.zeros(1)}, CONFIG, FakeBuffer())
    ckpt.save_best({"w": torch.full((1,), 10.0)}, CONFIG, SCORE)
    for step in (20, 30, 40):
        ckpt.save(step, {"w": torch.full((1,), float(step))}, CONFIG, FakeBuffer())
    assert sorted(p.name for p in tmp_path.glob("step_*")) == ["step_00000030", "step_00000040"]
    assert ckpt.latest().name == "step_00000040"
    best = ckpt.best()
    assert sorted(p.name for p in best.iterdir()) == ["config.json", "score.json", "state.pt"]  # no buffer
    assert ckpt.best_score(expected_config=CONFIG) == SCORE
    assert resolve_checkpoint(best) == best
    assert torch.equal(load_checkpoint(best, expected_config=CONFIG)[0]["w"], torch.full((1,), 10.0))


def test_best_is_replaced_whole_and_a_killed_swap_keeps_the_previous_best(tmp_path):
    ckpt = Checkpointer(tmp_path)
    ckpt.save_best({"w": torch.zeros(1)}, CONFIG, SCORE)
    ckpt.save_best({"w": torch.ones(1)}, CONFIG, {**SCORE, "step": 20, "boxes": 3.0})
    assert ckpt.best_score()["step"] == 20 and not list(tmp_path.glob(".*"))
    (tmp_path / "best").rename(tmp_path / ".old_best")  # killed between the swap's two renames
    assert ckpt.best_score()["step"] == 20
    other = {**CONFIG, "trainer": {**CONFIG["trainer"], "lr": 0.5}}
    with pytest.raises(CheckpointError, match="trainer.lr"):
        ckpt.best_score(expected_config=other)


# --- a kill at any moment leaves a run that resumes from its newest intact checkpoint ------------------
def _two_steps(root: Path) -> Checkpointer:
    ckpt = Checkpointer(root)
    for step in (10, 20):
        ckpt.save(step, {"w": torch.full((1,), float(step))}, CONFIG, FakeBuffer())
    return ckpt


def _truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[:20])


@pytest.mark.parametrize(
    "kill_state",
    ["last names a missing folder", "truncated state.pt", "truncated config.json", "no last, a leftover .tmp"],
)
def test_latest_falls_back_to_the_newest_intact_checkpoint(kill_state, tmp_path, caplog):
    ckpt = _two_steps(tmp_path)
    newest = tmp_path / "step_00000020"
    if kill_state == "last names a missing folder":
        shutil.rmtree(newest)
    elif kill_state == "truncated state.pt":
        _truncate(newest / "state.pt")
    elif kill_state == "truncated config.json":
        _truncate(newest / "config.json")
    else:  # killed while writing step 30, before its rename, and the pointer lost
        (tmp_path / ".tmp_step_00000030").mkdir()
        (tmp_path / ".tmp_step_00000030" / "state.pt").write_bytes(b"half")
        (tmp_path / "last").unlink()
        newest = None
    with caplog.at_level("WARNING", logger="herd.io.checkpoint"):
        found = ckpt.latest()
    want = "step_00000010" if newest is not None else "step_00000020"
    assert found.name == want and load_checkpoint(found)[0]["w"].item() == float(want[-2:])
    (record,) = [r for r in caplog.records if r.levelname == "WARNING"]
    assert f"using {want}, the newest intact" in record.getMessage() and "\n" not in record.getMessage()
    assert resolve_checkpoint(tmp_path) == found  # herd.evaluate <run> takes the same one


def test_a_text_last_pointer_of_older_runs_is_still_read(tmp_path, caplog):
    ckpt = _two_steps(tmp_path)
    (tmp_path / "last").unlink()
    (tmp_path / "last").write_text("step_00000010\n")  # how runs before the symlink named their latest
    with caplog.at_level("WARNING", logger="herd.io.checkpoint"):
        assert ckpt.latest().name == "step_00000020"  # newer and intact: taken, with the usual warning
    assert "`last` names step_00000010" in caplog.text
    assert resolve_checkpoint(tmp_path / "last").name == "step_00000020"
    ckpt.save(30, {"w": torch.full((1,), 30.0)}, CONFIG, FakeBuffer())  # the next save makes it a symlink
    assert os.readlink(tmp_path / "last") == "step_00000030"


def test_last_resolves_to_the_step_folder_it_points_to(tmp_path):
    _two_steps(tmp_path)
    assert resolve_checkpoint(tmp_path / "last") == tmp_path / "step_00000020"  # named as the step, not `last`


def test_no_intact_checkpoint_is_one_clear_error(tmp_path):
    ckpt = _two_steps(tmp_path)
    for step in (10, 20):
        _truncate(tmp_path / f"step_000000{step}" / "state.pt")
    with pytest.raises(CheckpointError, match="no intact checkpoint"):
        ckpt.latest()
    assert Checkpointer(tmp_path / "fresh").latest() is None  # a new run starts from scratch


def test_saving_a_step_again_never_destroys_its_only_good_copy(tmp_path, monkeypatch):
    ckpt = _two_steps(tmp_path)
    from herd.io import checkpoint

    real_replace = os.replace

    def killed_before_the_new_copy_goes_in(src, dst):
        if Path(src).name == ".tmp_step_00000020":
            raise KeyboardInterrupt  # stands in for SIGKILL at that moment
        real_replace(src, dst)

    monkeypatch.setattr(checkpoint.os, "replace", killed_before_the_new_copy_goes_in)
    with pytest.raises(KeyboardInterrupt):
        ckpt.save(20, {"w": torch.full((1,), 99.0)}, CONFIG, FakeBuffer())
    monkeypatch.setattr(checkpoint.os, "replace", real_replace)
    found = ckpt.latest()
    assert load_checkpoint(found)[0]["w"].item() == 20.0  # the previous copy of step 20
    assert (found / "buffer").is_dir()
    ckpt.save(20, {"w": torch.full((1,), 21.0)}, CONFIG, FakeBuffer())  # the next save tidies up
    assert load_checkpoint(ckpt.latest())[0]["w"].item() == 21.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["last", "step_00000010", "step_00000020"]
