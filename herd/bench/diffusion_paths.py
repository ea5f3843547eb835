"""The diffusion path policy's paths: on held-out demonstrations, and driven in held-out rooms against
the world's shortest path from the same restored snapshot.

    python -m herd.bench.diffusion_paths --run RUN --rooms 25 --seed 0 --json --out experiments/diffusion_paths

1. Held-out demonstrations: every suffix sample of the dataset's val split (DemoDataset(split="val")); a
   path is sampled from the sample's state, goal and start (its first waypoint) and compared with the
   demonstration's 32 waypoints: endpoint error, length ratio, mean waypoint distance.
2. Held-out rooms: large_empty rooms reset from seeds 10_000 + 1_000 * seed + room (the collection used
   seeds below 10_000), heuristic goals (herd.data.goals) or a Q policy's (`--checkpoint`, epsilon 0.1, as
   a collection with one picks them), `per_room` goals in turn. Before
   each drive the room is snapshotted and restored into two worlds: one drives the sampled path after the
   feasibility pipeline (herd.world.feasibility.feasible_path), the other the world's shortest path to the
   same goal (herd.bench.demonstrator.shortest_drive). The diffusion world carries on to the next goal.
   Boxes disturbed: centre moved > 1 cm (delivered ones count). Box progress: the drop of the boxes'
   receptacle distance (herd.bench.demonstrator_pairs.box_moves), per goal and per metre driven. How far
   the raw sample wanders: its length over the straight start -> goal distance, for all goals and for goals
   under 1 m, and what the feasibility pipeline made of it (planned over raw length).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from herd.bench.demonstrator import REACH, WORLD, _to_image, shortest_drive
from herd.bench.demonstrator_pairs import USEFUL, box_moves
from herd.data.dataset import DemoDataset
from herd.policies.diffusion_path import DiffusionPathPolicy, episode_seed
from herd.policies.diffusion_sampler import sample_waypoints
from herd.policies.goal_source import make_goal_source
from herd.world.feasibility import feasible_path
from herd.world.world import BoxDeliveryWorld

MOVED = 0.01  # m: a box whose centre moved more than this was disturbed
ROOM_SEED0 = 10_000


def path_length(points: np.ndarray) -> np.ndarray:
    """Polyline length over the last-but-one axis: (..., N, 2) -> (...)."""
    return np.linalg.norm(np.diff(points, axis=-2), axis=-1).sum(-1)


def held_out_demos(policy: DiffusionPathPolicy, dataset: DemoDataset, seed: int = 0, batch: int = 64) -> dict:
    """Sample one path per val suffix sample; endpoint error, length ratio and waypoint distance to the demo."""
    t = dataset.tensors()
    n = len(t["start"])
    out = []
    for i in range(0, n, batch):
        sl = slice(i, min(i + batch, n))
        gens = [torch.Generator().manual_seed(episode_seed(seed, j, 0)) for j in range(sl.start, sl.stop)]
        demo = t["waypoints"][sl]
        out.append(sample_waypoints(policy.sampler, policy.normalizer, t["state"][sl], t["goal"][sl], demo[:, 0], gens))
    paths = torch.cat(out).double().numpy()
    demo, goal = t["waypoints"].double().numpy(), t["goal"].double().numpy()
    ratio = path_length(paths) / np.maximum(path_length(demo), 1e-9)
    length = path_length(demo)
    line = demo[:, :1] + np.linspace(0.0, 1.0, demo.shape[1])[None, :, None] * (goal - demo[:, 0])[:, None]
    full = t["start"].numpy() == 0

    def stats(m: np.ndarray) -> dict[str, float]:
        return {
            "samples": int(m.sum()),
            "length_ratio_median": float(np.median(ratio[m])),
            "length_ratio_mean": float(ratio[m].mean()),
            "waypoint_distance_mean": float(np.linalg.norm(paths[m] - demo[m], axis=-1).mean()),
            # the same for a straight line start -> goal at 32 equal steps: the trivial baseline
            "straight_line_waypoint_distance_mean": float(np.linalg.norm(line[m] - demo[m], axis=-1).mean()),
        }

    return {
        "demonstrations": len(dataset.demonstrations),
        "samples": n,
        "end_goal_error_max": float(np.abs(paths[:, -1] - goal).max()),
        "start_error_max": float(np.abs(paths[:, 0] - demo[:, 0]).max()),
        # a ratio to a demonstration of a few centimetres (the last suffixes) means nothing
        "samples_demo_at_least_0.3m": stats(length >= 0.3),
        "samples_demo_at_least_1m": stats(length >= 1.0),
        "whole_demonstrations": stats(full),
    }


def _centres(world: BoxDeliveryWorld) -> dict[int, np.ndarray]:
    return dict(zip(world.scene.box_ids, world.scene.box_centers(), strict=True))


def _disturbed(before: dict[int, np.ndarray], world: BoxDeliveryWorld) -> int:
    """Boxes whose centre moved more than MOVED (a box gone from the scene was delivered: counts)."""
    now = _centres(world)
    return sum(b not in now or float(np.hypot(*(now[b] - c))) > MOVED for b, c in before.items())


def held_out_rooms(
    policy: DiffusionPathPolicy,
    rooms: int,
    per_room: int,
    seed: int,
    pictures: int = 0,
    max_goals: int | None = None,
    checkpoint: str | None = None,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """(one row per goal, the drives kept for the picture): diffusion after feasibility vs the shortest path."""
    world, twin = BoxDeliveryWorld(WORLD), BoxDeliveryWorld(WORLD)
    source = make_goal_source(WORLD, checkpoint, 0.1, np.random.default_rng(seed))
    rows: list[dict[str, Any]] = []
    shown: list[dict[str, Any]] = []
    for room in range(rooms):
        world.reset(seed=ROOM_SEED0 + 1_000 * seed + room)
        for k in range(per_room):
            if world.done or world.num_boxes_left == 0 or (max_goals is not None and len(rows) >= max_goals):
                break
            goal = np.asarray(source(world), dtype=np.float64)
            snap = world.snapshot()
            twin.restore(snap)
            world.restore(snap)
            frame = world.render() if len(shown) < pictures else None
            start = time.perf_counter()
            state = torch.as_tensor(world.low_dim_state(), dtype=torch.float32)[None]
            pose = torch.as_tensor(world.robot_pose[:2], dtype=torch.float32)[None]
            gen = [torch.Generator().manual_seed(episode_seed(seed, room, k))]
            g = torch.as_tensor(goal, dtype=torch.float32)[None]
            raw = sample_waypoints(policy.sampler, policy.normalizer, state, g, pose, gen)[0].double().numpy()
            fp = feasible_path(world, raw)
            before = _centres(world)
            ids = list(world.scene.box_ids)
            distances = np.array([world.planner.receptacle_distance(c) for c in world.scene.box_centers()])
            r = world.step(path=fp.path)
            moves = box_moves(world, ids, distances)
            seconds = time.perf_counter() - start
            twin_before = _centres(twin)
            base = shortest_drive(twin, goal)
            rows.append(
                {
                    "room": room,
                    "goal_kind": str(getattr(source, "last_kind", None)),
                    "goal_distance": float(np.hypot(*(goal - snap.robot_pose[:2]))),
                    "end_goal_error": float(np.abs(raw[-1] - goal).max()),
                    "reached": bool(np.hypot(*(world.robot_pose[:2] - goal)) < REACH),
                    "collision": bool(r.collision),
                    "collision_any": bool(r.collision_any),
                    "odometry": float(r.odometry),
                    "planned_length": float(path_length(fp.path)),
                    "raw_length": float(path_length(raw)),
                    "straight": float(np.hypot(*(goal - raw[0]))),
                    "progress": float(moves.sum()),
                    "useful": bool(np.any(moves > USEFUL)),
                    "backward": bool(np.any(moves < -USEFUL)),
                    "boxes_disturbed": _disturbed(before, world),
                    "projected": fp.projected,
                    "repaired": fp.repaired,
                    "blocked": fp.blocked,
                    "seconds": seconds,
                    "base_reached": base["reached"],
                    "base_collision": bool(base["collision"]),
                    "base_odometry": float(base["odometry"]),
                    "base_planned_length": base["planned_length"],
                    "base_boxes_disturbed": _disturbed(twin_before, twin),
                    "base_seconds": base["seconds"],
                }
            )
            if frame is not None:
                shown.append({"frame": frame, "raw": raw, "path": fp.path, "base": base["path"], "row": rows[-1]})
    return rows, shown


def summarise_rooms(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Rates, length ratios, boxes disturbed and collisions of the paired drives."""
    col = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    both = col["reached"] & col["base_reached"]
    long = both & (col["base_odometry"] >= 1.0)
    ratio = col["odometry"][long] / col["base_odometry"][long]
    dist, base = col["boxes_disturbed"], col["base_boxes_disturbed"]
    return {
        "goals": len(rows),
        "rooms": int(col["room"].max()) + 1,
        "end_goal_error_max": float(col["end_goal_error"].max()),
        "reached_rate": float(col["reached"].mean()),
        "reached_rate_shortest": float(col["base_reached"].mean()),
        "length_ratio_driven_total": float(col["odometry"][both].sum() / max(col["base_odometry"][both].sum(), 1e-9)),
        "length_ratio_driven_median": float(np.median(ratio)) if len(ratio) else None,
        "length_ratio_driven_mean": float(ratio.mean()) if len(ratio) else None,
        "length_ratio_planned_total": float(col["planned_length"].sum() / max(col["base_planned_length"].sum(), 1e-9)),
        "length_ratio_raw_total": float(col["raw_length"].sum() / max(col["base_planned_length"].sum(), 1e-9)),
        "raw_over_straight_mean": float(np.mean(col["raw_length"] / np.maximum(col["straight"], 0.05))),
        "raw_over_straight_under_1m_mean": float(
            np.mean((col["raw_length"] / np.maximum(col["straight"], 0.05))[col["straight"] < 1.0])
        )
        if np.any(col["straight"] < 1.0)
        else None,
        "planned_over_raw_total": float(col["planned_length"].sum() / max(col["raw_length"].sum(), 1e-9)),
        "metres_per_goal": float(col["odometry"].mean()),
        "box_progress_per_goal": float(col["progress"].mean()),
        "box_progress_per_metre": float(col["progress"].sum() / max(col["odometry"].sum(), 1e-9)),
        "share_useful": float(col["useful"].mean()),
        "share_backward": float(col["backward"].mean()),
        "boxes_disturbed_mean": float(dist.mean()),
        "boxes_disturbed_mean_shortest": float(base.mean()),
        "boxes_disturbed_ratio": float(dist.sum() / max(base.sum(), 1)),
        "goals_disturbing_fewer_equal_more": [
            int(np.sum(dist < base)),
            int(np.sum(dist == base)),
            int(np.sum(dist > base)),
        ],
        "collisions": int(col["collision"].sum()),
        "collisions_any": int(col["collision_any"].sum()),
        "collisions_shortest": int(col["base_collision"].sum()),
        # where they happen: goals the shortest path also collides at, paths left blocked by the pipeline
        # (an end, usually the goal, inside the c-space band next to a wall), and by goal kind
        "collisions_where_shortest_collides": int(np.sum(col["collision"] & col["base_collision"])),
        "collisions_on_blocked_paths": int(np.sum(col["collision"] & (col["blocked"] > 0))),
        "collisions_on_unblocked_paths": int(np.sum(col["collision"] & (col["blocked"] == 0))),
        "collisions_any_on_unblocked_paths": int(np.sum(col["collision_any"] & (col["blocked"] == 0))),
        "collisions_by_goal_kind": {
            str(k): [int(np.sum(col["collision"] & (col["goal_kind"] == k))), int(np.sum(col["goal_kind"] == k))]
            for k in sorted(set(col["goal_kind"]))
        },
        "paths_projected": int(np.sum(col["projected"] > 0)),
        "paths_repaired": int(np.sum(col["repaired"] > 0)),
        "paths_blocked_after_feasibility": int(np.sum(col["blocked"] > 0)),
        "seconds_per_goal_mean": float(col["seconds"].mean()),
        "seconds_per_shortest_drive_mean": float(col["base_seconds"].mean()),
    }


def picture(shown: list[dict[str, Any]], path: Path, columns: int = 3) -> None:
    """Sampled paths over their rooms at the start of the drive: raw sample (light blue), after feasibility
    (blue, its waypoints), shortest path (red), goal (black)."""
    import cv2

    frames = []
    for item in shown:
        img = item["frame"].copy()
        px = img.shape[1] / 11.0  # render_frame: 10 m room + 0.5 m margin each side
        cv2.polylines(img, [_to_image(item["raw"], px)], False, (150, 190, 250), 1, cv2.LINE_AA)
        cv2.polylines(img, [_to_image(item["base"], px)], False, (220, 40, 40), 2, cv2.LINE_AA)
        pts = _to_image(item["path"], px)
        cv2.polylines(img, [pts], False, (30, 60, 230), 2, cv2.LINE_AA)
        for p in pts[1:-1]:
            cv2.circle(img, (int(p[0]), int(p[1])), 3, (30, 60, 230), -1, cv2.LINE_AA)
        cv2.circle(img, (int(pts[-1, 0]), int(pts[-1, 1])), 6, (0, 0, 0), -1, cv2.LINE_AA)
        row = item["row"]
        label = f"{row['goal_kind']}: {row['boxes_disturbed']} moved ({row['base_boxes_disturbed']} shortest)"
        cv2.putText(img, label, (8, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
        frames.append(img)
    while len(frames) % columns:
        frames.append(np.full_like(frames[0], 255))
    grid = np.vstack([np.hstack(frames[i : i + columns]) for i in range(0, len(frames), columns)])
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), cv2.cvtColor(grid, cv2.COLOR_RGB2BGR))


def _fmt(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.2f}"


def markdown(result: dict[str, Any]) -> str:
    """The results as markdown, with the command."""
    d, s = result["held_out_demonstrations"], result["held_out_rooms"]
    lines = [f"`{result['command']}`", "", "## Held-out demonstrations (val split)", ""]
    lines += [
        f"- {d['demonstrations']} demonstrations, {d['samples']} suffix samples; max |end - goal| "
        f"{d['end_goal_error_max']:.2e} m, max |start - demo start| {d['start_error_max']:.2e} m",
        "",
    ]
    lines += [
        "| samples | n | length / demo (median) | (mean) | mean waypoint distance (m) | (straight line) |",
        "|---|---|---|---|---|---|",
    ]
    for name in ("samples_demo_at_least_0.3m", "samples_demo_at_least_1m", "whole_demonstrations"):
        x = d[name]
        lines.append(
            f"| {name} | {x['samples']} | {x['length_ratio_median']:.3f} | {x['length_ratio_mean']:.3f} | "
            f"{x['waypoint_distance_mean']:.3f} | {x['straight_line_waypoint_distance_mean']:.3f} |"
        )
    lines += ["", f"## Held-out rooms ({s['goals']} goals in {s['rooms']} rooms)", ""]
    lines += ["| metric | diffusion + feasibility | shortest path |", "|---|---|---|"]
    lines += [
        f"| goal reached (within 0.6 m) | {s['reached_rate']:.1%} | {s['reached_rate_shortest']:.1%} |",
        f"| boxes disturbed per goal (> 1 cm) | {s['boxes_disturbed_mean']:.2f} | "
        f"{s['boxes_disturbed_mean_shortest']:.2f} |",
        f"| static collisions (StepResult.collision) | {s['collisions']} | {s['collisions_shortest']} |",
        f"| seconds per goal | {s['seconds_per_goal_mean']:.3f} | {s['seconds_per_shortest_drive_mean']:.3f} |",
        "",
        f"- max |end - goal| of the sampled paths: {s['end_goal_error_max']:.2e} m",
        f"- driven length over the shortest path's (both reached): total {s['length_ratio_driven_total']:.3f}, "
        f"per goal (shortest >= 1 m) median {s['length_ratio_driven_median']:.3f}, "
        f"mean {s['length_ratio_driven_mean']:.3f}",
        f"- planned length over the shortest path's: after feasibility {s['length_ratio_planned_total']:.3f}, "
        f"raw sample {s['length_ratio_raw_total']:.3f}",
        f"- raw sample over the straight distance: mean {s['raw_over_straight_mean']:.2f}, goals under 1 m "
        f"{_fmt(s['raw_over_straight_under_1m_mean'])}; planned over raw length {s['planned_over_raw_total']:.3f}",
        f"- per goal: {s['metres_per_goal']:.2f} m driven, box progress {s['box_progress_per_goal']:.2f} m "
        f"({s['box_progress_per_metre']:.3f} per metre); moving a box usefully {s['share_useful']:.1%}, "
        f"backward {s['share_backward']:.1%}",
        f"- boxes disturbed, diffusion over shortest: {s['boxes_disturbed_ratio']:.3f}; goals disturbing fewer / as "
        f"many / more: {s['goals_disturbing_fewer_equal_more']}",
        f"- collision_any (main body in a static at any physics step): {s['collisions_any']}; paths projected "
        f"{s['paths_projected']}, repaired {s['paths_repaired']}, still blocked {s['paths_blocked_after_feasibility']}",
        f"- collisions where the shortest path also collides: {s['collisions_where_shortest_collides']}; on paths "
        f"the pipeline left blocked: {s['collisions_on_blocked_paths']}, on unblocked paths: "
        f"{s['collisions_on_unblocked_paths']} (collision_any: {s['collisions_any_on_unblocked_paths']}); "
        f"[collisions, goals] by goal kind: {s['collisions_by_goal_kind']}",
    ]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m herd.bench.diffusion_paths", description=__doc__.splitlines()[0])
    parser.add_argument("--run", required=True, help="the diffusion run folder (or a checkpoint folder)")
    parser.add_argument("--dataset", default=None, help="demonstrations (default: the run's trainer.dataset)")
    parser.add_argument("--rooms", type=int, default=25)
    parser.add_argument("--per-room", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--out", type=Path, default=None, help="write results.json, results.md, paths.png here")
    parser.add_argument("--pictures", type=int, default=6)
    parser.add_argument("--checkpoint", default=None, help="goals from this Q policy (default: heuristic goals)")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    from herd.policies import load_policy

    loaded = load_policy(args.run)
    policy = loaded.module
    dataset_path = args.dataset or (loaded.config.get("trainer") or {}).get("dataset")
    command = "python -m herd.bench.diffusion_paths " + " ".join(sys.argv[1:] if argv is None else argv)
    result: dict[str, Any] = {"command": command, "run": str(args.run), "policy": loaded.type}
    result["held_out_demonstrations"] = held_out_demos(policy, DemoDataset(dataset_path, split="val"), args.seed)
    pictures = args.pictures if args.out else 0
    rows, shown = held_out_rooms(policy, args.rooms, args.per_room, args.seed, pictures, checkpoint=args.checkpoint)
    result["held_out_rooms"] = summarise_rooms(rows)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "results.json").write_text(json.dumps(result, indent=1) + "\n")
        (args.out / "results.md").write_text(markdown(result))
        if shown:
            picture(shown, args.out / "paths.png")
    print(json.dumps(result, indent=1) if args.json else markdown(result))


if __name__ == "__main__":
    main()
