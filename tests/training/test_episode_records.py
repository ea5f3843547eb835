import pytest
import torch
from tensordict import TensorDict

from herd.envs.specs import REWARD_TERMS
from herd.training.dqn_trainer import EpisodeRecords

NEAR, FAR = 47 * 96 + 48, 0  # the pixel just ahead of the robot (0.1 m) and the far corner (7 m)


def _batch(chord, odometry, actions, done, progress):
    n = len(chord)
    col = lambda v, dtype=torch.float32: torch.tensor(v, dtype=dtype).reshape(n, 1)  # noqa: E731
    terms = {k: torch.zeros(n, 1) for k in REWARD_TERMS}
    terms["progress"] = col(progress)
    nxt = TensorDict(
        robot_distance=col(chord),
        odometry=col(odometry),
        reward_terms=terms,
        done=col(done, torch.bool),
        episode_reward=col(progress),
        step_count=col(list(range(1, n + 1)), torch.int64),
        boxes_total=col([0] * (n - 1) + [3], torch.int64),
        batch_size=[n],
    )
    return TensorDict(action=torch.tensor(actions), next=nxt, batch_size=[n])


def test_records_sum_distances_terms_stalls_and_near_goals_per_episode():
    records = EpisodeRecords(1)
    first = records.add(_batch([0.0, 2.0], [0.0, 2.5], [NEAR, FAR], [False, False], [0.0, 0.4]))
    assert first == []
    (ep,) = records.add(_batch([0.01, 1.0], [0.02, 1.0], [NEAR, FAR], [False, True], [0.0, 0.2]))
    assert ep["distance"] == pytest.approx(3.01) and ep["odometry"] == pytest.approx(3.52)
    assert ep["reward_progress"] == pytest.approx(0.6) and ep["reward_step_distance"] == 0.0
    assert ep["stall_steps"] == 2 and ep["near_goal_steps"] == 2 and ep["boxes"] == 3
    (again,) = records.add(_batch([0.5], [0.5], [FAR], [True], [0.1]))  # sums restart after an episode end
    assert again["distance"] == pytest.approx(0.5) and again["stall_steps"] == 0 and again["near_goal_steps"] == 0
