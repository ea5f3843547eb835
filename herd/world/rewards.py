"""Reward terms of one step (reference §7), kept separate so logs can show each."""

from __future__ import annotations

import math

import numpy as np

from herd.world.config import RewardConfig

TERMS = ("progress", "delivery", "step_distance", "collision", "non_movement", "terminal")


def progress_reward(deltas: np.ndarray, cfg: RewardConfig) -> float:
    """alpha * sum of per-box progress (SAM) or alpha * the progress of the box that moved most (HeRD).

    deltas[i] = SPdist(box i -> receptacle) before minus after the step (positive: closer).
    """
    if len(deltas) == 0:
        return 0.0
    if cfg.progress == "sum":
        return cfg.progress_scale * float(np.sum(deltas))
    best = deltas[int(np.argmax(np.abs(deltas)))]  # ties go to the first box, as in the reference
    return cfg.progress_scale * float(best)


def step_terms(
    deltas: np.ndarray,
    delivered: int,
    robot_distance: float,
    turn: float,
    collision: bool,
    cfg: RewardConfig,
    *,
    charged_distance: float | None = None,
    all_delivered: bool = False,
) -> dict[str, float]:
    """All terms of one step; `turn` is the wrapped heading change (rad) and their sum is the reward.

    `robot_distance` (the chord sum) decides non-movement; the step penalty charges `charged_distance`
    (default: the same), which is the odometry under `reward.distance=odometry`.
    """
    non_moving = robot_distance < cfg.non_movement_dist and abs(turn) < math.radians(cfg.non_movement_turn_deg)
    step_distance = 0.0
    if cfg.step_distance_penalty:
        charged = robot_distance if charged_distance is None else charged_distance
        step_distance = -(cfg.progress_scale / cfg.step_distance_beta) * charged
    return {
        "progress": progress_reward(deltas, cfg),
        "delivery": cfg.delivery * delivered,
        "step_distance": step_distance,
        "collision": cfg.collision if collision else 0.0,
        "non_movement": cfg.non_movement if non_moving else 0.0,
        "terminal": cfg.terminal if all_delivered else 0.0,
    }
