"""A scripted demonstrator that drives to a spatial goal the way the paper's human teleoperator did.

The paper's demonstrations are a human driving to the SAM policy's goal "while strategically considering
the most effective path": smooth paths, avoiding boxes that are better pushed later, grouping boxes
against walls. No human is available here, so this module plans such a path and lets the world's own
controller and physics drive it, recording a point every 0.3 m (reference §11). Heuristics, and why:

1. Boxes cost, walls forbid. Routes are planned by Dijkstra over the cells where the robot's centre is
   at least `wall_clearance` (0.72 m) from static obstacles: there it can turn on the spot without its
   bumper (0.654 m from the centre) grazing a wall, which the world's own 0.659 m c-space, in 0.104 m
   cells, does not guarantee. Each cell costs 1 + a penalty near boxes: `core_weight` within `box_core`
   of a box centre (closer than that, the robot's 1.06 m wide bumper touches the box whatever its
   angle), falling linearly over `box_margin` beyond it (the berth a human keeps). A metre in a box's
   core costs 1 + core_weight metres of floor, so the demonstrator goes around a box whenever the
   detour adds less than about core_weight metres per metre of contact avoided, and pushes through it
   otherwise (a box on the goal itself, a gap too narrow). This is "boxes are obstacles when a box-free
   route exists at modest extra length", made continuous; "modest" is also a hard budget: a route longer
   than `detour_ratio` times the box-blind one plus `detour_extra` is replanned with lighter penalties.
2. Nudge only when cheap. A box that the plain shortest path would push, and whose push (along that path's
   direction there) brings it closer to the receptacle or onto a nearby wall, costs `nudge_weight`
   instead of core_weight: the route then pushes it on the way rather than detour, but no route detours
   to reach it. Pushing it somewhere useless, or into open floor, is what the full weight avoids.
3. Smooth, curvature-limited paths. The grid route is straightened (line-of-sight shortcuts that cost no
   more than the route they replace, so they neither cut into box zones nor leave free space), then
   each corner is replaced by a circular arc of radius `turn_radius` (1 m: the teleop's forward 0.25 m/s
   over its turn 0.25 rad/s), shrunk where the arc would leave free space or cost more than the corner.
   Sampled every `waypoint_spacing` m, consecutive headings then differ by less than the controller's
   15 degree turn-in-place threshold, so the robot drives arcs instead of stopping at corners; only a
   corner too tight for any arc (and the initial heading) is turned on the spot, as a teleoperator would.
4. Safe end. The robot stops within 0.6 m of the goal (the controller's and the teleop's "reached"). A
   goal off the free space (on a wall, in a corner: policies' pixels are clipped to the room) is driven
   into along a straight line, chosen among 36 directions, on which every pose the robot may hold
   (heading within 10 degrees, 5 cm either side) keeps `wall_margin` from every static obstacle until
   it is within reach; the robot lines up on that line `approach_lead` m inside the free space first,
   since the controller cuts a sharp corner by up to its 0.6 m arrival radius. A goal with no such line
   (deep in a corner fillet) ends the drive at its nearest free cell and is reported as not reached.
5. Persistence. A pushed box can block the route (the controller stops at a collision or its step limit);
   the demonstrator then replans from where it is, up to `max_replans` times.

The demonstrator is deterministic: the same world state and goal give the same drive.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

import cv2
import numpy as np
from scipy import ndimage

from herd.data.recording import RECORD_SPACING, Drive
from herd.data.routing import corner_arc, cost_dijkstra, polyline_cost, shortcut
from herd.world.clearance import ROBOT_HULL, polygon_gap
from herd.world.config import PX_PER_M
from herd.world.grid import disk
from herd.world.planning import path_length
from herd.world.recorder import MotionRecorder
from herd.world.world import BoxDeliveryWorld

DISTURB_THRESHOLD = 0.02  # m: a box whose centre moved more than this during a drive was disturbed


@dataclass(frozen=True)
class DemonstratorSettings:
    """Every knob of the scripted demonstrator (recorded in each demonstration's metadata)."""

    turn_radius: float = 1.0  # m, corner arcs (teleop: 0.25 m/s forward over 0.25 rad/s turning)
    box_core: float = 0.9  # m from a box centre within which the robot's bumper touches it
    box_margin: float = 0.5  # m beyond the core over which the box penalty fades out
    core_weight: float = 3.0  # extra cost per metre inside a box's core
    detour_ratio: float = 1.3  # a route around boxes may be this much longer than the box-blind route ...
    detour_extra: float = 1.0  # ... plus this many metres; longer ones are replanned with lighter penalties
    margin_weight: float = 0.5  # extra cost per metre at the inner edge of the margin
    nudge_weight: float = 0.3  # core weight of a box worth pushing along the shortest path
    nudge_progress: float = 0.5  # m of receptacle progress per metre pushed that makes a push useful
    wall_nudge_distance: float = 1.2  # m: a box this close to a wall may be pushed onto it
    shortcut_tolerance: float = 0.02  # a straight shortcut may cost this fraction more than the route
    waypoint_spacing: float = 0.2  # m between the waypoints handed to the controller
    wall_clearance: float = 0.72  # m from the robot's centre to static obstacles on a route (turns on the spot)
    wall_margin: float = 0.05  # m the robot's hull keeps from static obstacles on a final approach
    approach_run: float = 1.0  # m: longest straight final approach off the free space into a wall goal
    approach_lead: float = 1.0  # m of that straight line driven inside the free space first, to line up
    reach: float = 0.6  # m: the goal is reached within this distance (controller and teleop)
    max_replans: int = 3  # extra plans from where the robot stopped, if it stopped short
    record_spacing: float = RECORD_SPACING  # m of robot motion between recorded points (reference: 0.3)
    overhead: bool = False  # also record the overhead channel (96 x 96 uint8) at each point

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.type in ("float", "int") and not (math.isfinite(value) and value >= 0):
                raise ValueError(f"demonstrator setting {f.name} must be a finite number >= 0, got {value!r}")
        for name in ("turn_radius", "waypoint_spacing", "record_spacing", "reach", "box_core"):
            if getattr(self, name) <= 0:
                raise ValueError(f"demonstrator setting {name} must be positive, got {getattr(self, name)!r}")


# --- the demonstrator ---------------------------------------------------------------------------
class ScriptedDemonstrator:
    """Drives the world's robot to a goal along a smooth, box-aware path, recording every 0.3 m."""

    def __init__(self, **settings: Any) -> None:
        known = {f.name for f in fields(DemonstratorSettings)}
        unknown = sorted(set(settings) - known)
        if unknown:
            raise ValueError(f"unknown scripted demonstrator setting(s) {unknown}; known: {sorted(known)}")
        self.config = DemonstratorSettings(**settings)
        self.settings: dict[str, Any] = asdict(self.config)
        self._space: tuple | None = None  # (the room's static map, free cells, nearest free cell)

    # planning ---------------------------------------------------------------------------------
    def cost_map(self, world: BoxDeliveryWorld, route: np.ndarray) -> np.ndarray:
        """Per-cell cost 1 + box penalty (module docstring, heuristics 1 and 2) on the world's map."""
        cfg, geom = self.config, world.geom
        boxes = world.scene.box_centers()
        cost = np.ones((geom.rows, geom.cols))
        if len(boxes) == 0:
            return cost
        centres = geom.pixel_to_world(np.stack(np.mgrid[0 : geom.rows, 0 : geom.cols], axis=-1) + 0.5)
        reach = cfg.box_core + cfg.box_margin
        for box in boxes:
            weight = cfg.nudge_weight if self._worth_nudging(world, box, route) else cfg.core_weight
            lo = geom.world_to_pixel(box + (-reach, reach))
            hi = geom.world_to_pixel(box + (reach, -reach)) + 1
            window = (slice(lo[0], hi[0]), slice(lo[1], hi[1]))
            d = np.hypot(*(centres[window] - box).transpose(2, 0, 1))
            fade = np.clip((reach - d) / max(cfg.box_margin, 1e-9), 0.0, 1.0) * cfg.margin_weight
            pen = np.where(d < cfg.box_core, weight, fade * (weight / cfg.core_weight if cfg.core_weight else 1.0))
            cost[window] = np.maximum(cost[window], 1.0 + pen)
        return cost

    def _worth_nudging(self, world: BoxDeliveryWorld, box: np.ndarray, route: np.ndarray) -> bool:
        """Would the shortest route push this box, usefully (toward the receptacle or onto a near wall)?"""
        cfg = self.config
        a, b = route[:-1], route[1:]
        seg = b - a
        t = np.clip(np.einsum("ij,ij->i", box - a, seg) / np.maximum(np.einsum("ij,ij->i", seg, seg), 1e-12), 0, 1)
        closest = a + t[:, None] * seg
        dist = np.hypot(*(closest - box).T)
        k = int(np.argmin(dist))
        if dist[k] >= cfg.box_core or np.hypot(*seg[k]) < 1e-9:
            return False
        u = seg[k] / np.hypot(*seg[k])
        planner = world.planner
        push = 0.5
        if planner.receptacle_distance(box) - planner.receptacle_distance(box + push * u) >= cfg.nudge_progress * push:
            return True
        clearance, geom = world.cspaces.clearance, world.geom
        here, there = (clearance[tuple(geom.world_to_pixel(p))] for p in (box, box + push * u))
        return bool(here < cfg.wall_nudge_distance and there < here - 0.2 * push)

    def _hull_clear(self, statics: list[np.ndarray], centre: np.ndarray, heading: float) -> bool:
        """The robot's hull at `centre`, headings within 10 degrees of `heading` (the controller stops
        only within 10 degrees of its last segment), 5 cm either side of the line (its tracking), keeps
        wall_margin from every static obstacle."""
        side = np.array([-math.sin(heading), math.cos(heading)])
        for h in heading + np.radians((-10.0, -5.0, 0.0, 5.0, 10.0)):
            hull = ROBOT_HULL @ np.array([[math.cos(h), math.sin(h)], [-math.sin(h), math.cos(h)]])
            for lateral in (-0.05, 0.0, 0.05):
                placed = hull + centre + lateral * side
                if any(polygon_gap(placed, p) < self.config.wall_margin for p in statics):
                    return False
        return True

    def final_approach(
        self, world: BoxDeliveryWorld, goal: np.ndarray, free: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, bool]:
        """(free point to line up at, where the path ends, whether it reaches) for a goal off the free space.

        Heuristic 4: the robot ends a drive into a wall or corner on a straight line from a free point,
        stopping within `reach` of the goal; every pose on that line keeps wall_margin. Of the directions
        (every 10 degrees) that allow it, the one with the shortest run off the free space wins. Without
        one, the drive ends at the goal's nearest free cell (not reached).
        """
        cfg, geom = self.config, world.geom
        statics = [np.asarray(p, dtype=np.float64) for p in world.layout.static_polygons]
        stop = cfg.reach - 0.05  # where the check ends: the robot stops before this, within reach
        best: tuple[float, np.ndarray, np.ndarray] | None = None
        for angle in np.radians(np.arange(0.0, 360.0, 10.0)):
            u = np.array([math.cos(angle), math.sin(angle)])  # driving direction, into the goal
            runs = np.arange(0.0, cfg.approach_run + 1e-9, 0.05)
            line = [goal - (stop + r) * u for r in runs]
            entry = next((k for k, q in enumerate(line) if free[tuple(geom.world_to_pixel(q))]), None)
            if entry is None or (best is not None and runs[entry] >= best[0]):
                continue
            if all(self._hull_clear(statics, q, angle) for q in line[: entry + 1]):
                best = (float(runs[entry]), line[entry], u)
        if best is None:
            i, j = geom.world_to_pixel(goal)
            nearest = self.free_space(world)[1]
            near = geom.pixel_to_world(np.array([nearest[0, i, j], nearest[1, i, j]]) + 0.5)
            return near, near, bool(np.hypot(*(near - goal)) < cfg.reach - 0.05)
        # line up `approach_lead` m before the entry, inside the free space: the controller cuts a sharp
        # corner by up to its 0.6 m arrival radius, and must be back on the line when it leaves the free space
        entry, u = best[1], best[2]
        lead = next(
            (b for b in np.arange(cfg.approach_lead, 0.0, -0.1) if free[tuple(geom.world_to_pixel(entry - b * u))]),
            0.0,
        )
        return entry - lead * u, goal, True

    def free_space(self, world: BoxDeliveryWorld) -> tuple[np.ndarray, np.ndarray]:
        """(free cells, nearest free cell of every cell) for the robot's centre: static obstacles dilated
        by wall_clearance, enough to turn on the spot anywhere (the bumper reaches 0.654 m from the
        centre; the world's c-space, 0.659 m in 0.104 m cells, leaves cells where a turn grazes a wall).
        Computed once per room."""
        if self._space is not None and self._space[0] is world.static_map:
            return self._space[1], self._space[2]
        radius = int(math.ceil(self.config.wall_clearance * PX_PER_M))
        occupied = (world.static_map != 0).astype(np.uint8)
        free = cv2.dilate(occupied, disk(radius)) == 0
        if not free.any():
            free = np.ascontiguousarray(world.cspaces.free, dtype=np.bool_)
        nearest = ndimage.distance_transform_edt(~free, return_distances=False, return_indices=True)
        self._space = (world.static_map, free, nearest)
        return free, nearest

    def plan(self, world: BoxDeliveryWorld, goal: np.ndarray) -> tuple[np.ndarray, bool]:
        """(waypoints (N, 2) from the robot, whether they end within reach of the goal).

        Heuristic 1's detour budget: the route around boxes may be at most detour_ratio times the
        box-blind route plus detour_extra; a longer one is replanned with the box penalties halved, then
        quartered, then off (a teleoperator nudges a box rather than drive a loop round it)."""
        cfg, geom = self.config, world.geom
        start = world.robot_pose[:2].copy()
        goal = np.asarray(goal, dtype=np.float64)
        free = self.free_space(world)[0]
        target, end, reaches, approach = goal, goal, True, False
        if not free[tuple(geom.world_to_pixel(goal))]:  # heuristic 4: a checked straight final approach
            target, end, reaches = self.final_approach(world, goal, free)
            approach = reaches
        penalty = self.cost_map(world, world.planner.shortest_path(start, goal, True)) - 1.0
        blind, blind_reaches = self._route(world, start, target, end, reaches, approach, np.ones_like(penalty))
        budget = cfg.detour_ratio * path_length(blind) + cfg.detour_extra
        for scale in (1.0, 0.5, 0.25):
            path, path_reaches = self._route(world, start, target, end, reaches, approach, 1.0 + scale * penalty)
            if path_length(path) <= budget:
                return path, path_reaches
        return blind, blind_reaches

    def _route(
        self,
        world: BoxDeliveryWorld,
        start: np.ndarray,
        target: np.ndarray,
        end: np.ndarray,
        reaches: bool,
        approach: bool,
        cost: np.ndarray,
    ) -> tuple[np.ndarray, bool]:
        """Cheapest grid route start -> target on `cost`, straightened, rounded and resampled (then -> end)."""
        cfg, geom = self.config, world.geom
        free, nearest = self.free_space(world)

        def snap(xy: np.ndarray) -> tuple[int, int]:
            i, j = geom.world_to_pixel(xy)
            return int(nearest[0, i, j]), int(nearest[1, i, j])

        si, sj = snap(start)
        ti, tj = snap(target)
        g, parent = cost_dijkstra(free, cost, si, sj, ti * geom.cols + tj)
        if not np.isfinite(g[ti * geom.cols + tj]):  # cut off from the robot: the reachable cell nearest it
            g, parent = cost_dijkstra(free, cost, si, sj, -1)
            reached = np.flatnonzero(np.isfinite(g))
            centres = geom.pixel_to_world(np.stack(np.unravel_index(reached, free.shape), axis=-1) + 0.5)
            ti, tj = divmod(int(reached[np.argmin(np.hypot(*(centres - end).T))]), geom.cols)
            target = geom.pixel_to_world(np.array([ti, tj]) + 0.5)
            end, reaches, approach = target, bool(np.hypot(*(target - end)) < cfg.reach - 0.05), False
        cells = [ti * geom.cols + tj]
        while parent[cells[-1]] >= 0:
            cells.append(int(parent[cells[-1]]))
        cells = np.array(cells[::-1])
        g_m = g[cells] / PX_PER_M  # route cost (m) up to each cell
        pts = geom.pixel_to_world(np.stack(np.divmod(cells, geom.cols), axis=-1) + 0.5)
        if len(cells) == 1:  # start and target in one cell
            pts, g_m = np.repeat(pts, 2, axis=0), np.zeros(2)
        pts[0], pts[-1] = start, target
        exempt = self._exempt(start, pts[1], free, geom)
        keep = shortcut(free, cost, pts[:, 0].copy(), pts[:, 1].copy(), g_m, cfg.shortcut_tolerance, exempt)
        corners = pts[keep]
        if approach and np.hypot(*(end - corners[-1])) > 1e-9:
            corners = np.vstack([corners, end])
        # the final approach into a goal off the free space stays the straight line final_approach checked
        curve = self._round_corners(corners, free, cost, exempt, keep_last=approach)
        return self._resample(curve), reaches

    @staticmethod
    def _exempt(start: np.ndarray, first: np.ndarray, free: np.ndarray, geom: Any) -> np.ndarray:
        """A disc around a start off the free space (a robot that stopped near a wall may leave it)."""
        if free[tuple(geom.world_to_pixel(start))]:
            return np.zeros((0, 3))
        return np.array([[start[0], start[1], float(np.hypot(*(first - start))) + 0.15]])

    def _round_corners(
        self, corners: np.ndarray, free: np.ndarray, cost: np.ndarray, exempt: np.ndarray, keep_last: bool = False
    ) -> np.ndarray:
        """Each interior corner as an arc of radius <= turn_radius that stays free and costs no more
        (`keep_last`: the last corner stays sharp)."""
        out = [corners[0]]
        n = len(corners)
        for k in range(1, n - 1):
            if keep_last and k == n - 2:
                out.append(corners[k])
                continue
            prev, here, nxt = corners[k - 1], corners[k], corners[k + 1]
            v_in, v_out = here - prev, nxt - here
            l_in, l_out = np.hypot(*v_in), np.hypot(*v_out)
            if l_in < 1e-9 or l_out < 1e-9:
                continue
            u_in, u_out = v_in / l_in, v_out / l_out
            turn = math.atan2(u_in[0] * u_out[1] - u_in[1] * u_out[0], float(u_in @ u_out))
            if abs(turn) < math.radians(2):
                out.append(here)
                continue
            # legs are shared with the neighbouring corners, except the first and the last
            t_max = min(l_in * (1.0 if k == 1 else 0.5), l_out * (1.0 if k == n - 2 else 0.5))
            tangent = min(self.config.turn_radius * math.tan(abs(turn) / 2), t_max)
            legs = np.stack([here - tangent * u_in, here, here + tangent * u_out])
            leg_cost, _ = polyline_cost(free, cost, legs[:, 0].copy(), legs[:, 1].copy(), 0.05, exempt)
            arc = None
            for _ in range(5):
                cand = corner_arc(here, u_in, u_out, turn, tangent)
                c, ok = polyline_cost(free, cost, cand[:, 0].copy(), cand[:, 1].copy(), 0.05, exempt)
                if ok and c <= leg_cost * (1.0 + self.config.shortcut_tolerance) + 0.01:
                    arc = cand
                    break
                tangent *= 0.5
            out.extend(arc if arc is not None else [here])
        out.append(corners[-1])
        return np.array(out)

    def _resample(self, curve: np.ndarray) -> np.ndarray:
        """Waypoints every ~waypoint_spacing m along the curve, keeping its ends and sharp corners."""
        seg = np.hypot(*np.diff(curve, axis=0).T)
        curve = np.vstack([curve[0], curve[1:][seg > 1e-9]])
        if len(curve) < 2:
            return np.vstack([curve[0], curve[0]])
        d = np.diff(curve, axis=0)
        heads = np.arctan2(d[:, 1], d[:, 0])
        turns = np.abs((np.diff(heads) + math.pi) % (2 * math.pi) - math.pi)
        sharp = np.flatnonzero(turns > math.radians(10)) + 1  # vertices a waypoint must sit on
        s = np.concatenate([[0.0], np.cumsum(np.hypot(*d.T))])
        marks = {0.0, float(s[-1]), *map(float, s[sharp])}
        pieces = sorted(marks)
        samples = []
        for a, b in zip(pieces[:-1], pieces[1:], strict=True):
            n = max(1, int(math.ceil((b - a) / self.config.waypoint_spacing)))
            samples.extend(np.linspace(a, b, n + 1)[:-1])
        samples.append(s[-1])
        out = np.stack([np.interp(samples, s, curve[:, 0]), np.interp(samples, s, curve[:, 1])], axis=1)
        out[0], out[-1] = curve[0], curve[-1]
        return out

    # driving ----------------------------------------------------------------------------------
    def drive(self, world: BoxDeliveryWorld, goal: np.ndarray) -> Drive:
        """Drive the robot to `goal` through the world's controller and physics, recording (reference §11).

        Each plan is one `world.step(path=...)`, so deliveries and the episode's counters stay the
        world's (the episode must not have ended: reset the world when a step reports it done). The
        record: a point every record_spacing m of robot motion with the state then, and the goal as the
        last point with the state at the end.
        """
        cfg = self.config
        goal = np.asarray(goal, dtype=np.float64).reshape(2)
        if not np.all(np.isfinite(goal)):
            raise ValueError(f"goal must be a finite (x, y) point, got {goal!r}")
        start = world.robot_pose[:2].copy()
        watch = DriveWatch(world)
        rec = MotionRecorder(spacing=cfg.record_spacing, overhead=cfg.overhead, on_point=watch)
        shortest = world.planner.shortest_path(start, goal, True)
        info = new_drive_info(float(np.hypot(*np.diff(shortest, axis=0).T).sum()))
        reached = self.drive_to(world, goal, rec, info)
        info.update(watch.finish(world))
        info.setdefault("goal_reachable", True)
        info["reached"] = reached
        return recorded_drive(world, goal, rec, info)

    def drive_to(self, world: BoxDeliveryWorld, goal: np.ndarray, rec: MotionRecorder | None, info: dict) -> bool:
        """Plan and step toward `goal`, replanning where the robot stopped short (heuristic 5); whether it
        ended within reach. Adds to `info`'s counters (plans, planned_length, odometry, ...); also the last
        part of a strategic drive (herd.data.strategic_demonstrator)."""
        cfg = self.config
        reached = bool(np.hypot(*(world.robot_pose[:2] - goal)) < cfg.reach)  # already there: no move
        for _ in range(0 if reached else cfg.max_replans + 1):
            path, reaches = self.plan(world, goal)
            info.setdefault("goal_reachable", reaches)  # a safe final approach exists (heuristic 4)
            if float(np.hypot(*np.diff(path, axis=0).T).sum()) < 1e-3:  # nowhere nearer to go
                break
            r = world.step(path=path, recorder=rec)
            add_step(info, r, path)
            reached = bool(np.hypot(*(world.robot_pose[:2] - goal)) < cfg.reach)
            if reached or not reaches or r.terminated or r.truncated:
                break
        return reached


def recorded_drive(world: BoxDeliveryWorld, goal: np.ndarray, rec: MotionRecorder, info: dict) -> Drive:
    """The Drive of a finished drive: the recorded points, then the goal with the state at the end."""
    overhead = np.stack([*rec.overhead, world.overhead_channel()]) if rec.keep_overhead else None
    return Drive(
        positions=np.array([*rec.positions, goal]),
        states=np.array([*rec.states, world.low_dim_state()]),
        goal=goal,
        overhead=overhead,
        reached=bool(info["reached"]),
        info=info,
    )


def add_step(info: dict, r: Any, path: np.ndarray) -> None:
    """Count one world step of a drive into its info (plans, planned length, odometry, collisions, ...)."""
    info["plans"] += 1
    info["planned_length"] += float(np.hypot(*np.diff(path, axis=0).T).sum())
    info["odometry"] += r.odometry
    info["collision"] |= bool(r.collision or r.collision_any)
    info["physics_steps"] += r.physics_steps
    info["stop_reasons"].append(r.stop_reason)
    info["boxes_delivered"] += r.boxes_delivered


def new_drive_info(shortest_length: float) -> dict[str, Any]:
    """The counters every scripted drive's info starts from."""
    return {
        "shortest_length": shortest_length,
        "planned_length": 0.0,
        "odometry": 0.0,
        "collision": False,
        "physics_steps": 0,
        "plans": 0,
        "stop_reasons": [],
        "boxes_delivered": 0,
    }


def hull_static_gap(world: BoxDeliveryWorld) -> float:
    """Distance (m) from the robot's hull (every shape, rounding excluded) to the nearest static obstacle."""
    x, y, th = world.robot_pose
    c, s = math.cos(th), math.sin(th)
    hull = ROBOT_HULL @ np.array([[c, s], [-s, c]]) + (x, y)
    return min(polygon_gap(hull, np.asarray(p, dtype=np.float64)) for p in world.layout.static_polygons)


class DriveWatch:
    """A recorder's `on_point`: what a drive had moved by its first recorded point (the turn on the spot
    and the first 0.3 m, from where the last drive left the robot), and the hull's closest approach to
    static obstacles at the recorded points and the end."""

    def __init__(self, world: BoxDeliveryWorld) -> None:
        self.ids, self.centres = list(world.scene.box_ids), world.scene.box_centers()
        self.at_start: int | None = None
        self.wall_gap = hull_static_gap(world)

    def __call__(self, world: BoxDeliveryWorld) -> None:
        if self.at_start is None:
            self.at_start = disturbed_boxes(self.ids, self.centres, world)["boxes_disturbed"]
        self.wall_gap = min(self.wall_gap, hull_static_gap(world))

    def finish(self, world: BoxDeliveryWorld) -> dict[str, Any]:
        """boxes_disturbed, box_displacement, box_progress, boxes_disturbed_at_start, wall_gap."""
        out = disturbed_boxes(self.ids, self.centres, world)
        out["boxes_disturbed_at_start"] = out["boxes_disturbed"] if self.at_start is None else self.at_start
        out["wall_gap"] = float(min(self.wall_gap, hull_static_gap(world)))
        return out


def disturbed_boxes(ids_before: list[int], centres_before: np.ndarray, world: BoxDeliveryWorld) -> dict[str, Any]:
    """Boxes moved more than DISTURB_THRESHOLD (delivered ones count), their total displacement, and
    their progress: how much nearer the receptacle they are by the world's box distance (delivered: all)."""
    now = dict(zip(world.scene.box_ids, world.scene.box_centers(), strict=True))
    distance = world.planner.receptacle_distance
    moved, total, progress = 0, 0.0, 0.0
    for box_id, before in zip(ids_before, centres_before, strict=True):
        if box_id not in now:
            moved += 1
            progress += distance(before)
            continue
        d = float(np.hypot(*(now[box_id] - before)))
        total += d
        if d > DISTURB_THRESHOLD:
            moved += 1
            progress += distance(before) - distance(now[box_id])
    return {"boxes_disturbed": int(moved), "box_displacement": total, "box_progress": float(progress)}
