"""Two demonstrators side by side on the same rooms and goals: how much box distance each removes per metre.

    python -m herd.bench.demonstrator_pairs --demos 300 --per-room 10 --seed 0 \
        --checkpoint experiments/tables_60k/runs/sam_large_columns_seed0/checkpoints/best --out DIR

Rooms are large_empty (20 boxes, inactivity off, as a collection runs). The goal source (a Q policy with
epsilon 0.1, or heuristic goals) picks each goal in the first demonstrator's world; the room is
snapshotted and restored into a twin world for the second, so both drive from bit-identical states, and
the first one's world carries on to the next goal (as its collection would). Per drive: goal reached,
metres driven (odometry), box progress (the drop of the boxes' shortest-path distance to the receptacle,
a delivered box counting its whole distance), boxes delivered, whether some box moved usefully (its
distance fell by more than `USEFUL` m) or backward (rose by more than `USEFUL` m).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from herd.collect import DEMONSTRATORS
from herd.policies.goal_source import make_goal_source
from herd.world.world import BoxDeliveryWorld

WORLD = {"layout": "large_empty", "inactivity_cutoff": 10**9}
USEFUL = 0.1  # m of a box's receptacle distance that counts as moving it (forward or backward)


def box_moves(world: BoxDeliveryWorld, ids: list[int], distances: np.ndarray) -> np.ndarray:
    """Per box of `ids`: the drop of its receptacle distance since `distances` (a delivered box: all of it)."""
    now = dict(zip(world.scene.box_ids, world.scene.box_centers(), strict=True))
    distance = world.planner.receptacle_distance
    return np.array([d - (distance(now[i]) if i in now else 0.0) for i, d in zip(ids, distances, strict=True)])


def drive_row(world: BoxDeliveryWorld, demonstrator: Any, goal: np.ndarray) -> dict[str, Any]:
    """One drive of `demonstrator` from the world's state now, measured."""
    ids = list(world.scene.box_ids)
    distances = np.array([world.planner.receptacle_distance(c) for c in world.scene.box_centers()])
    drive = demonstrator.drive(world, goal)
    moves = box_moves(world, ids, distances)
    return {
        "reached": bool(drive.reached),
        "metres": float(drive.info["odometry"]),
        "progress": float(moves.sum()),
        "delivered": int(drive.info["boxes_delivered"]),
        "useful": bool(np.any(moves > USEFUL)),
        "backward": bool(np.any(moves < -USEFUL)),
        "points": int(drive.num_points),
        "strategy": str(drive.info.get("strategy", "")),
    }


def run(
    names: tuple[str, str], demos: int, per_room: int, seed: int, checkpoint: str | None, epsilon: float
) -> list[dict[str, Any]]:
    """One row per goal: the two demonstrators' drive rows under `a_` and `b_`."""
    world, twin = BoxDeliveryWorld(WORLD), BoxDeliveryWorld(WORLD)
    source = make_goal_source(WORLD, checkpoint, epsilon, np.random.default_rng(seed))
    first, second = (DEMONSTRATORS[n]() for n in names)
    rows: list[dict[str, Any]] = []
    room = 0
    while len(rows) < demos:
        world.reset(seed=seed * 100_000 + room)
        for _ in range(per_room):
            if world.done or world.num_boxes_left == 0 or len(rows) >= demos:
                break
            goal = np.asarray(source(world), dtype=np.float64)
            snap = world.snapshot()
            twin.restore(snap)
            world.restore(snap)
            row = {"room": room, **{f"b_{k}": v for k, v in drive_row(twin, second, goal).items()}}
            rows.append({**row, **{f"a_{k}": v for k, v in drive_row(world, first, goal).items()}})
        room += 1
    return rows


def summarise(rows: list[dict[str, Any]], side: str) -> dict[str, Any]:
    """The per-drive means and shares of one side ("a" or "b")."""
    col = {k[2:]: np.array([r[k] for r in rows]) for k in rows[0] if k.startswith(side + "_")}
    return {
        "drives": len(rows),
        "goal_reached": float(col["reached"].mean()),
        "metres_per_drive": float(col["metres"].mean()),
        "box_progress_per_drive": float(col["progress"].mean()),
        "box_progress_per_metre": float(col["progress"].sum() / max(col["metres"].sum(), 1e-9)),
        "boxes_delivered_per_drive": float(col["delivered"].mean()),
        "share_useful": float(col["useful"].mean()),
        "share_backward": float(col["backward"].mean()),
        "kept_by_32_points": float(np.mean((col["points"] >= 3) & (col["points"] <= 32))),
        "strategies": dict(Counter(str(s) for s in col["strategy"] if s)),
    }


ROWS = (
    ("goal reached", "goal_reached", "{:.1%}"),
    ("metres per drive", "metres_per_drive", "{:.2f}"),
    ("box progress per drive (m)", "box_progress_per_drive", "{:.2f}"),
    ("box progress per metre driven", "box_progress_per_metre", "{:.3f}"),
    ("boxes delivered per drive", "boxes_delivered_per_drive", "{:.3f}"),
    ("drives moving a box usefully", "share_useful", "{:.1%}"),
    ("drives moving a box backward", "share_backward", "{:.1%}"),
    ("drives kept (3 to 32 points)", "kept_by_32_points", "{:.1%}"),
)


def paired_difference(rows: list[dict[str, Any]], key: str) -> tuple[float, float]:
    """Mean of a - b over the paired drives, and its standard error."""
    d = np.array([r[f"a_{key}"] - r[f"b_{key}"] for r in rows], dtype=np.float64)
    return float(d.mean()), float(d.std(ddof=1) / np.sqrt(len(d))) if len(d) > 1 else float("nan")


def markdown(names: tuple[str, str], rows: list[dict[str, Any]], command: str) -> str:
    """Both sides' summaries as a table, the paired differences and the first side's chosen candidates."""
    a, b = summarise(rows, "a"), summarise(rows, "b")
    lines = [f"`{command}`", "", f"| per drive | {names[0]} | {names[1]} |", "|---|---|---|"]
    lines += [f"| {label} | {fmt.format(a[k])} | {fmt.format(b[k])} |" for label, k, fmt in ROWS]
    (dp, sp), (dm, sm) = paired_difference(rows, "progress"), paired_difference(rows, "metres")
    lines += [
        "",
        f"- {a['drives']} paired drives; {names[0]} - {names[1]} per drive: box progress {dp:+.2f} ± {sp:.2f} m, "
        f"metres driven {dm:+.2f} ± {sm:.2f} (mean ± standard error over the drives)",
        f"- {names[0]}'s chosen candidates: {a['strategies']}",
    ]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m herd.bench.demonstrator_pairs", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--first", default="strategic", choices=sorted(DEMONSTRATORS), help="its world carries on")
    parser.add_argument("--second", default="avoid", choices=sorted(DEMONSTRATORS))
    parser.add_argument("--demos", type=int, default=300, help="paired drives")
    parser.add_argument("--per-room", type=int, default=10, help="goals driven in turn in each room")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--checkpoint", default=None, help="goals from this Q policy (default: heuristic goals)")
    parser.add_argument("--epsilon", type=float, default=0.1)
    parser.add_argument("--out", type=Path, default=None, help="write results.json and results.md here")
    args = parser.parse_args(argv)
    if args.demos < 1 or args.per_room < 1:
        parser.error("--demos and --per-room must be positive")
    if "teleop" in (args.first, args.second):
        parser.error("teleop needs a person at the keyboard: pair two scripted demonstrators")
    names = (args.first, args.second)
    rows = run(names, args.demos, args.per_room, args.seed, args.checkpoint, args.epsilon)
    a, b = summarise(rows, "a"), summarise(rows, "b")
    command = "python -m herd.bench.demonstrator_pairs " + " ".join(sys.argv[1:] if argv is None else argv)
    text = markdown(names, rows, command)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        payload = {"command": command, "names": names, names[0]: a, names[1]: b, "rows": rows}
        (args.out / "results.json").write_text(json.dumps(payload, indent=1) + "\n")
        (args.out / "results.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
