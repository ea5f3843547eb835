"""The trainer's life cycle through `herd.train.train`: stop part way, run again, resume, finish.

A stopped run is started again on the same folder (what re-running the same command does); it must
resume from its own checkpoint with counters that continue, and end where an uninterrupted run ends.
`run.max_wall_minutes=1e-9` stops a run at its first chance: the first episode end with one env,
the first collected batch with parallel envs.
"""

from pathlib import Path

import pytest
import torch

from herd.io.checkpoint import load_checkpoint, resolve_checkpoint

STOP_NOW = "run.max_wall_minutes=1e-9"  # a resume-free key: the rerun may drop it

# One env: 8 warm-up steps, then 20 learning steps; no periodic checkpoint, only the final save.
WARM_UP, STEPS = 8, 20
EPS_INIT, EPS_END, EPS_STEPS = 0.9, 0.1, 40  # eps_init != 1.0, so the warm-up value is recognisable
SINGLE = (
    f"trainer.learning_starts={WARM_UP}",
    f"trainer.total_steps={STEPS}",
    "run.checkpoint_every=1000",
    f"trainer.eps_init={EPS_INIT}",
    f"trainer.eps_end={EPS_END}",
    f"trainer.eps_steps={EPS_STEPS}",
)


def _train(cfg, run_dir: Path) -> dict:
    from herd.train import train

    return train(cfg, run_dir)


def _last_state(run_dir: Path) -> dict:
    return load_checkpoint(resolve_checkpoint(run_dir))[0]


def _counters(result: dict) -> dict:
    return {key: result[key] for key in ("frames", "updates", "episodes")}


@pytest.fixture(scope="module")
def uninterrupted(tiny_config, one_torch_thread, tmp_path_factory) -> tuple[Path, dict]:
    run_dir = tmp_path_factory.mktemp("uninterrupted")
    return run_dir, _train(tiny_config(*SINGLE), run_dir)


@pytest.fixture(scope="module")
def wall_stopped(tiny_config, one_torch_thread, tmp_path_factory) -> tuple[Path, dict, dict, dict]:
    """(run folder, the stopped run's result, its checkpoint's state, the rerun's result)."""
    run_dir = tmp_path_factory.mktemp("wall_stopped")
    stopped = _train(tiny_config(*SINGLE, STOP_NOW), run_dir)
    state = _last_state(run_dir)
    rerun = _train(tiny_config(*SINGLE), run_dir)
    return run_dir, stopped, state, rerun


def test_a_wall_limit_stops_with_a_checkpoint_and_the_rerun_finishes_as_if_uninterrupted(wall_stopped, uninterrupted):
    run_dir, stopped, state, rerun = wall_stopped
    target = WARM_UP + STEPS
    assert not stopped["finished"] and stopped["resumed_from"] is None
    assert stopped["episodes"] == 1 and 0 < stopped["frames"] < target  # stopped at the first episode end
    assert state["counters"] == _counters(stopped)  # ... with a checkpoint of where it stopped

    assert rerun["finished"] and rerun["resumed_from"] == str(run_dir / "checkpoints" / f"step_{stopped['frames']:08d}")
    assert rerun["frames"] == target and rerun["updates"] == STEPS  # one update per step after the warm-up
    assert _counters(rerun) == _counters(uninterrupted[1]) == _last_state(run_dir)["counters"]
    want, got = _last_state(uninterrupted[0])["qnet"], _last_state(run_dir)["qnet"]
    assert want.keys() == got.keys() and all(torch.equal(want[k], got[k]) for k in want)  # the same run


def _annealed(frames: int) -> float:
    """Epsilon after `frames` env steps: eps_init through the warm-up, then linear to eps_end."""
    return max(EPS_END, EPS_INIT - (EPS_INIT - EPS_END) * max(0, frames - WARM_UP) / EPS_STEPS)


def test_epsilon_stays_at_eps_init_through_the_warm_up_and_anneals_only_after_it(
    wall_stopped, uninterrupted, logged_scalar
):
    run_dir, stopped, state, _ = wall_stopped
    assert stopped["frames"] <= WARM_UP, "the stop should fall in the warm-up for this test"
    assert float(state["egreedy"]["eps"]) == pytest.approx(EPS_INIT, abs=1e-6)  # not annealed in the warm-up
    for folder in (uninterrupted[0], run_dir):  # straight through, and stopped in the warm-up then resumed
        rows = [(step, eps) for step, eps in logged_scalar(folder, "train/epsilon") if step > WARM_UP]
        assert [step for step, _ in rows] == list(range(WARM_UP + 1, WARM_UP + STEPS + 1))
        for step, eps in rows:
            assert eps == pytest.approx(_annealed(step), abs=1e-5), (folder.name, step)
        final = float(_last_state(folder)["egreedy"]["eps"])
        assert final == pytest.approx(_annealed(WARM_UP + STEPS), abs=1e-5) and final > EPS_END


def _saved_buffer(folder: Path):
    from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

    from herd.training.replay_files import load_replay

    buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(64))
    load_replay(buffer, folder / "buffer")  # herd's compressed format (herd.training.replay_files)
    return buffer


def test_two_parallel_envs_train_stop_and_resume_to_the_target(tiny_config, logged_scalar, one_torch_thread, tmp_path):
    # No warm-up: the first batch (one step of each worker) already learns, so the stop checkpoints
    # optimizer state and updates as well as frames.
    overrides = ("run.num_envs=2", "trainer.learning_starts=0", "trainer.total_steps=10")
    overrides += ("run.checkpoint_every=1000", "trainer.eps_init=1.0", "trainer.eps_end=0.0", "trainer.eps_steps=40")
    stopped = _train(tiny_config(*overrides, STOP_NOW), tmp_path)
    assert not stopped["finished"] and stopped["frames"] == 2 and stopped["updates"] == 2  # one batch of 2 workers
    state = _last_state(tmp_path)
    assert state["counters"] == _counters(stopped) and state["optimizer"]["state"]  # SGD momentum is saved
    first = _saved_buffer(resolve_checkpoint(tmp_path))
    assert len(first) == 2  # two first steps in two rooms, not two steps of one env in one room:
    assert not torch.equal(first[1]["observation"], first[0]["next", "observation"])

    rerun = _train(tiny_config(*overrides), tmp_path)
    assert rerun["finished"] and rerun["resumed_from"] == str(tmp_path / "checkpoints" / "step_00000002")
    assert rerun["frames"] == 10 and rerun["updates"] - stopped["updates"] == rerun["frames"] - stopped["frames"]
    assert rerun["episodes"] >= stopped["episodes"] and _last_state(tmp_path)["counters"] == _counters(rerun)
    # the resumed run refilled the replay buffer it saved, not an empty one: all 10 transitions are in it
    assert logged_scalar(tmp_path, "train/buffer_size")[-1] == (10, 10.0)
    # ... and epsilon went on from where it stopped: 10 annealing steps of 1/40, not 8
    assert float(_last_state(tmp_path)["egreedy"]["eps"]) == pytest.approx(1.0 - 10 / 40, abs=1e-5)
