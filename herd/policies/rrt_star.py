"""RRT* in the room's configuration space: the planner of the `rrt` baseline (reference §12).

The authors' RRT baseline (HeRD repository, `benchmark/rrt/sampling_pushing_planner.py`, 2026) replaces
the diffusion model with an RRT* planner: goal-biased samples, steering by a fixed step, up to 10 nodes
within twice the step as candidate parents and for rewiring, static obstacles as forbidden
space, and boxes as *costs*, not obstacles (their "deviation heuristic"): an edge that passes within two
box radii of a box centre costs half its length when it pushes that box towards the receptacle and 50
times its length when it pushes it elsewhere. The search stops at the first node within one step of the
goal, and the tree path is resampled to the diffusion horizon (32 points evenly spaced by arc length).

This planner does the same in metres on the world's robot c-space (`ConfigSpaces.free`, the statics
already dilated by the robot radius), vectorised with numpy. Where theirs differs, this one:

- plans in metres, where theirs mixes units: it plans in grid pixels, but its step (0.15), goal tolerance
  and box radius are metre values and its statics are inflated by `robot_radius / 0.1 m` pixels;
- samples inside the free space's bounding box, not over the whole padded map;
- takes the nearest nodes of the neighbourhood as candidates (theirs: the cheapest);
- checks edges every `collision_resolution` metres (theirs stores that value but checks 20 points);
- makes the push multiplier order-free (any harmful push: 50x, else any helpful one: 0.5x; theirs
  depends on the order of the boxes) and passes a rewired node's cost change on to its subtree;
- ends the path exactly at the goal (theirs at the first node within the tolerance);
- raises PlanningError for a start or goal outside the free space (theirs returns a straight line).

`boxes="obstacle"` treats boxes as forbidden discs of radius `box_radius + robot_radius` instead (an
alternative reading of the reference's settings, not what the authors' code does).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from herd.world.config import PX_PER_M
from herd.world.grid import MapGeometry

BOX_MODES = ("cost", "obstacle")


class PlanningError(ValueError):
    """The start or goal lies outside the free space, so no tree can grow from or reach it."""


@dataclass(frozen=True)
class RRTStarSettings:
    """The authors' settings (reference §12) and the deviation heuristic's constants from their planner."""

    max_iter: int = 5000
    step: float = 0.15  # m: the longest tree edge
    goal_sample_rate: float = 0.15
    rewire_radius_factor: float = 2.0  # neighbourhood radius = factor x step
    collision_resolution: float = 0.05  # m between the points checked along an edge
    box_radius: float = 0.22  # m: an edge within 2 x this of a box centre pushes it (cost mode)
    robot_radius: float = 0.66  # m: boxes' inflation in obstacle mode (the c-space already holds it for statics)
    goal_tolerance: float | None = None  # m; None: the step
    neighbours: int = 10  # candidate parents / rewiring candidates per new node, the nearest first
    boxes: str = "cost"  # "cost": deviation heuristic (the authors'); "obstacle": forbidden discs
    horizon: int = 32  # waypoints returned (the diffusion policy's horizon, herd.envs.specs.MAX_WAYPOINTS)
    push_alignment: float = 0.05  # cosine above which a push counts as towards the receptacle
    good_push_factor: float = 0.5
    bad_push_factor: float = 50.0

    def __post_init__(self) -> None:
        positive = ("step", "collision_resolution", "box_radius", "good_push_factor", "bad_push_factor")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"rrt.{name} must be positive, got {getattr(self, name)}")
        if self.max_iter < 1 or self.neighbours < 1 or self.horizon < 2:
            raise ValueError("rrt.max_iter and rrt.neighbours must be >= 1 and rrt.horizon >= 2")
        if not 0 <= self.goal_sample_rate <= 1:
            raise ValueError(f"rrt.goal_sample_rate must be in [0, 1], got {self.goal_sample_rate}")
        if self.rewire_radius_factor < 1:  # the nearest node (within one step) must be a candidate parent
            raise ValueError(f"rrt.rewire_radius_factor must be >= 1, got {self.rewire_radius_factor}")
        if self.robot_radius < 0 or (self.goal_tolerance is not None and not self.goal_tolerance > 0):
            raise ValueError("rrt.robot_radius must be >= 0 and rrt.goal_tolerance positive (or None)")
        if self.boxes not in BOX_MODES:
            raise ValueError(f"rrt.boxes must be one of {BOX_MODES}, got {self.boxes!r}")

    @classmethod
    def from_dict(cls, values: Mapping[str, Any] | None) -> RRTStarSettings:
        """Settings from a config section (e.g. a run's `rrt`); an unknown key is an error, not ignored."""
        values = dict(values or {})
        unknown = sorted(set(values) - {f.name for f in fields(cls)})
        if unknown:
            raise ValueError(f"unknown rrt setting(s) {unknown}")
        return cls(**values)

    @property
    def tolerance(self) -> float:
        return self.step if self.goal_tolerance is None else self.goal_tolerance


@dataclass(frozen=True)
class RRTPath:
    """A planned path and how the search went."""

    waypoints: np.ndarray  # float64 (horizon, 2): `nodes` resampled evenly by arc length, ends exact
    nodes: np.ndarray  # float64 (M, 2): the tree path, start first; edges <= factor x step, the goal link <= tolerance
    reached: bool  # False: max_iter ran out and the path ends at the node nearest the goal
    iterations: int
    tree_size: int
    cost: float  # the path's cost (its length, weighted by the push multipliers in cost mode)


class OccupancyGrid:
    """`free_at(points)`: do world points lie in free pixels of a bool (rows, cols) map (MapGeometry pixels)?"""

    def __init__(self, free: np.ndarray, geom: MapGeometry) -> None:
        free = np.asarray(free, dtype=bool)
        if free.shape != (geom.rows, geom.cols):
            raise ValueError(f"free map of shape {free.shape} does not match {geom}")
        if not free.any():
            raise ValueError("the free map has no free pixel")
        self.free, self.geom = free, geom
        rows, cols = np.nonzero(free)  # bounding box of the free pixels, in metres (pixel corners)
        self.lo = geom.pixel_to_world(np.array([rows.max() + 1, cols.min()])).astype(np.float64)
        self.hi = geom.pixel_to_world(np.array([rows.min(), cols.max() + 1])).astype(np.float64)
        # One blocked pixel around the map: a point of the bounding box then never needs a bounds check.
        self._padded = np.pad(free, 1).ravel()
        self._stride = geom.cols + 2
        self._row0, self._col0 = geom.rows / 2 + 1, geom.cols / 2 + 1

    def free_at(self, xy: np.ndarray) -> np.ndarray:
        """(...,) bool for (..., 2) world points; outside the map counts as blocked."""
        xy = np.asarray(xy, dtype=np.float64)
        i = np.floor(self.geom.rows / 2 - xy[..., 1] * PX_PER_M).astype(np.int64)
        j = np.floor(self.geom.cols / 2 + xy[..., 0] * PX_PER_M).astype(np.int64)
        inside = (i >= 0) & (i < self.geom.rows) & (j >= 0) & (j < self.geom.cols)
        return inside & self.free[np.clip(i, 0, self.geom.rows - 1), np.clip(j, 0, self.geom.cols - 1)]

    def free_in_box(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """free_at for points inside [lo, hi] (the planner's only ones), without the bounds arithmetic."""
        i = np.floor(self._row0 - y * PX_PER_M).astype(np.int64)
        j = np.floor(self._col0 + x * PX_PER_M).astype(np.int64)
        return self._padded[i * self._stride + j]

    def point_free(self, x: float, y: float) -> bool:
        """free_in_box for one point, in plain Python (the planner asks it once per iteration)."""
        i = math.floor(self._row0 - y * PX_PER_M)
        j = math.floor(self._col0 + x * PX_PER_M)
        return bool(self._padded[i * self._stride + j])


def resample_path(nodes: np.ndarray, count: int) -> np.ndarray:
    """`count` points evenly spaced along the polyline `nodes` (N, 2), first and last exact (as theirs)."""
    nodes = np.asarray(nodes, dtype=np.float64)
    if nodes.ndim != 2 or nodes.shape[1] != 2 or len(nodes) < 1:
        raise ValueError(f"nodes must be an (N >= 1, 2) polyline, got shape {nodes.shape}")
    if count < 2:
        raise ValueError(f"count must be >= 2, got {count}")
    seg = np.hypot(*np.diff(nodes, axis=0).T)
    keep = np.concatenate([[True], seg > 1e-12])  # np.interp needs increasing arc lengths
    pts, arc = nodes[keep], np.concatenate([[0.0], np.cumsum(seg[seg > 1e-12])])
    if len(pts) < 2:
        return np.repeat(nodes[:1], count, axis=0)
    at = np.linspace(0.0, arc[-1], count)
    out = np.stack([np.interp(at, arc, pts[:, 0]), np.interp(at, arc, pts[:, 1])], axis=1)
    out[0], out[-1] = nodes[0], nodes[-1]
    return out


def _point(xy: Any, what: str) -> np.ndarray:
    xy = np.asarray(xy, dtype=np.float64)
    if xy.shape != (2,) or not np.isfinite(xy).all():
        raise ValueError(f"{what} must be a finite (x, y) point, got {xy.tolist()}")
    return xy


class _Boxes:
    """The boxes of one plan, with what every edge test reuses (unit vectors towards the receptacle)."""

    def __init__(self, centres: np.ndarray, receptacle: np.ndarray | None, settings: RRTStarSettings) -> None:
        self.centres = centres
        self.obstacle = settings.boxes == "obstacle"
        # an edge within `reach` of a box centre interacts with it: pushes it (cost) or hits it (obstacle)
        self.reach = settings.box_radius + settings.robot_radius if self.obstacle else 2 * settings.box_radius
        if not self.obstacle and len(centres):
            to_receptacle = receptacle - centres
            norm = np.hypot(to_receptacle[:, 0], to_receptacle[:, 1])
            self.target = to_receptacle / np.maximum(norm, 1e-12)[:, None]
            self.has_target = norm > 1e-6  # a box on the receptacle centre has no direction to be pushed in
        self.settings = settings

    def nearby(self, xy: np.ndarray, radius: float) -> np.ndarray:
        """Indices of the boxes an edge ending within `radius` of `xy` can touch."""
        if not len(self.centres):
            return np.zeros(0, dtype=np.int64)
        gap = np.hypot(self.centres[:, 0] - xy[0], self.centres[:, 1] - xy[1])
        return np.flatnonzero(gap < radius + self.reach)

    def multipliers(self, starts: np.ndarray, ends: np.ndarray, which: np.ndarray) -> np.ndarray:
        """(m,) push multipliers of the edges starts[k] -> ends[k] (cost mode) over the boxes `which`."""
        s = self.settings
        if not len(which):
            return np.ones(len(starts))
        centres = self.centres[which]
        near = _segment_box_distances(starts, ends, centres) < self.reach  # (m, K)
        push = centres[None, :, :] - starts[:, None, :]  # edge start -> box
        push_norm = np.hypot(push[..., 0], push[..., 1])
        cos = np.einsum("mkd,kd->mk", push, self.target[which]) / np.maximum(push_norm, 1e-12)
        counted = near & (push_norm > 1e-6) & self.has_target[which][None, :]
        bad = (counted & (cos <= s.push_alignment)).any(axis=1)
        good = (counted & (cos > s.push_alignment)).any(axis=1)
        return np.where(bad, s.bad_push_factor, np.where(good, s.good_push_factor, 1.0))

    def clear(self, starts: np.ndarray, ends: np.ndarray, which: np.ndarray) -> np.ndarray:
        """(m,) bool: do the edges keep clear of the boxes' discs (obstacle mode)?"""
        if not len(which):
            return np.ones(len(starts), dtype=bool)
        return _segment_box_distances(starts, ends, self.centres[which]).min(axis=1) > self.reach


class RRTStar:
    """`plan(start, goal, rng, boxes, receptacle) -> RRTPath` on one room's free space (statics)."""

    def __init__(self, grid: OccupancyGrid, settings: RRTStarSettings | None = None) -> None:
        self.grid = grid
        self.settings = settings or RRTStarSettings()

    def _check_endpoint(self, xy: np.ndarray, what: str, boxes: _Boxes) -> None:
        if not self.grid.free_at(xy):
            raise PlanningError(
                f"{what} ({xy[0]:.3f}, {xy[1]:.3f}) lies outside the free configuration space "
                "(within the robot radius of a wall or column, or outside the room)"
            )
        if boxes.obstacle and len(boxes.centres):
            gaps = np.hypot(*(boxes.centres - xy).T)
            k = int(gaps.argmin())
            if gaps[k] <= boxes.reach:
                raise PlanningError(
                    f"{what} ({xy[0]:.3f}, {xy[1]:.3f}) lies inside box {k}'s disc "
                    f"(centre {gaps[k]:.3f} m away, radius {boxes.reach:.2f} m)"
                )

    def _edges_free(self, starts: np.ndarray, end: np.ndarray, t: np.ndarray) -> np.ndarray:
        """(m,) bool: the statics test of the edges starts[k] -> end at the fractions `t` along them."""
        x = starts[:, 0:1] + t * (end[0] - starts[:, 0:1])
        y = starts[:, 1:2] + t * (end[1] - starts[:, 1:2])
        return self.grid.free_in_box(x, y).all(axis=1)

    def _fractions(self, length: float) -> np.ndarray:
        """Where along an edge of `length` m the statics are checked: every collision_resolution m."""
        return np.linspace(0.0, 1.0, max(2, math.ceil(length / self.settings.collision_resolution) + 1))

    def plan(
        self,
        start: Any,
        goal: Any,
        rng: np.random.Generator | int | None = None,
        boxes: np.ndarray | None = None,
        receptacle: Any = None,
    ) -> RRTPath:
        """Grow a tree from `start` until a node is within the goal tolerance (then link the goal).

        `boxes` (K, 2) are box centres; cost mode needs the receptacle's centre for their push costs.
        Raises PlanningError when the start or the goal lies outside the free space.
        """
        s = self.settings
        start, goal = _point(start, "start"), _point(goal, "goal")
        centres = np.zeros((0, 2)) if boxes is None else np.asarray(boxes, dtype=np.float64).reshape(-1, 2)
        if s.boxes == "cost" and len(centres):
            receptacle = _point(receptacle, "receptacle (needed for the boxes' push costs)")
        box = _Boxes(centres, receptacle, s)
        self._check_endpoint(start, "start", box)
        self._check_endpoint(goal, "goal", box)
        rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        draws = rng.random((s.max_iter, 3))  # goal-bias coin, x, y: one draw per iteration
        samples = self.grid.lo + draws[:, 1:] * (self.grid.hi - self.grid.lo)
        radius = s.rewire_radius_factor * s.step
        t_near, t_goal = self._fractions(radius), self._fractions(s.tolerance)
        cost_mode = s.boxes == "cost"

        size = s.max_iter + 2  # every iteration adds at most one node, plus the start and the goal
        pos, cost = np.empty((size, 2)), np.empty(size)
        tree = _Links(size)  # parent / child links in arrays: lists per node would wake the garbage collector
        pos[0], cost[0], n = start, 0.0, 1
        end, iterations = -1, 0
        gx, gy = float(goal[0]), float(goal[1])
        for iterations in range(1, s.max_iter + 1):
            q = goal if draws[iterations - 1, 0] < s.goal_sample_rate else samples[iterations - 1]
            diff = pos[:n] - q
            k = int(np.einsum("ij,ij->i", diff, diff).argmin())
            kx, ky = pos[k]
            dx, dy = float(q[0]) - kx, float(q[1]) - ky
            dist = math.hypot(dx, dy)
            if dist < 1e-12:
                continue
            scale = min(1.0, s.step / dist)
            nx, ny = kx + dx * scale, ky + dy * scale
            if not self.grid.point_free(nx, ny):
                continue
            new = np.array([nx, ny])
            diff = pos[:n] - new
            d2 = np.einsum("ij,ij->i", diff, diff)
            near = np.flatnonzero(d2 <= radius * radius)
            if len(near) > s.neighbours:
                near = near[np.argpartition(d2[near], s.neighbours - 1)[: s.neighbours]]
            ends = pos[near]
            which = box.nearby(new, radius)
            there = np.empty_like(ends)
            there[:] = new
            free = self._edges_free(ends, new, t_near)
            if box.obstacle and len(which):
                free &= box.clear(ends, there, which)
            if not free.any():
                continue
            cand, ends, there = near[free], ends[free], there[free]
            length = np.sqrt(d2[cand])
            into = out = length  # edge costs cand -> new and new -> cand
            if cost_mode and len(which):
                into = length * box.multipliers(ends, there, which)
                out = length * box.multipliers(there, ends, which)
            through = cost[cand] + into
            best = int(through.argmin())
            i, p = n, int(cand[best])
            pos[i], cost[i] = new, through[best]
            tree.attach(i, p)
            n += 1
            via = cost[i] + out
            better = (via < cost[cand] - 1e-12) & (cand != p)
            for j, c in zip(cand[better].tolist(), via[better].tolist(), strict=True):  # rewire
                tree.detach(j)
                tree.attach(j, i)
                tree.shift_subtree(j, c - cost[j], cost)
            gap = math.hypot(gx - nx, gy - ny)
            if gap <= s.tolerance:
                if gap < 1e-12:
                    end = i
                    break
                link = new[None]
                ok = self._edges_free(link, goal, t_goal)[0]
                which = box.nearby(goal, s.tolerance)
                if ok and box.obstacle:
                    ok = bool(box.clear(link, goal[None], which)[0])
                if ok:
                    factor = box.multipliers(link, goal[None], which)[0] if cost_mode else 1.0
                    pos[n], cost[n] = goal, cost[i] + gap * factor
                    tree.attach(n, i)
                    end, n = n, n + 1
                    break
        reached = end >= 0
        if not reached:  # as theirs: the path to the node nearest the goal
            end = int(np.hypot(*(pos[:n] - goal).T).argmin())
        nodes = pos[tree.chain(end)[::-1]].copy()
        return RRTPath(
            waypoints=resample_path(nodes, s.horizon),
            nodes=nodes,
            reached=reached,
            iterations=iterations,
            tree_size=n,
            cost=float(cost[end]),
        )


class _Links:
    """A tree's parent and child links in int arrays (first child, next sibling)."""

    def __init__(self, size: int) -> None:
        self.parent = np.full(size, -1, dtype=np.int64)
        self.first = np.full(size, -1, dtype=np.int64)
        self.next = np.full(size, -1, dtype=np.int64)

    def attach(self, node: int, parent: int) -> None:
        self.parent[node] = parent
        self.next[node] = self.first[parent]
        self.first[parent] = node

    def detach(self, node: int) -> None:
        parent = int(self.parent[node])
        child = int(self.first[parent])
        if child == node:
            self.first[parent] = self.next[node]
        else:
            while int(self.next[child]) != node:
                child = int(self.next[child])
            self.next[child] = self.next[node]
        self.parent[node] = self.next[node] = -1

    def shift_subtree(self, node: int, delta: float, cost: np.ndarray) -> None:
        """Add `delta` to the cost of `node` and of every node below it (a rewired node's change)."""
        stack = [node]
        while stack:
            at = stack.pop()
            cost[at] += delta
            child = int(self.first[at])
            while child >= 0:
                stack.append(child)
                child = int(self.next[child])

    def chain(self, node: int) -> list[int]:
        """`node` and its ancestors up to the root."""
        out = [node]
        while self.parent[out[-1]] >= 0:
            out.append(int(self.parent[out[-1]]))
        return out


def _segment_box_distances(a: np.ndarray, b: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """(m, K): distance from each box centre to each segment a[k] -> b[k]."""
    seg = b - a  # (m, 2)
    rel = centres[None, :, :] - a[:, None, :]  # (m, K, 2)
    length2 = np.einsum("ij,ij->i", seg, seg)
    t = np.einsum("mkd,md->mk", rel, seg) / np.maximum(length2, 1e-18)[:, None]
    t = np.minimum(np.maximum(t, 0.0), 1.0)
    off = rel - t[..., None] * seg[:, None, :]
    return np.hypot(off[..., 0], off[..., 1])
