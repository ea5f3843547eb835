"""The scripted demonstrator's quality, paired against the plain shortest path from the same world state.

    python -m herd.bench.demonstrator --demos 500 --per-room 5 --seed 0 --json --out experiments/demonstrator

Rooms are large_empty (20 boxes, 10 x 10 m; inactivity off, as in the reference's collection). In each
room the goal source picks `per_room` goals in turn, as a collection does; before each drive the room is
snapshotted and restored twice, into the demonstrator's world and into a second world that follows the
world's shortest path to the same goal (the SAM low level), so both start from bit-identical states.
The demonstrator's world carries on to the next goal. Measured per pair: goal reached (within 0.6 m),
collisions with static obstacles (the main body penetrating one at any physics step; also the closest
gap between the whole hull and a static at the recorded points and the end), driven length,
boxes disturbed (centre moved > 2 cm, delivered ones count), the turning between recorded points, the
recorded points and the wall time of the drive alone.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from herd.data.recording import MAX_POINTS, MIN_POINTS, RECORD_SPACING
from herd.data.scripted_demonstrator import DriveWatch, ScriptedDemonstrator
from herd.policies.goal_source import make_goal_source
from herd.world.recorder import MotionRecorder
from herd.world.world import BoxDeliveryWorld

WORLD = {"layout": "large_empty", "inactivity_cutoff": 10**9}
REACH = 0.6


def shortest_drive(world: BoxDeliveryWorld, goal: np.ndarray) -> dict[str, Any]:
    """Follow the world's shortest path to `goal` once (what SAM's low level does), measured as a drive."""
    watch = DriveWatch(world)
    rec = MotionRecorder(spacing=RECORD_SPACING, on_point=watch)
    start = time.perf_counter()
    path = world.plan_path(goal)
    r = world.step(path=path, recorder=rec)
    seconds = time.perf_counter() - start
    reached = bool(np.hypot(*(world.robot_pose[:2] - goal)) < REACH)
    return {
        "reached": reached,
        "collision": bool(r.collision or r.collision_any),
        "odometry": r.odometry,
        "planned_length": float(np.hypot(*np.diff(path, axis=0).T).sum()),
        "points": np.array([*rec.positions, goal]),
        "seconds": seconds,
        "path": path,
        **watch.finish(world),
    }


def turning(points: np.ndarray) -> np.ndarray:
    """Absolute heading change (degrees) at each interior recorded point."""
    d = np.diff(points, axis=0)
    d = d[np.hypot(*d.T) > 1e-6]
    if len(d) < 2:
        return np.zeros(0)
    heads = np.arctan2(d[:, 1], d[:, 0])
    return np.degrees(np.abs((np.diff(heads) + math.pi) % (2 * math.pi) - math.pi))


def run(
    demos: int,
    per_room: int,
    seed: int,
    checkpoint: str | None = None,
    epsilon: float = 0.1,
    settings: dict | None = None,
    pictures: int = 0,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """(one row per demonstration, the drives kept for pictures)."""
    world, twin = BoxDeliveryWorld(WORLD), BoxDeliveryWorld(WORLD)
    source = make_goal_source(WORLD, checkpoint, epsilon, np.random.default_rng(seed))
    demonstrator = ScriptedDemonstrator(**(settings or {}))
    rows: list[dict[str, Any]] = []
    shown: list[dict[str, Any]] = []
    room = 0
    while len(rows) < demos:
        world.reset(seed=seed * 100_000 + room)
        for _ in range(per_room):
            if world.num_boxes_left == 0 or len(rows) >= demos:
                break
            goal = np.asarray(source(world), dtype=np.float64)
            snap = world.snapshot()
            twin.restore(snap)
            world.restore(snap)
            frame = world.render() if len(shown) < pictures else None
            start = time.perf_counter()
            drive = demonstrator.drive(world, goal)
            seconds = time.perf_counter() - start
            base = shortest_drive(twin, goal)
            info = drive.info
            rows.append(
                {
                    "room": room,
                    "goal_kind": str(getattr(source, "last_kind", None) or "policy"),
                    "goal_distance": float(np.hypot(*(goal - snap.robot_pose[:2]))),
                    "reached": drive.reached,
                    "goal_reachable": info["goal_reachable"],
                    "collision": info["collision"],
                    "wall_gap": info["wall_gap"],
                    "odometry": info["odometry"],
                    "planned_length": info["planned_length"],
                    "shortest_length": info["shortest_length"],
                    "boxes_disturbed": info["boxes_disturbed"],
                    "boxes_disturbed_at_start": info["boxes_disturbed_at_start"],
                    "box_displacement": info["box_displacement"],
                    "box_progress": info["box_progress"],
                    "boxes_delivered": info["boxes_delivered"],
                    "plans": info["plans"],
                    "points": drive.num_points,
                    "seconds": seconds,
                    "turn_mean": float(np.mean(turning(drive.positions[:-1]))) if drive.num_points > 3 else 0.0,
                    "sharp_turns": int(np.sum(turning(drive.positions[:-1]) > 30)),
                    "base_reached": base["reached"],
                    "base_collision": base["collision"],
                    "base_wall_gap": base["wall_gap"],
                    "base_odometry": base["odometry"],
                    "base_boxes_disturbed": base["boxes_disturbed"],
                    "base_boxes_disturbed_at_start": base["boxes_disturbed_at_start"],
                    "base_box_displacement": base["box_displacement"],
                    "base_box_progress": base["box_progress"],
                    "base_points": len(base["points"]),
                    "base_seconds": base["seconds"],
                    "base_turn_mean": float(np.mean(turning(base["points"][:-1]))) if len(base["points"]) > 3 else 0.0,
                    "base_sharp_turns": int(np.sum(turning(base["points"][:-1]) > 30)),
                }
            )
            if frame is not None:
                moved = _moved_boxes(snap, world)
                shown.append(
                    {"frame": frame, "snap": snap, "drive": drive, "base": base, "row": rows[-1], "moved": moved}
                )
        room += 1
    return rows, shown


def _moved_boxes(snap: Any, world: BoxDeliveryWorld) -> np.ndarray:
    """(k, 4, 2) vertices, at the end of the drive, of the boxes it moved more than 2 cm."""
    before = dict(zip(snap.box_ids, snap.box_poses[:, :2], strict=True))
    verts = world.scene.box_vertices()
    keep = [
        i
        for i, (b, c) in enumerate(zip(world.scene.box_ids, world.scene.box_centers(), strict=True))
        if np.hypot(*(c - before[b])) > 0.02
    ]
    return verts[keep]


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The figures of experiments/demonstrator/README.md, from the per-demonstration rows."""
    col = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    n = len(rows)
    both = col["reached"] & col["base_reached"]
    # per demo only where the shortest path drives 1 m or more: a ratio to a few centimetres means nothing
    long = both & (col["base_odometry"] >= 1.0)
    ratio = col["odometry"][long] / col["base_odometry"][long]
    planned = col["planned_length"] / np.maximum(col["shortest_length"], 1e-9)
    kinds = sorted({str(k) for k in col["goal_kind"]})
    dist, base_dist = col["boxes_disturbed"], col["base_boxes_disturbed"]
    pushes = base_dist > 0
    return {
        "demos": n,
        "rooms": int(col["room"].max()) + 1,
        "reached_rate": float(col["reached"].mean()),
        "reached_rate_shortest": float(col["base_reached"].mean()),
        # goals with a final approach that keeps the hull off every static (others lie deep in a corner)
        "goals_reachable": int(col["goal_reachable"].sum()),
        "reached_rate_reachable": float(col["reached"][col["goal_reachable"]].mean()),
        "reached_rate_by_goal_kind": {k: float(col["reached"][col["goal_kind"] == k].mean()) for k in kinds},
        "goal_kind_counts": {k: int(np.sum(col["goal_kind"] == k)) for k in kinds},
        "boxes_disturbed_by_goal_kind": {
            k: [float(dist[col["goal_kind"] == k].mean()), float(base_dist[col["goal_kind"] == k].mean())]
            for k in kinds
        },
        "collisions": int(col["collision"].sum()),
        "collisions_shortest": int(col["base_collision"].sum()),
        # the hull (bumper and wheels too, which pymunk lets pass through walls) within 4 cm of a static:
        # touching, with the 2 cm rounding of the robot's shapes and of the corner fillets
        "wall_touches": int(np.sum(col["wall_gap"] < 0.04)),
        "wall_touches_shortest": int(np.sum(col["base_wall_gap"] < 0.04)),
        "wall_gap_min": float(col["wall_gap"].min()),
        "wall_gap_min_shortest": float(col["base_wall_gap"].min()),
        "length_ratio_driven_total": float(col["odometry"][both].sum() / max(col["base_odometry"][both].sum(), 1e-9)),
        "length_ratio_driven_mean": float(ratio.mean()),
        "length_ratio_driven_median": float(np.median(ratio)),
        "length_ratio_driven_p90": float(np.quantile(ratio, 0.9)),
        "length_ratio_planned_mean": float(planned.mean()),
        "boxes_disturbed_mean": float(dist.mean()),
        "boxes_disturbed_mean_shortest": float(base_dist.mean()),
        "boxes_disturbed_ratio": float(dist.sum() / max(base_dist.sum(), 1)),
        # before the first recorded point: the turn on the spot and the first 0.3 m, from where the last
        # drive left the robot (often touching the box it pushed)
        "boxes_disturbed_at_start_mean": float(col["boxes_disturbed_at_start"].mean()),
        "boxes_disturbed_at_start_mean_shortest": float(col["base_boxes_disturbed_at_start"].mean()),
        "boxes_disturbed_after_start_ratio": float(
            (dist - col["boxes_disturbed_at_start"]).sum()
            / max((base_dist - col["base_boxes_disturbed_at_start"]).sum(), 1)
        ),
        "box_displacement_mean": float(col["box_displacement"].mean()),
        "box_displacement_mean_shortest": float(col["base_box_displacement"].mean()),
        "box_progress_mean": float(col["box_progress"].mean()),
        "box_progress_mean_shortest": float(col["base_box_progress"].mean()),
        "demos_disturbing_fewer_equal_more": [
            int(np.sum(dist < base_dist)),
            int(np.sum(dist == base_dist)),
            int(np.sum(dist > base_dist)),
        ],
        "where_shortest_disturbs": {
            "demos": int(pushes.sum()),
            "boxes_disturbed_mean": float(dist[pushes].mean()) if pushes.any() else None,
            "boxes_disturbed_mean_shortest": float(base_dist[pushes].mean()) if pushes.any() else None,
        },
        "boxes_delivered": int(col["boxes_delivered"].sum()),
        "replanned_demos": int(np.sum(col["plans"] > 1)),
        "points_mean": float(col["points"].mean()),
        "kept_rate": float(np.mean((col["points"] >= MIN_POINTS) & (col["points"] <= MAX_POINTS))),
        "turn_per_point_deg_mean": float(col["turn_mean"].mean()),
        "turn_per_point_deg_mean_shortest": float(col["base_turn_mean"].mean()),
        "sharp_turns_per_demo": float(col["sharp_turns"].mean()),
        "sharp_turns_per_demo_shortest": float(col["base_sharp_turns"].mean()),
        "seconds_per_demo_mean": float(col["seconds"].mean()),
        "seconds_per_demo_p95": float(np.quantile(col["seconds"], 0.95)),
        "seconds_per_shortest_drive_mean": float(col["base_seconds"].mean()),
    }


def _to_image(xy: np.ndarray, px_per_m: float) -> np.ndarray:
    """World metres -> pixel (u, v) of a render_frame picture of the 10 x 10 m room (0.5 m margin)."""
    return np.round((np.asarray(xy) * (1, -1) + 5.5) * px_per_m).astype(np.int32)


def picture(shown: list[dict[str, Any]], path: Path, columns: int = 3) -> None:
    """Drives drawn over their rooms at the start of the drive: demonstrator (blue, its recorded points),
    shortest path (red, planned), goal (black); blue outlines: where the demonstrator left boxes it moved."""
    import cv2

    frames = []
    for item in shown:
        img = item["frame"].copy()
        px = img.shape[1] / 11.0  # render_frame: 10 m room + 0.5 m margin each side
        cv2.polylines(img, [_to_image(item["base"]["path"], px)], False, (220, 40, 40), 2, cv2.LINE_AA)
        pts = _to_image(np.vstack([item["snap"].robot_pose[:2], item["drive"].positions]), px)
        cv2.polylines(img, [pts], False, (30, 60, 230), 2, cv2.LINE_AA)
        for p in pts[1:-1]:
            cv2.circle(img, (int(p[0]), int(p[1])), 3, (30, 60, 230), -1, cv2.LINE_AA)
        cv2.circle(img, (int(pts[-1, 0]), int(pts[-1, 1])), 6, (0, 0, 0), -1, cv2.LINE_AA)
        for box in item["moved"]:
            cv2.polylines(img, [_to_image(box, px)], True, (30, 60, 230), 2, cv2.LINE_AA)
        row = item["row"]
        moved, base = row["boxes_disturbed"], row["base_boxes_disturbed"]
        label = f"{row['goal_kind']} goal: {moved} boxes moved ({base} by the shortest path)"
        cv2.putText(img, label, (8, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
        frames.append(img)
    while len(frames) % columns:
        frames.append(np.full_like(frames[0], 255))
    grid = np.vstack([np.hstack(frames[i : i + columns]) for i in range(0, len(frames), columns)])
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), cv2.cvtColor(grid, cv2.COLOR_RGB2BGR))


ROWS = (  # (label, demonstrator key, shortest-path key, format)
    ("goal reached (within 0.6 m)", "reached_rate", "reached_rate_shortest", "{:.1%}"),
    ("demos with a static collision", "collisions", "collisions_shortest", "{}"),
    ("demos whose hull came within 4 cm of a static", "wall_touches", "wall_touches_shortest", "{}"),
    ("closest hull-static gap (m)", "wall_gap_min", "wall_gap_min_shortest", "{:.3f}"),
    ("boxes disturbed per demo", "boxes_disturbed_mean", "boxes_disturbed_mean_shortest", "{:.2f}"),
    (
        "boxes disturbed before the first recorded point",
        "boxes_disturbed_at_start_mean",
        "boxes_disturbed_at_start_mean_shortest",
        "{:.2f}",
    ),
    ("box displacement per demo (m)", "box_displacement_mean", "box_displacement_mean_shortest", "{:.2f}"),
    ("box progress to the receptacle per demo (m)", "box_progress_mean", "box_progress_mean_shortest", "{:.3f}"),
    ("turn between recorded segments (deg)", "turn_per_point_deg_mean", "turn_per_point_deg_mean_shortest", "{:.1f}"),
    ("turns > 30 deg per demo", "sharp_turns_per_demo", "sharp_turns_per_demo_shortest", "{:.2f}"),
    ("seconds per drive (mean)", "seconds_per_demo_mean", "seconds_per_shortest_drive_mean", "{:.3f}"),
)


def markdown(summary: dict[str, Any], command: str) -> str:
    """The summary as a markdown table plus the ratios, with the command that produced it."""
    s = summary
    lines = [f"`{command}`", "", "| metric | demonstrator | shortest path |", "|---|---|---|"]
    lines += [f"| {name} | {fmt.format(s[a])} | {fmt.format(s[b])} |" for name, a, b, fmt in ROWS]
    where = s["where_shortest_disturbs"]
    reach = {k: round(v, 4) for k, v in s["reached_rate_by_goal_kind"].items()}
    lines += [
        "",
        f"- {s['demos']} demos in {s['rooms']} rooms; goal kinds {s['goal_kind_counts']}; reached by kind {reach}",
        f"- goals with a safe final approach: {s['goals_reachable']}, reached {s['reached_rate_reachable']:.1%}",
        f"- driven length over the shortest path's (pairs where both reached): total "
        f"{s['length_ratio_driven_total']:.3f}, per demo (shortest >= 1 m) mean {s['length_ratio_driven_mean']:.3f}, "
        "median "
        f"{s['length_ratio_driven_median']:.3f}, p90 {s['length_ratio_driven_p90']:.3f}; planned length over the "
        f"shortest path's: {s['length_ratio_planned_mean']:.3f}",
        f"- boxes disturbed, demonstrator over shortest path: {s['boxes_disturbed_ratio']:.3f} "
        f"(after the first recorded point: {s['boxes_disturbed_after_start_ratio']:.3f}); demos disturbing "
        f"fewer / as many / more: {s['demos_disturbing_fewer_equal_more']}",
        f"- where the shortest path disturbs a box ({where['demos']} demos): {where['boxes_disturbed_mean']:.2f} "
        f"vs {where['boxes_disturbed_mean_shortest']:.2f} boxes",
        f"- recorded points per demo {s['points_mean']:.1f}, kept by the 3..32 rule {s['kept_rate']:.1%}; "
        f"demos replanned {s['replanned_demos']}; boxes delivered {s['boxes_delivered']}; "
        f"seconds per drive p95 {s['seconds_per_demo_p95']:.3f}",
    ]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m herd.bench.demonstrator", description=__doc__.splitlines()[0])
    parser.add_argument("--demos", "--episodes", type=int, default=500, help="demonstrations measured")
    parser.add_argument("--per-room", type=int, default=5, help="goals driven in turn in each room")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--checkpoint", default=None, help="goals from this Q policy (default: heuristic goals)")
    parser.add_argument("--epsilon", type=float, default=0.1)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a demonstrator setting")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--out", type=Path, default=None, help="write results.json, results.md, demos.png here")
    parser.add_argument("--pictures", type=int, default=6, help="drives drawn into demos.png (with --out)")
    args = parser.parse_args(argv)
    if args.demos < 1 or args.per_room < 1:
        parser.error("--demos and --per-room must be positive")
    settings = {}
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep:
            parser.error(f"--set expects KEY=VALUE, got {item!r}")
        settings[key] = json.loads(value)
    rows, shown = run(
        args.demos, args.per_room, args.seed, args.checkpoint, args.epsilon, settings, args.pictures if args.out else 0
    )
    summary = summarise(rows)
    command = "python -m herd.bench.demonstrator " + " ".join(sys.argv[1:] if argv is None else argv)
    summary["settings"] = ScriptedDemonstrator(**settings).settings
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "results.json").write_text(json.dumps({"command": command, **summary}, indent=1) + "\n")
        (args.out / "results.md").write_text(markdown(summary, command))
        if shown:
            picture(shown, args.out / "demos.png")
    print(json.dumps(summary, indent=1) if args.json else markdown(summary, command))


if __name__ == "__main__":
    main()
