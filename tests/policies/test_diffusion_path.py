"""The diffusion path policy: batched world-frame paths with exact endpoints, noise per env row and
episode, the pixel's goal as the env plans it, and the Q actor + diffusion composition in an env."""

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.envs import SerialEnv

from herd.data.normalizer import DemoNormalizer
from herd.envs import make_env
from herd.models import make_qnet, make_unet
from herd.policies import make_policy
from herd.policies.diffusion_path import (
    RECEPTACLE_OUTER_CORNER,
    ActionGoal,
    DiffusionPathPolicy,
    action_goals,
    diffusion_state,
)
from herd.world import BoxDeliveryWorld

TINY = {"down_dims": [8, 16], "step_embed_dim": 8}


@pytest.fixture(scope="module", autouse=True)
def _one_thread():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # tiny convolutions: two threads on shared cores are much slower
    yield
    torch.set_num_threads(threads)


def _normalizer() -> DemoNormalizer:
    g = torch.Generator().manual_seed(0)
    return DemoNormalizer.fit(
        {
            "state": torch.rand(64, 24, generator=g) * 10 - 5,
            "goal": torch.rand(64, 2, generator=g) * 10 - 5,
            "waypoints": torch.rand(64, 32, 2, generator=g) * 10 - 5,
        }
    )


def _policy(seed: int = 0, **kw) -> DiffusionPathPolicy:
    torch.manual_seed(0)
    return DiffusionPathPolicy(make_unet("lite", **TINY).eval(), _normalizer(), seed=seed, **kw)


def _inputs(n: int | None = 2, seed: int = 1) -> TensorDict:
    g = torch.Generator().manual_seed(seed)
    shape = () if n is None else (n,)
    return TensorDict(
        state=torch.rand(*shape, 24, generator=g) * 8 - 4,
        goal=torch.rand(*shape, 2, generator=g) * 8 - 4,
        robot_pose=torch.rand(*shape, 3, generator=g) * 6 - 3,
        batch_size=shape,
    )


def test_a_batch_of_two_envs_gets_two_paths_from_the_robot_to_the_goal_exactly():
    td = _policy()(_inputs(2))
    wp = td["waypoints"]
    assert wp.shape == (2, 32, 2) and wp.dtype == torch.float32 and torch.isfinite(wp).all()
    assert torch.equal(wp[:, 0], td["robot_pose"][:, :2]) and torch.equal(wp[:, -1], td["goal"])
    assert td["waypoints_valid"].shape == (2, 32) and td["waypoints_valid"].all()
    one = _policy()(_inputs(None))  # one env, unbatched
    assert one["waypoints"].shape == (32, 2) and torch.equal(one["waypoints"][-1], one["goal"])


def test_the_start_is_rounded_like_the_pose_the_env_plans_from():
    td = _policy(pose_decimals=2)(_inputs(2))
    want = torch.round(td["robot_pose"][:, :2].double(), decimals=2).float()
    assert torch.equal(td["waypoints"][:, 0], want)


def test_noise_is_reproducible_fresh_per_call_and_per_episode_and_leaves_the_global_rng_alone():
    first, second = _policy(), _policy()
    rng = torch.get_rng_state()
    a1, a2 = first(_inputs())["waypoints"], first(_inputs())["waypoints"]
    assert torch.equal(torch.get_rng_state(), rng)
    b1, b2 = second(_inputs())["waypoints"], second(_inputs())["waypoints"]
    assert torch.equal(a1, b1) and torch.equal(a2, b2)  # the same seed, the same draws
    assert not torch.allclose(a1, a2)  # the same input, fresh noise on the next call
    assert torch.equal(first.reset()(_inputs())["waypoints"], a1)  # reset() replays from the start
    assert not torch.allclose(first.reset(seed=5)(_inputs())["waypoints"], a1)

    # step_count == 0 (StepCounter) or is_init (InitTracker) starts a new episode on that row only
    def episodes(policy, flag):
        starts = [[True, True], [False, False], [True, False]]
        if flag == "step_count":
            marks = [torch.tensor([[0], [0]]), torch.tensor([[1], [1]]), torch.tensor([[0], [2]])]
        else:
            marks = [torch.tensor(s).reshape(2, 1) for s in starts]
        return [policy(_inputs().set(flag, m))["waypoints"] for m in marks]

    ep0, _, ep1 = episodes(_policy(), "step_count")
    assert torch.equal(ep0, _policy()(_inputs())["waypoints"])  # episode 0 of a fresh policy
    assert not torch.allclose(ep1[0], ep0[0])  # row 0's next episode draws other noise ...
    again = episodes(_policy(), "step_count")
    assert torch.equal(again[2], ep1)  # ... reproducibly
    assert all(torch.equal(a, b) for a, b in zip(episodes(_policy(), "is_init"), again, strict=True))


def test_a_row_draws_the_same_noise_whichever_batch_it_is_in():
    two = _inputs(2)
    alone = two[0].clone()
    diff = (_policy()(two)["waypoints"][0] - _policy()(alone)["waypoints"]).abs().max()
    assert diff < 1e-3  # float rounding of a batched convolution (world frame, metres); other noise moves metres


def test_without_a_goal_it_names_the_missing_key():
    td = _inputs(2)
    del td["goal"]
    with pytest.raises(KeyError, match="'goal'.*q_diffusion"):
        _policy()(td)


@pytest.mark.parametrize("layout", ["small_columns", "large_divider"])
def test_the_pixel_goal_is_the_one_the_env_plans_to(layout):
    world = BoxDeliveryWorld({"layout": layout})
    rng = np.random.default_rng(0)
    to_goal = ActionGoal(pose_decimals=2)
    for seed in range(3):
        obs = world.reset(seed)
        half = obs["state"][RECEPTACLE_OUTER_CORNER]  # the receptacle's outer corner is the room's
        assert np.allclose(half, [world.layout.room_length / 2, world.layout.room_width / 2])
        actions = rng.integers(0, 9216, size=64)
        td = TensorDict(
            action=torch.as_tensor(actions),
            robot_pose=torch.as_tensor(obs["robot_pose"]).expand(64, 3),
            state=torch.as_tensor(obs["state"]).expand(64, 24),
            batch_size=[64],
        )
        got = to_goal(td)["goal"].double().numpy()
        want = np.stack([world.goal_from_action(int(a)) for a in actions])
        err = np.hypot(*(got - want).T)  # the env rounds its unwrapped heading (ActionGoal's docstring)
        inside = (np.abs(want) < half - 1e-6).all(axis=1)  # not clipped to a wall
        reach = np.hypot(*(want - world.action_pose()[:2]).T)
        assert np.all(err[inside] <= 0.005 * reach[inside] + 1e-5) and err.max() < 0.1
        pose = torch.as_tensor(world.action_pose()).expand(64, 3)  # from the env's own pose: the same point
        exact = action_goals(torch.as_tensor(actions), pose, torch.as_tensor(half, dtype=torch.float64).expand(64, 2))
        assert np.abs(exact.numpy() - want).max() < 1e-9


def test_the_component_state_rebuilds_the_same_sampler():
    policy = _policy()
    cfg = {"name": "lite", "kwargs": TINY, "sampler": "ddpm", "inference_steps": 7, "train_steps": 100}
    rebuilt = DiffusionPathPolicy.from_state(diffusion_state(policy.model, policy.normalizer, cfg))
    assert rebuilt.sampler.sampler == "ddpm" and rebuilt.sampler.inference_steps == 7
    policy = DiffusionPathPolicy(policy.model, policy.normalizer, sampler="ddpm", inference_steps=7)
    assert torch.equal(policy(_inputs())["waypoints"], rebuilt(_inputs())["waypoints"])


def test_q_diffusion_drives_two_envs_through_a_rollout():
    envs = SerialEnv(2, lambda: make_env("small_empty", low_level="diffusion", inactivity_cutoff=50))
    envs.set_seed(0)
    torch.manual_seed(0)
    qnet = make_qnet("lite", widths=[8, 8, 8], blocks=[0, 0, 0]).eval()
    policy = make_policy("q_diffusion", {"qnet": qnet, "diffusion": _policy()}, {"env": {"action_pose_decimals": 2}})
    td = envs.rollout(2, policy, break_when_any_done=False)
    envs.close()
    assert td.batch_size == (2, 2) and td["waypoints"].shape == (2, 2, 32, 2)
    start = torch.round(td["robot_pose"][..., :2].double(), decimals=2).float()
    assert torch.equal(td["waypoints"][..., 0, :], start) and torch.equal(td["waypoints"][..., -1, :], td["goal"])
    assert (td["next", "robot_distance"] >= 0).all()
