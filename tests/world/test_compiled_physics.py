"""The compiled contact loop and push-out (herd/world/chipmunk.py) compute exactly what the Python path does."""

import numpy as np
import pytest

from herd.world import BoxDeliveryWorld, chipmunk, physics

pytestmark = pytest.mark.skipif(not chipmunk.SUPPORTED, reason="compiled Chipmunk calls need x86-64 System V")


def _rollout(layout: str, seed: int, steps: int) -> list:
    """Every number a step returns, the scene's poses and the contact flag, at full precision."""
    world = BoxDeliveryWorld({"layout": layout}, seed=seed)
    world.reset()
    out = []
    for action in np.random.default_rng(seed).integers(0, 9216, size=steps):
        r = world.step(int(action))
        scene = world.scene
        out.append(
            (
                scene.robot_pose.tobytes(),
                scene.box_poses().tobytes(),
                r.obs["observation"].tobytes(),
                r.obs["state"].tobytes(),
                r.reward_terms,
                (r.robot_distance, r.odometry, r.physics_steps, r.contact_steps, r.collision, r.collision_any),
                (r.stop_reason, r.teleports, r.box_displacement, scene.robot_hit_obstacle),
            )
        )
        if r.terminated or r.truncated:
            world.reset()
    return out


@pytest.mark.parametrize("layout, seed, steps", [("small_columns", 1, 6), ("large_columns", 0, 4)])
def test_compiled_and_python_paths_give_bit_identical_rollouts(monkeypatch, layout, seed, steps):
    compiled = _rollout(layout, seed, steps)
    monkeypatch.setattr(physics, "COMPILED", False)
    assert _rollout(layout, seed, steps) == compiled


def test_compiled_box_poses_match_pymunk():
    world = BoxDeliveryWorld({"layout": "small_columns"}, seed=3)
    world.reset()
    world.step(4700)
    expected = np.array([(b.position.x, b.position.y, b.angle) for b in world.scene.boxes])
    assert world.scene.compiled
    assert world.scene.box_poses().tobytes() == expected.tobytes()
