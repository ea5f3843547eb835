"""Evaluation episodes on fixed seeds, shared by every policy compared, and their summary table.

Protocol (reference §12): per layout one env seeded once with `seed`, its first reset skipped, then N
episodes from that stream; greedy actions (epsilon 0). Boxes and distance are reported as mean and
population standard deviation, as in the paper's tables.
"""

from __future__ import annotations

import csv
import hashlib
import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.envs.utils import ExplorationType, set_exploration_type
from torchrl.record import VideoRecorder

from herd.envs import make_env
from herd.evaluation.episode_tracker import DIAGNOSTIC_COLUMNS, EpisodeTracker
from herd.evaluation.task_metrics import TASK_COLUMNS
from herd.policies.binding import bind_env, required_low_level
from herd.world.overlay import with_stats
from herd.world.render import VideoWriter

Policy = Callable[[TensorDictBase], TensorDictBase]
METRICS = ("boxes", "distance", "steps", "reward")
# summarised where every row has them (rows written before a column existed lack it); odometry goes
# beside distance in summary.json, the rest after the METRICS
OPTIONAL_METRICS = ("odometry", *TASK_COLUMNS, *DIAGNOSTIC_COLUMNS)


def layout_digest(layout: Any) -> str:
    """A short hash of a sampled room (statics, robot start, boxes): policies compared must share them."""
    parts = [layout.name, layout.robot_start, layout.box_centers, *layout.static_polygons]
    h = hashlib.sha1()
    for part in parts:
        h.update(np.round(np.asarray(part, dtype=float), 6).tobytes() if not isinstance(part, str) else part.encode())
    return h.hexdigest()[:12]


def run_episodes(
    policy: Policy,
    env_cfg: Any,
    layout: str,
    episodes: int,
    seed: int,
    video_dir: Path | None = None,
    videos: int = 0,
    policy_name: str = "policy",
    max_steps: int = 100_000,
    on_episode: Callable[[], None] | None = None,
    video_logger: Any | None = None,
    video_step: int = 0,
) -> list[dict[str, Any]]:
    """One row per episode: boxes delivered, robot distance, odometry, steps, reward, success, then the
    task-driven metrics (herd.evaluation.task_metrics: success_rate, efficiency, effort) and the diagnostics
    of issue 20 (herd.evaluation.episode_tracker: each `reward_<term>` summed, `stall_steps`,
    `near_goal_steps`); `on_episode` after each.

    The first `videos` episodes are rendered: to GIFs in `video_dir` and, given a TorchRL logger, through
    TorchRL's VideoRecorder to that logger (`video/<policy>_<layout>_epNN` at `video_step`).
    """
    if episodes < 1:
        raise ValueError(f"episodes must be positive, got {episodes}")
    env = episode_env(policy, env_cfg, layout)
    env.set_seed(seed)
    env.reset()  # the reference evaluates resets 2..N+1 of the seeded stream
    rows = []
    for episode in range(episodes):
        frames = Frames(video_dir, video_logger, f"{policy_name}_{layout}_ep{episode:02d}", episode < videos)
        rows.append(play_episode(policy, env, layout, episode, policy_name, max_steps, frames, video_step))
        if on_episode is not None:
            on_episode()
    env.close()
    return rows


def episode_env(policy: Policy, env_cfg: Any, layout: str) -> Any:
    """The env `policy` plays `layout` in (the low level its modules need), with the policy bound to it."""
    low_level = required_low_level(policy)  # e.g. the greedy heuristic gives paths: low_level=diffusion
    env = make_env(env_cfg, layout=layout, **({"low_level": low_level} if low_level else {}))
    bind_env(policy, env)  # policies that act through the world (HeRD's router, the greedy heuristic)
    return env


def play_episode(
    policy: Policy,
    env: Any,
    layout: str,
    episode: int,
    policy_name: str = "policy",
    max_steps: int = 100_000,
    frames: Frames | None = None,
    video_step: int = 0,
) -> dict[str, Any]:
    """One greedy episode from the env's next reset; its row (run_episodes' columns, in that order).

    Why apart from run_episodes: a worker process plays single episodes of a stream (herd.evaluation.parallel).
    """
    frames = Frames(None, None, "", False) if frames is None else frames
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        td = env.reset()
        td["is_init"] = torch.ones(1, dtype=torch.bool)  # a new episode: path policies reseed their noise
        layout_id = layout_digest(env.world.layout)
        totals = {"boxes": 0, "distance": 0.0, "odometry": 0.0, "steps": 0, "reward": 0.0}
        frames.append(env, totals)
        tracker = EpisodeTracker(env.world)
        for _ in range(max_steps):
            td = policy(td)
            tracker.before_step(td)
            td = env.step(td)
            nxt = td["next"]
            totals["steps"] += 1
            totals["reward"] += float(nxt["reward"])
            totals["distance"] += float(nxt["robot_distance"])
            totals["odometry"] += float(nxt["odometry"])
            totals["boxes"] = int(nxt["boxes_total"])
            tracker.after_step(nxt)
            frames.append(env, totals)
            if bool(nxt["done"]):
                break
            td = nxt.clone()
        frames.close(video_step)
    # success: every box delivered; otherwise the episode ended by inactivity (or max_steps)
    totals["success"] = int(env.world.num_boxes_left == 0)
    row = {"policy": policy_name, "layout": layout, "episode": episode, "layout_id": layout_id, **totals}
    return {**row, **tracker.columns()}  # new columns after the old: episodes.csv's order stays


class Frames:
    """Where one episode's frames go: a GIF file, a logger's video (TorchRL VideoRecorder), both or neither."""

    def __init__(self, video_dir: Path | None, logger: Any | None, name: str, wanted: bool) -> None:
        self.writer = self.recorder = None
        if wanted and video_dir is not None:
            video_dir.mkdir(parents=True, exist_ok=True)
            self.writer = VideoWriter(video_dir / f"{name}.gif", fps=4)
        if wanted and logger is not None:
            self.recorder = VideoRecorder(logger, tag=f"video/{name}", in_keys=["pixels"], fps=4)

    def append(self, env: Any, totals: dict[str, Any] | None = None) -> None:
        """The env's frame, with the episode's `totals` so far (step, boxes, distance) in a strip above it."""
        if self.writer is None and self.recorder is None:
            return
        frame = env.render()  # (H, W, 3) uint8
        if totals is not None:
            t = totals
            frame = with_stats(frame, t["steps"], t["boxes"], t["distance"], env.world.layout.num_boxes, t["odometry"])
        if self.writer is not None:
            self.writer.append(frame)
        if self.recorder is not None:
            self.recorder(TensorDict(pixels=torch.from_numpy(frame)))

    def close(self, step: int) -> None:
        if self.writer is not None:
            self.writer.close()
        if self.recorder is not None:
            self.recorder.dump(step=step)


def summarise(rows: Sequence[dict[str, Any]]) -> dict[str, dict[str, dict[str, float]]]:
    """{policy: {layout: {metric_mean, metric_std}}} with population standard deviations.

    `success_rate` is the share of episodes that delivered every box (success_split), `success_rate_mean`
    the mean per-episode fraction of boxes delivered (Bench-Push's task-driven success rate).
    """
    out: dict[str, dict[str, dict[str, float]]] = {}
    for row in rows:
        out.setdefault(row["policy"], {}).setdefault(row["layout"], {})
    for policy, layouts in out.items():
        for layout in layouts:
            sel = [r for r in rows if r["policy"] == policy and r["layout"] == layout]
            stats: dict[str, float] = {"episodes": len(sel)}
            for m in _summarised(sel):
                values = np.array([r[m] for r in sel], dtype=float)
                stats[f"{m}_mean"], stats[f"{m}_std"] = float(values.mean()), float(values.std())
            if all("success" in r for r in sel):
                stats.update(success_split(sel))
            layouts[layout] = stats
    return out


def _summarised(rows: Sequence[dict[str, Any]]) -> list[str]:
    """METRICS, with odometry after distance and the other optional metrics at the end where every row has them."""
    held = [m for m in OPTIONAL_METRICS if all(m in r for r in rows)]
    core = list(METRICS)
    if "odometry" in held:
        core.insert(core.index("distance") + 1, "odometry")
    return core + [m for m in held if m != "odometry"]


def success_split(rows: Sequence[dict[str, Any]]) -> dict[str, float | None]:
    """Success rate and mean distance of successful and of failed episodes (None where there are none).

    A failed episode ends by inactivity, 100 steps without a delivery, so it drives far more than a
    successful one: the split says whether a long mean distance is slow delivery or failure.
    """
    ok = [float(r["distance"]) for r in rows if r["success"]]
    failed = [float(r["distance"]) for r in rows if not r["success"]]
    return {
        "success_rate": len(ok) / len(rows),
        "distance_success_mean": float(np.mean(ok)) if ok else None,  # None: JSON null, equal after reload
        "distance_failed_mean": float(np.mean(failed)) if failed else None,
    }


def table(summary: dict[str, dict[str, dict[str, float]]]) -> str:
    """Markdown table in the paper's format: boxes delivered and distance (m), mean ± std, and the split."""
    lines = [
        "| policy | environment | boxes | distance (m) | steps | success | distance: successful / failed (m) |",
        "|---|---|---|---|---|---|---|",
    ]
    for policy, layouts in summary.items():
        for layout, s in layouts.items():
            split = "| |"
            if "success_rate" in s:
                split = (
                    f"| {s['success_rate']:.0%} | {_metres(s['distance_success_mean'])} / "
                    f"{_metres(s['distance_failed_mean'])} |"
                )
            lines.append(
                f"| {policy} | {layout} | {s['boxes_mean']:.2f} ± {s['boxes_std']:.2f} "
                f"| {s['distance_mean']:.1f} ± {s['distance_std']:.1f} | {s['steps_mean']:.1f} {split}"
            )
    return "\n".join(lines)


def _metres(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f}"


def write_episodes(rows: Sequence[dict[str, Any]], path: Path) -> None:
    """One CSV row per episode (the columns of the first), its folder made if needed."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def write_results(rows: Sequence[dict[str, Any]], out_dir: Path) -> dict:
    """episodes.csv (one row per episode) and summary.json; returns the summary."""
    write_episodes(rows, out_dir / "episodes.csv")
    summary = summarise(rows)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=1))
    (out_dir / "table.md").write_text(table(summary) + "\n")
    return summary
