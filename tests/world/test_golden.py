"""Golden digests: a seeded random-action rollout per layout must not change silently.

A speed-up or refactor that changes the world's behaviour changes a digest. When a change is meant to
(a fidelity fix), regenerate them and give the reason in the commit message:

    .venv/bin/python tests/world/test_golden.py --update
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from herd.world import BoxDeliveryWorld
from herd.world.layout import LAYOUT_NAMES

DIGESTS = Path(__file__).with_name("golden_digests.json")
STEPS = 40
SEED = 5


def rollout_digest(layout: str, seed: int = SEED, steps: int = STEPS) -> str:
    """sha256 over rounded poses, rewards, flags and counters of a seeded uniform-random rollout."""
    world = BoxDeliveryWorld({"layout": layout}, seed=seed)
    world.reset()
    h = hashlib.sha256()
    for action in np.random.default_rng(seed).integers(0, 9216, size=steps):
        r = world.step(int(action))
        record = (
            np.round(world.robot_pose, 6).tolist(),
            np.round(world.scene.box_poses(), 5).tolist(),
            round(r.reward, 6),
            {k: round(v, 6) for k, v in r.reward_terms.items()},
            round(r.robot_distance, 6),
            r.collision,
            r.teleports,
            r.boxes_delivered,
            r.stop_reason,
            r.terminated,
            r.truncated,
        )
        h.update(json.dumps(record).encode())
        if r.terminated or r.truncated:
            world.reset()
    return h.hexdigest()


@pytest.mark.parametrize("layout", LAYOUT_NAMES)
def test_seeded_rollout_matches_its_golden_digest(layout):
    expected = json.loads(DIGESTS.read_text())[layout]
    assert rollout_digest(layout) == expected, f"{layout}: the world changed; if on purpose, see this file's docstring"


if __name__ == "__main__":
    if sys.argv[1:] != ["--update"]:
        sys.exit(__doc__)
    DIGESTS.write_text(json.dumps({name: rollout_digest(name) for name in LAYOUT_NAMES}, indent=1) + "\n")
    print(f"wrote {DIGESTS}")
