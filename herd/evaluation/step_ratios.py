"""Per-step ratios of evaluated episodes: how a policy's distance splits into decisions and metres per decision.

An episode's chord distance is its high-level steps times the metres each one drives, so a policy that
drives more per box either takes more decisions per box (its goals) or drives further on each (where
its goals lie and how its low level reaches them). Issue 20's distance gap is read this way, from the
rows of herd.evaluate's `episodes.csv`. Every ratio is a ratio of sums over the episodes given, so
longer episodes weigh more, as they do in the distance itself.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

# the quantities the ratios are built from, each an `episodes.csv` column summed over episodes
SUMMED = ("boxes", "steps", "distance", "odometry", "stall_steps", "near_goal_steps", "reward_collision")
RATIOS = (
    "boxes",
    "steps per box",
    "m per step",
    "m per box",
    "odometry per box",
    "chord / odometry",
    "collision share",
    "stall share",
    "near-goal share",
)


def step_ratios(episodes: Iterable[Mapping[str, str | float]], collision_penalty: float) -> dict[str, float]:
    """RATIOS of these episodes; `collision_penalty` (the run's reward.collision, negative) counts collision steps.

    Boxes is the mean per episode; the shares are of high-level steps (collision: the step paid the
    collision penalty; stall: chord distance under 5 cm; near-goal: the goal lay inside the arrival radius).
    """
    if collision_penalty >= 0:
        raise ValueError(f"collision_penalty must be the negative reward.collision, got {collision_penalty}")
    rows = list(episodes)
    if not rows:
        raise ValueError("step_ratios needs at least one episode")
    total = {k: sum(float(r[k]) for r in rows) for k in SUMMED}
    steps, boxes = total["steps"], total["boxes"]
    per_box = (lambda x: x / boxes) if boxes else (lambda x: float("nan"))
    return {
        "boxes": boxes / len(rows),
        "steps per box": per_box(steps),
        "m per step": total["distance"] / steps,
        "m per box": per_box(total["distance"]),
        "odometry per box": per_box(total["odometry"]),
        "chord / odometry": total["distance"] / total["odometry"],
        "collision share": total["reward_collision"] / collision_penalty / steps,
        "stall share": total["stall_steps"] / steps,
        "near-goal share": total["near_goal_steps"] / steps,
    }
