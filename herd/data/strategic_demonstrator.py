"""A demonstrator with the paper's box strategy: it drives to the goal, pushing boxes on the way when it pays.

The paper's human drove to a SAM policy's goals "strategically considering the most effective path to
the goal ... grouping boxes against walls, avoiding interactions with boxes that would be easier to push
later, and pushing multiple boxes at once". The avoiding demonstrator (herd.data.scripted_demonstrator)
only steers round boxes. This one looks ahead instead of guessing: it builds a handful of candidate drives
to the goal, simulates each on a snapshot of the world (restores are bit-identical), and drives the best:

- candidates: the avoiding route; the world's shortest path; for the boxes whose push pays most by a
  straight-line estimate, a route to the pose behind the box, a straight push toward the receptacle (down
  the receptacle distance field), then on to the goal; the same behind a pair of boxes within
  `pair_distance` (pushing both at once) and for the two best boxes in turn; a push of a box onto its
  nearest wall (grouping); and `sampled_routes` routes through random via points;
- score: the boxes' progress toward the receptacle (the drop of their shortest-path distance to it;
  a delivered box counts its whole distance, a box pushed away counts negative: boxes better pushed
  later are left alone) + `wall_bonus` per box newly against a wall - `metre_price` per metre driven -
  `collision_price` per drive with a static collision;
- a candidate must reach the goal without a static collision and stay within `max_length` m (a longer
  drive records more than the 32 points a demonstration may hold); the avoiding route is the fallback.

Deterministic: the same world state and goal give the same drive (the via points are seeded from them).
"""

from __future__ import annotations

import math
import zlib
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from herd.data.recording import Drive
from herd.data.scripted_demonstrator import (
    DemonstratorSettings,
    DriveWatch,
    ScriptedDemonstrator,
    add_step,
    disturbed_boxes,
    new_drive_info,
    recorded_drive,
)
from herd.world.config import BOX_SIZE
from herd.world.recorder import MotionRecorder
from herd.world.world import BoxDeliveryWorld

Stage = tuple[str, np.ndarray]  # ("route", point) | ("push", end point) | ("goal", goal)
DIRECTIONS = np.radians(np.arange(0.0, 360.0, 15.0))
PUSH_CONTACT = 0.31 + BOX_SIZE / 2  # m from the robot's centre to a pushed box's centre (bumper front 0.31)


@dataclass(frozen=True)
class StrategySettings:
    """The strategy's knobs (the avoiding demonstrator's own settings pass through to it)."""

    metre_price: float = 0.7  # score per metre driven: a push must remove more box distance than this per metre
    collision_price: float = 2.0  # score of a drive that touches a static obstacle
    wall_bonus: float = 0.3  # score per box left newly against a wall (easier to deliver along it later)
    wall_touch: float = 0.4  # m from a box centre to the nearest static: the box is against a wall
    push_standoff: float = 1.0  # m behind a box centre where a push starts (room to turn on the spot)
    max_push: float = 3.0  # m: the longest push toward the receptacle
    push_boxes: int = 3  # single-box push candidates (the best by the straight-line estimate)
    pair_distance: float = 1.2  # m: two boxes this close are pushed together
    sampled_routes: int = 2  # routes through random via points
    via_spread: float = 1.5  # m: standard deviation of a via point off the straight line to the goal
    max_length: float = 9.0  # m: a candidate driving farther is not kept (32 recorded points at 0.3 m)
    robot_clearance: float = 0.7  # m from the robot's centre to static obstacles at the end of a push

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"strategic demonstrator setting {f.name} must be a finite number >= 0, got {value!r}")


@dataclass
class Outcome:
    """What one simulated candidate did."""

    name: str
    reached: bool
    odometry: float
    progress: float
    wall_gain: int
    collision: bool
    score: float


class StrategicDemonstrator:
    """Drives to the goal along the best of several simulated candidate drives (module docstring)."""

    def __init__(self, **settings: Any) -> None:
        own = {f.name for f in fields(StrategySettings)}
        avoid = {f.name for f in fields(DemonstratorSettings)}
        unknown = sorted(set(settings) - own - avoid)
        if unknown:
            raise ValueError(f"unknown strategic demonstrator setting(s) {unknown}; known: {sorted(own | avoid)}")
        self.config = StrategySettings(**{k: v for k, v in settings.items() if k in own})
        self.avoid = ScriptedDemonstrator(**{k: v for k, v in settings.items() if k in avoid})
        self.settings: dict[str, Any] = {"strategy": asdict(self.config), **self.avoid.settings}
        self.last_outcomes: list[Outcome] = []  # the candidates of the last drive, best first

    # candidates --------------------------------------------------------------------------------
    def push_direction(self, world: BoxDeliveryWorld, xy: np.ndarray) -> np.ndarray:
        """The unit direction down the receptacle distance field at `xy` (where a push makes most progress)."""
        distance = world.planner.receptacle_distance
        here = distance(xy)
        steps = xy + 0.3 * np.stack([np.cos(DIRECTIONS), np.sin(DIRECTIONS)], axis=1)
        drops = np.array([here - distance(p) for p in steps])
        k = int(np.argmax(drops))
        return np.zeros(2) if drops[k] <= 0 else (steps[k] - xy) / 0.3

    def _robot_free(self, world: BoxDeliveryWorld, xy: np.ndarray) -> bool:
        """The robot's centre at `xy` is inside the room and `robot_clearance` from every static."""
        geom = world.geom
        i, j = geom.world_to_pixel(xy)
        if not (0 <= i < geom.rows and 0 <= j < geom.cols):
            return False
        return bool(world.cspaces.clearance[i, j] >= self.config.robot_clearance)

    def _push(self, world: BoxDeliveryWorld, centre: np.ndarray, u: np.ndarray, length: float) -> list[Stage] | None:
        """Route behind `centre`, then push it `length` m along `u` (waypoints every 0.25 m on the line pull
        the robot onto it), shortened until the robot's centre stays clear of the walls."""
        cfg = self.config
        start = centre - cfg.push_standoff * u
        if not self._robot_free(world, start):
            return None
        while length > 0.25 and not self._robot_free(world, centre + (length - PUSH_CONTACT) * u):
            length -= 0.25
        if length <= 0.25:
            return None
        line = centre + np.arange(-cfg.push_standoff, length - PUSH_CONTACT, 0.25)[:, None] * u
        return [("route", start), ("push", np.vstack([line, centre + (length - PUSH_CONTACT) * u]))]

    def candidates(self, world: BoxDeliveryWorld, goal: np.ndarray) -> dict[str, list[Stage]]:
        """name -> stages; every candidate ends with the avoiding drive to the goal."""
        cfg = self.config
        robot = world.robot_pose[:2].copy()
        end: list[Stage] = [("goal", goal)]
        out: dict[str, list[Stage]] = {"avoid": end, "shortest": [("path", world.plan_path(goal)), *end]}
        boxes = world.scene.box_centers()
        if len(boxes) == 0:
            return out
        distance = world.planner.receptacle_distance
        direct = float(np.hypot(*(goal - robot)))
        pushes: list[tuple[float, int, list[Stage]]] = []
        for k, box in enumerate(boxes):
            left = distance(box)
            u = self.push_direction(world, box)
            if not np.any(u) or not np.isfinite(left):
                continue
            length = min(cfg.max_push, left + 0.2)
            stages = self._push(world, box, u, length)
            if stages is None:
                continue
            detour = np.hypot(*(stages[0][1] - robot)) + length + np.hypot(*(stages[1][1][-1] - goal)) - direct
            pushes.append((length - cfg.metre_price * detour, k, stages))
        pushes.sort(key=lambda p: -p[0])
        for _, k, stages in pushes[: cfg.push_boxes]:
            out[f"push {k}"] = [*stages, *end]
        if len(pushes) >= 2:
            out[f"push {pushes[0][1]} then {pushes[1][1]}"] = [*pushes[0][2], *pushes[1][2], *end]
        out.update(self._pair_pushes(world, boxes, [k for _, k, _ in pushes[:6]], end))
        wall = self._wall_push(world, boxes, robot, goal)
        if wall is not None:
            out[wall[0]] = [*wall[1], *end]
        rng = np.random.default_rng(zlib.crc32(np.concatenate([world.robot_pose, goal]).tobytes()))
        normal = np.array([-(goal - robot)[1], (goal - robot)[0]]) / max(direct, 1e-9)
        for n in range(cfg.sampled_routes):
            via = (robot + goal) / 2 + rng.normal(0.0, cfg.via_spread) * normal
            if self._robot_free(world, via):
                out[f"via {n}"] = [("route", via), *end]
        return out

    def _pair_pushes(
        self, world: BoxDeliveryWorld, boxes: np.ndarray, best: list[int], end: list[Stage]
    ) -> dict[str, list[Stage]]:
        """Pushes behind the middle of two near boxes among the best single pushes (both at once)."""
        cfg, out = self.config, {}
        for a_i, a in enumerate(best):
            for b in best[a_i + 1 :]:
                if np.hypot(*(boxes[a] - boxes[b])) > cfg.pair_distance or len(out) >= 2:
                    continue
                middle = (boxes[a] + boxes[b]) / 2
                u = self.push_direction(world, middle)
                if not np.any(u):
                    continue
                # stand off behind the rearmost of the two along u
                back = min(float((boxes[a] - middle) @ u), float((boxes[b] - middle) @ u))
                stages = self._push(
                    world, middle + back * u, u, min(cfg.max_push, world.planner.receptacle_distance(middle))
                )
                if stages is not None:
                    out[f"pair {a}+{b}"] = [*stages, *end]
        return out

    def _wall_push(
        self, world: BoxDeliveryWorld, boxes: np.ndarray, robot: np.ndarray, goal: np.ndarray
    ) -> tuple[str, list[Stage]] | None:
        """Push the box nearest the way to the goal that lies within 1.5 m of a wall, onto that wall."""
        cfg, geom = self.config, world.geom
        clearance = world.cspaces.clearance
        seg = goal - robot
        t = np.clip(((boxes - robot) @ seg) / max(float(seg @ seg), 1e-12), 0.0, 1.0)
        off = np.hypot(*(boxes - (robot + t[:, None] * seg)).T)
        for k in np.argsort(off)[:3]:
            box = boxes[k]
            i, j = geom.world_to_pixel(box)
            gap = float(clearance[i, j])
            if not (cfg.wall_touch < gap < 1.5):
                continue
            samples = box + gap * np.stack([np.cos(DIRECTIONS), np.sin(DIRECTIONS)], axis=1)
            near = [float(clearance[tuple(geom.world_to_pixel(p))]) for p in samples]
            u = samples[int(np.argmin(near))] - box
            u /= max(float(np.hypot(*u)), 1e-9)
            stages = self._push(world, box, u, gap - BOX_SIZE / 2)
            if stages is not None:
                return f"wall {k}", stages
        return None

    # simulation ---------------------------------------------------------------------------------
    def _run(self, world: BoxDeliveryWorld, stages: list[Stage], rec: MotionRecorder | None, info: dict) -> bool:
        """Drive the stages in the world; whether the robot ended within reach of the goal."""
        reached = False
        for kind, target in stages:
            if world.done:  # the room's episode ended on the way (every box delivered)
                break
            if kind == "goal":
                reached = self.avoid.drive_to(world, target, rec, info)
                continue
            if kind == "route":
                path, _ = self.avoid.plan(world, target)
            elif kind == "push":
                path = np.vstack([world.robot_pose[:2], target])
            else:  # "path": the waypoints from the robot (their first point is where it stands)
                path = np.vstack([world.robot_pose[:2], target[1:]])
            if float(np.hypot(*np.diff(path, axis=0).T).sum()) < 1e-3:
                continue
            add_step(info, world.step(path=path, recorder=rec), path)
        return reached

    def _against_wall(self, world: BoxDeliveryWorld) -> set[int]:
        geom, clearance = world.geom, world.cspaces.clearance
        return {
            box_id
            for box_id, c in zip(world.scene.box_ids, world.scene.box_centers(), strict=True)
            if clearance[tuple(geom.world_to_pixel(c))] <= self.config.wall_touch
        }

    def simulate(self, world: BoxDeliveryWorld, name: str, stages: list[Stage]) -> Outcome:
        """Drive one candidate from the world's state now, and score it (the world is left where it ended)."""
        cfg = self.config
        ids, centres, walled = list(world.scene.box_ids), world.scene.box_centers(), self._against_wall(world)
        info = new_drive_info(0.0)
        reached = self._run(world, stages, None, info)
        progress = disturbed_boxes(ids, centres, world)["box_progress"]
        wall_gain = len((self._against_wall(world) & set(ids)) - walled)
        score = (
            progress
            + cfg.wall_bonus * wall_gain
            - cfg.metre_price * info["odometry"]
            - cfg.collision_price * float(info["collision"])
        )
        return Outcome(name, reached, info["odometry"], progress, wall_gain, bool(info["collision"]), score)

    def drive(self, world: BoxDeliveryWorld, goal: np.ndarray) -> Drive:
        """Simulate every candidate from a snapshot, then drive the best from the same snapshot, recording."""
        goal = np.asarray(goal, dtype=np.float64).reshape(2)
        if not np.all(np.isfinite(goal)):
            raise ValueError(f"goal must be a finite (x, y) point, got {goal!r}")
        snap = world.snapshot()
        world.restore(snap)  # every candidate, and the drive, starts from a restored state
        options = self.candidates(world, goal)
        outcomes = []
        for name, stages in options.items():
            world.restore(snap)
            outcomes.append(self.simulate(world, name, stages))
        limit = self.config.max_length
        kept = [o for o in outcomes if o.reached and not o.collision and o.odometry <= limit] or outcomes[:1]
        best = max(kept, key=lambda o: o.score)
        self.last_outcomes = sorted(outcomes, key=lambda o: -o.score)
        world.restore(snap)
        shortest = world.planner.shortest_path(world.robot_pose[:2], goal, True)
        info = new_drive_info(float(np.hypot(*np.diff(shortest, axis=0).T).sum()))
        watch = DriveWatch(world)
        cfg = self.avoid.config
        rec = MotionRecorder(spacing=cfg.record_spacing, overhead=cfg.overhead, on_point=watch)
        reached = self._run(world, options[best.name], rec, info)
        info.update(watch.finish(world))
        info.setdefault("goal_reachable", True)
        info.update(reached=reached, strategy=best.name.split(" ")[0], candidates=len(options), score=best.score)
        return recorded_drive(world, goal, rec, info)
