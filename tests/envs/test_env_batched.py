"""SerialEnv / ParallelEnv: specs, partial resets, done handling, seeding and worker errors."""

from __future__ import annotations

import functools
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import torch
from torchrl._utils import seed_generator
from torchrl.envs import ParallelEnv, SerialEnv
from torchrl.envs.utils import check_env_specs

from herd.envs import LAYOUTS, make_env, make_parallel_env
from herd.world import BoxDeliveryWorld

ROOT = Path(__file__).resolve().parents[2]


def _serial(n: int, layout: str = "small_columns", **kw) -> SerialEnv:
    return SerialEnv(n, functools.partial(make_env, layout, **kw))


@pytest.mark.parametrize("layout", LAYOUTS)
def test_check_env_specs_serial_and_parallel(layout):
    serial = _serial(2, layout, low_level="herd" if layout == "small_columns" else "spfa")
    check_env_specs(serial, seed=0)
    serial.close()
    parallel = make_parallel_env(
        2, layout, low_level="herd" if layout == "large_columns" else "spfa", mp_start_method="fork"
    )
    try:
        check_env_specs(parallel, seed=0)
    finally:
        parallel.close()


def test_plain_torchrl_parallel_env_works_too():
    plain = ParallelEnv(2, functools.partial(make_env, "small_empty", low_level="diffusion"), mp_start_method="fork")
    try:
        check_env_specs(plain, seed=0)
    finally:
        plain.close()


def test_same_seed_same_rollout_serial_and_parallel(fixed_actions):
    serial = _serial(2)
    serial.set_seed(11)
    a = serial.rollout(6, policy=fixed_actions(5), break_when_any_done=False)
    serial.close()
    parallel = make_parallel_env(2, "small_columns", seed=11, mp_start_method="fork")
    try:
        b = parallel.rollout(6, policy=fixed_actions(5), break_when_any_done=False)
    finally:
        parallel.close()
    for key in ("observation", "state", "reward", "robot_distance", "boxes_total"):
        assert torch.equal(a["next", key], b["next", key]), key
    assert not torch.equal(a["observation"][0, 0], a["observation"][1, 0])  # each worker its own seed


def test_seed_chain_gives_each_worker_its_own_seed():
    serial = _serial(2)
    serial.set_seed(11)
    first = serial.reset()
    serial.close()
    for i, seed in enumerate((11, seed_generator(11))):
        world = BoxDeliveryWorld({"layout": "small_columns"})
        assert torch.equal(first["observation"][i], torch.from_numpy(world.reset(seed)["observation"]))


def test_partial_reset_resets_only_the_masked_sub_env(fixed_actions):
    for env in (_serial(2), make_parallel_env(2, "small_columns", mp_start_method="fork")):
        try:
            env.set_seed(3)
            td = env.reset()
            td = fixed_actions(0)(td)
            td = env.step(td)["next"].clone()
            before = td.clone()
            td["_reset"] = torch.tensor([[True], [False]])
            out = env.reset(td)  # may write into td: compare with the copy
            assert torch.equal(out["observation"][1], before["observation"][1])  # kept
            assert torch.equal(out["robot_pose"][1], before["robot_pose"][1])
            assert not torch.equal(out["robot_pose"][0], before["robot_pose"][0])  # a new episode
            assert out["robot_distance"][0].item() == 0  # step outputs zeroed for the new episode
            assert out["robot_distance"][1].item() == before["robot_distance"][1].item() > 0
        finally:
            env.close()


def test_rollout_with_and_without_break_when_any_done(fixed_actions):
    env = make_env("small_empty", seed=0, inactivity_cutoff=3)  # an episode ends after 3 idle steps
    short = env.rollout(10, policy=fixed_actions(1))
    assert short.shape[0] < 10 and short["next", "done"][-1].item()  # stopped at the first done
    assert not short["next", "done"][:-1].any()
    full = env.rollout(10, policy=fixed_actions(1), break_when_any_done=False)
    assert full.shape == (10,)
    done = full["next", "done"].squeeze(-1)
    assert done.sum() >= 2  # the env reset itself and went on
    after = torch.nonzero(done).squeeze(-1)[0] + 1
    assert full["boxes_total"][after].item() == 0 and full["robot_distance"][after].item() == 0

    batched = _serial(2, layout="small_empty", inactivity_cutoff=3)
    out = batched.rollout(7, policy=fixed_actions(1), break_when_any_done=False)
    assert out.shape == (2, 7) and (out["next", "done"].sum(dim=1) >= 1).all()  # each sub-env went on alone
    batched.close()


WORKER_ERRORS = textwrap.dedent(
    """
    import json, torch
    from herd.envs import make_parallel_env

    def attempt(env, td):
        try:
            env.step(td)
        except Exception as err:
            return {"type": type(err).__name__, "message": str(err)}
        finally:
            env.close()
        return None

    env = make_parallel_env(2, "small_empty", seed=0, mp_start_method="fork")
    td = env.reset()
    td["action"] = torch.tensor([10, 9216])
    print(json.dumps(attempt(env, td)))
    # a step with a path, then one without: the workers must not reuse the old path from shared memory
    env = make_parallel_env(2, "small_empty", seed=0, low_level="diffusion", mp_start_method="fork")
    td = env.reset()
    pose = td["robot_pose"]
    td["action"] = torch.tensor([10, 20])
    td["waypoints"] = torch.zeros(2, 32, 2)
    td["waypoints"][:, 0] = pose[:, :2]
    td["waypoints"][:, 1] = pose[:, :2] + 0.5 * torch.stack([pose[:, 2].cos(), pose[:, 2].sin()], -1)
    td["waypoints_valid"] = torch.zeros(2, 32, dtype=torch.bool)
    td["waypoints_valid"][:, :2] = True
    td = env.step(td)["next"].select("observation", "state", "robot_pose").clone()
    td["action"] = torch.tensor([10, 20])
    print(json.dumps(attempt(env, td)))
    """
)


def test_worker_errors_reach_the_parent_without_hanging():
    """Run in a subprocess with a timeout, so that a hang fails the test instead of blocking the suite."""
    env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    proc = subprocess.run(
        [sys.executable, "-c", WORKER_ERRORS], capture_output=True, text=True, timeout=90, cwd=ROOT, env=env
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    bad_action, no_path = (json.loads(line) for line in proc.stdout.strip().splitlines()[-2:])
    assert bad_action["type"] == "ValueError" and "0..9215" in bad_action["message"], bad_action
    assert "worker" in bad_action["message"]
    assert no_path["type"] == "ValueError" and "waypoints" in no_path["message"], no_path


@pytest.mark.parametrize("bad", [0, -1, "x"])
def test_make_parallel_env_rejects_bad_worker_counts(bad):
    with pytest.raises(ValueError, match="num_workers"):
        make_parallel_env(bad, "small_empty")
