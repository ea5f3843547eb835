"""Feasibility pipeline for a low-level policy's raw waypoints (reference §10): project, prune, repair.

The diffusion policy draws 32 waypoints that may cut through walls and columns. Before the world follows
them, three steps make the path one the robot can drive, all on the world's own configuration spaces:

1. projection: a waypoint the previous point cannot see in the thin c-space moves to the nearest free
   pixel of the robot c-space (the last point, the goal, stays);
2. pruning: interior points closer than 0.3 m to the last kept point or to the goal are dropped;
3. repair: a segment still not free in the thin c-space is replaced by the world's shortest path.

"Free in the thin c-space" is the reference's test: the Bresenham line between the two points' pixels
lies in `free_thin` (obstacles dilated by the robot's half width). Numpy only (no torch), so it runs
inside the world's process, e.g. a ParallelEnv worker.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from herd.world.planning import Planner
from herd.world.world import BoxDeliveryWorld, check_path

PRUNE_DISTANCE = 0.3  # m: the demonstrations' point spacing (reference demonstration.step_size)


@dataclass(frozen=True)
class FeasiblePath:
    """The path to execute and what each step changed (for logs and the env's step outputs)."""

    path: np.ndarray  # float64 (M, 2), world frame; path[0] and path[-1] are the input's, exactly
    projected: int  # interior waypoints moved into the robot c-space
    pruned: int  # interior waypoints dropped for being closer than the prune distance
    repaired: int  # blocked segments replaced by a shortest path
    dropped: int  # interior waypoints dropped because no free path reaches them (a cut-off pocket)
    blocked: int  # segments of `path` still not free in the thin c-space (only where an end is in the band)


def as_planner(planner_or_world: Planner | BoxDeliveryWorld) -> Planner:
    """The Planner of a reset world (or the planner itself): the c-spaces the pipeline works on."""
    if isinstance(planner_or_world, Planner):
        return planner_or_world
    planner = getattr(planner_or_world, "planner", None)
    if not isinstance(planner, Planner):
        raise ValueError(
            "the feasibility pipeline needs a Planner or a reset BoxDeliveryWorld, "
            f"got {type(planner_or_world).__name__}"
        )
    return planner


def segment_is_free(planner: Planner, a: np.ndarray, b: np.ndarray) -> bool:
    """Reference test: the Bresenham line between the pixels of world points a and b is in `free_thin`."""
    ij = planner.geom.world_to_pixel(np.stack([a, b]))
    return planner.line_is_free(ij[0], ij[1], thin=True)


def project_waypoints(planner_or_world: Planner | BoxDeliveryWorld, waypoints: np.ndarray) -> tuple[np.ndarray, int]:
    """Step 1 (reference `ensure_waypoint_feasibility`): (waypoints with blocked ones projected, count).

    Point t is kept if the previous output point sees it in the thin c-space, else moved to the centre of
    the nearest free pixel of the robot c-space (the centre, so that the moved point lies in that pixel;
    the reference takes its corner, 5 cm away). The first and the last point are never moved.
    """
    planner = as_planner(planner_or_world)
    out = check_path(waypoints)
    moved = 0
    for t in range(1, len(out) - 1):
        if not segment_is_free(planner, out[t - 1], out[t]):
            out[t] = planner.nearest_free_world(out[t])
            moved += 1
    return out, moved


def prune_waypoints(waypoints: np.ndarray, min_dist: float = PRUNE_DISTANCE) -> tuple[np.ndarray, int]:
    """Step 2 (reference `prune_by_distance`): (kept points, number dropped).

    Keeps the first and the last point, and an interior point only if it is at least `min_dist` from the
    last kept point and from the last point, so the controller is not sent to waypoints it already touches.
    """
    pts = check_path(waypoints)
    if not min_dist >= 0:
        raise ValueError(f"min_dist must be a non-negative distance in metres, got {min_dist}")
    goal = pts[-1]
    keep = [0]
    for t in range(1, len(pts) - 1):
        q = pts[t]
        if np.hypot(*(q - pts[keep[-1]])) >= min_dist and np.hypot(*(q - goal)) >= min_dist:
            keep.append(t)
    keep.append(len(pts) - 1)
    return pts[keep], len(pts) - len(keep)


def repair_segments(planner_or_world: Planner | BoxDeliveryWorld, waypoints: np.ndarray) -> tuple[np.ndarray, int, int]:
    """Step 3 (reference `ensure_path_feasibility`): (path, segments repaired, points dropped).

    A segment p->q not free in the thin c-space becomes the world's shortest path p->q on the robot
    c-space (no straight check; p and q kept exactly); free segments stay. Two differences from the
    reference: the shortest path swaps its end pixels for the exact p and q, so where p or q lies outside
    the robot c-space the swapped end segment was never checked; if it is not free, the snapped pixel
    (its centre) stays in the path beside p or q. And an interior q that no free path reaches (its snapped
    pixel is cut off from p's) is dropped instead of kept behind a straight segment through the obstacle;
    an unreachable last point keeps its straight segment, as the world's own shortest path does.
    """
    planner = as_planner(planner_or_world)
    pts = check_path(waypoints)
    cols = planner.geom.cols
    out = [pts[0]]
    repaired = dropped = 0
    last = len(pts) - 1
    for t in range(1, len(pts)):
        p, q = out[-1], pts[t]
        if segment_is_free(planner, p, q):
            out.append(q)
            continue
        field = planner.field_from(p)
        ti, tj = planner.snap_source(q)
        reachable = (ti, tj) == tuple(field.source) or field.parents[ti * cols + tj] >= 0
        if not reachable:
            if t < last:
                dropped += 1
            else:
                out.append(q)
            continue
        route = planner.shortest_path(p, q, False, field=field)
        out.extend(_bridge_ends(planner, route, field.source, (ti, tj))[1:])
        repaired += 1
    return np.stack(out), repaired, dropped


def _bridge_ends(planner: Planner, route: np.ndarray, source_ij, target_ij) -> np.ndarray:
    """Keep the snapped end pixels where the exact ends p, q cannot see the route's next point."""
    geom = planner.geom
    pts = list(route)
    if not segment_is_free(planner, pts[0], pts[1]):
        pts.insert(1, geom.pixel_to_world(np.asarray(source_ij) + 0.5))
    if not segment_is_free(planner, pts[-2], pts[-1]):
        snapped = geom.pixel_to_world(np.asarray(target_ij) + 0.5)
        if not np.array_equal(snapped, pts[-2]):
            pts.insert(len(pts) - 1, snapped)
    return np.stack(pts)


def blocked_segments(planner_or_world: Planner | BoxDeliveryWorld, path: np.ndarray) -> int:
    """How many segments of `path` are not free in the thin c-space (the pipeline's leftover risk)."""
    planner = as_planner(planner_or_world)
    pts = check_path(path)
    return sum(not segment_is_free(planner, pts[k], pts[k + 1]) for k in range(len(pts) - 1))


def feasible_path(
    planner_or_world: Planner | BoxDeliveryWorld, waypoints: np.ndarray, min_dist: float = PRUNE_DISTANCE
) -> FeasiblePath:
    """Project, prune and repair raw waypoints (N, 2); the result says what each step changed."""
    planner = as_planner(planner_or_world)
    projected, n_projected = project_waypoints(planner, waypoints)
    pruned, n_pruned = prune_waypoints(projected, min_dist)
    path, n_repaired, n_dropped = repair_segments(planner, pruned)
    return FeasiblePath(
        path=path,
        projected=n_projected,
        pruned=n_pruned,
        repaired=n_repaired,
        dropped=n_dropped,
        blocked=blocked_segments(planner, path),
    )


def make_feasible(
    planner_or_world: Planner | BoxDeliveryWorld, waypoints: np.ndarray, min_dist: float = PRUNE_DISTANCE
) -> np.ndarray:
    """The feasible path (M, 2) for raw waypoints (N, 2); `feasible_path` also reports the changes."""
    return feasible_path(planner_or_world, waypoints, min_dist).path
