"""Evaluation GIFs carry the episode's numbers: a strip above the room with step, boxes and distance so far."""

import imageio.v3 as iio
import numpy as np

from herd.evaluation.episodes import run_episodes
from herd.policies import RandomGoalPolicy
from herd.world.overlay import STRIP_HEIGHT


def test_every_gif_frame_has_the_stats_strip_and_it_changes_with_the_episode(tmp_path):
    rows = run_episodes(RandomGoalPolicy(0), {"env": {"inactivity_cutoff": 3}}, "small_empty", 1, 1, tmp_path, 1)
    frames = iio.imread(tmp_path / "policy_small_empty_ep00.gif", index=None)[..., :3]
    assert len(frames) == rows[0]["steps"] + 1  # the reset frame, then one per step
    assert frames.shape[1] == STRIP_HEIGHT + 240  # small_empty: (5 m + 2 x 0.5 m margin) x 40 px, the strip above
    strips = frames[:, :STRIP_HEIGHT]
    assert ((strips > 200).all(axis=-1).mean(axis=(1, 2)) > 0.5).all()  # a light strip on every frame ...
    assert ((strips < 100).all(axis=-1).any(axis=(1, 2))).all()  # ... with dark text on it
    assert not np.array_equal(strips[0], strips[-1])  # the step count moved on
    room = frames[:, STRIP_HEIGHT:]
    assert (room < 100).all(axis=-1).mean() > 0.05  # the room below: its dark walls and margin as before
