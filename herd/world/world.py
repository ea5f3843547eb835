"""BoxDeliveryWorld: one robot pushing boxes into a receptacle; reset(seed) -> obs, step(goal|path) -> result."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from herd.world import controller as ctl
from herd.world.actions import action_to_goal, check_action, path_pushes_box
from herd.world.clearance import pack_polygons
from herd.world.config import ROBOT_RADIUS, WorldConfig
from herd.world.grid import MapGeometry, configuration_spaces, static_obstacle_map
from herd.world.layout import Layout, resolve_layout_name, sample_layout
from herd.world.observation import ObservationBuilder, low_dim_state
from herd.world.physics import BOX_BOUND, ROBOT_BOUND, PhysicsScene
from herd.world.planning import Planner
from herd.world.render import render_frame
from herd.world.rewards import step_terms

RECHECK_EVERY = 8  # physics steps between tests for leaving contact and going back to free motion
STOP_REASONS = {ctl.FINISHED: "finished", ctl.COLLISION_STOP: "collision", ctl.STEP_LIMIT: "step_limit"}


@dataclass
class StepResult:
    """Everything one decision step produces."""

    obs: dict[str, np.ndarray]
    reward: float
    reward_terms: dict[str, float]
    terminated: bool
    truncated: bool
    robot_distance: float  # reference chord definition (m)
    odometry: float  # integrated length driven (m)
    ministeps: float  # robot_distance / ministep_size
    boxes_delivered: int
    boxes_total: int
    collision: bool
    path: np.ndarray
    physics_steps: int = 0
    contact_steps: int = 0
    stop_reason: str = "finished"  # how path following ended: finished | collision | step_limit
    teleports: int = 0  # boxes moved out of a static obstacle while settling (reference: a few per 1,000 steps)
    box_displacement: float = 0.0  # sum over boxes of centre displacement (m), delivered ones before removal
    max_box_displacement: float = 0.0  # the largest single box displacement (m)


def check_path(path: np.ndarray) -> np.ndarray:
    """A copy of the path as float64 (N, 2), or one ValueError naming what is wrong with it."""
    arr = np.array(path, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"path must have shape (N, 2), got {arr.shape}")
    if len(arr) < 2:
        raise ValueError(f"path needs at least 2 waypoints (start and goal), got {len(arr)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("path contains NaN or infinite coordinates")
    return arr


class BoxDeliveryWorld:
    """The simulator (no torch): layouts, pymunk physics, maps, controller, observation and rewards."""

    def __init__(self, config: WorldConfig | dict | None = None, seed: int | None = None) -> None:
        if config is None or isinstance(config, dict):
            config = WorldConfig.from_dict(config or {})
        self.config = config
        resolve_layout_name(config.layout, np.random.RandomState(0))  # unknown layout: fail now, not at reset
        if config.physics.dt <= 0 or not math.isfinite(config.physics.dt):
            raise ValueError(f"physics.dt must be a positive number of seconds, got {config.physics.dt}")
        self.rng = np.random.RandomState(seed)
        self.layout: Layout | None = None
        self._done = True

    # --- episode ------------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> dict[str, np.ndarray]:
        if seed is not None:
            self.rng = np.random.RandomState(seed)
        # replaying from here redraws this episode (exact training resume at an episode boundary)
        self.episode_rng_state = self.rng.get_state()
        layout = sample_layout(self.config.layout, self.rng)
        self.layout = layout
        self.geom = MapGeometry.for_room(layout.room_length, layout.room_width)
        self.static_map = static_obstacle_map(self.geom, layout.static_polygons)
        self.cspaces = configuration_spaces(self.static_map)
        self.planner = Planner(self.geom, self.cspaces)
        self.planner.set_receptacle(layout.receptacle_center)
        self.scene = PhysicsScene(layout, self.config.physics)
        self.scene.step(
            max(1, round(self.config.physics.reset_settle_steps * ctl.REFERENCE_DT / self.config.physics.dt))
        )
        self._params = ctl.controller_params(self.config.controller, self.config.physics.dt, ROBOT_BOUND, BOX_BOUND)
        self._statics = pack_polygons(layout.static_polygons)
        self._rec_lo, self._rec_hi = layout.receptacle.min(axis=0), layout.receptacle.max(axis=0)
        self.observer = ObservationBuilder(
            self.geom, self.static_map, layout.receptacle, self.planner.receptacle_field.dist
        )
        self._box_dist = self._box_distances()
        self.inactivity = 0
        self.boxes_total = 0
        self._done = False
        return self._observe()

    def step(self, action: int | None = None, path: np.ndarray | None = None) -> StepResult:
        if self.layout is None:
            raise RuntimeError("call reset() before step()")
        if self._done:
            raise RuntimeError("the episode has ended; call reset() before stepping again")
        if (action is None) == (path is None):
            raise ValueError("step() takes exactly one of `action` (a pixel index) or `path` (waypoints)")
        if action is not None:
            path, heads = self._action_route(action)
        else:
            path = check_path(path)
            heads = ctl.path_headings(path)
        before = self.scene.robot_pose
        boxes_before = self.scene.box_centers()
        st, physics_steps, contact_steps, hit_any = self._follow(path, heads)
        teleports = 0
        if contact_steps:  # nothing moved since the last settle ended with every box still and free
            teleports = self._settle()
        # "last": the value the step's last robot-static contact call left (reference); "any": herd's OR
        hit = hit_any if self.config.physics.collision_flag == "any" else bool(self.scene.robot_hit_obstacle)
        after = self.scene.robot_pose
        box_moves = np.hypot(*(self.scene.box_centers() - boxes_before).T)
        dist_now = self._box_distances()
        deltas = self._box_dist - dist_now
        delivered = self._deliver()
        self._box_dist = np.delete(dist_now, delivered)
        n_delivered = len(delivered)
        self.boxes_total += n_delivered
        self.inactivity = 0 if n_delivered else self.inactivity + 1
        robot_distance = float(st[ctl.DIST])
        turn = (after[2] - before[2] + math.pi) % (2 * math.pi) - math.pi
        terms = step_terms(deltas, n_delivered, robot_distance, turn, hit, self.config.reward)
        terminated = len(self.scene.boxes) == 0
        truncated = not terminated and self.inactivity >= self.config.inactivity_cutoff
        if truncated and self.config.inactivity_is_terminal:
            terminated = True  # the reference ends such episodes with terminated = truncated = True
        self._done = terminated or truncated
        return StepResult(
            obs=self._observe(),
            reward=float(sum(terms.values())),
            reward_terms=terms,
            terminated=terminated,
            truncated=truncated,
            robot_distance=robot_distance,
            odometry=float(st[ctl.ODO]),
            ministeps=robot_distance / self.config.ministep_size,
            boxes_delivered=n_delivered,
            boxes_total=self.boxes_total,
            collision=hit,
            path=path,
            physics_steps=physics_steps,
            contact_steps=contact_steps,
            stop_reason=STOP_REASONS[int(st[ctl.STATUS])],
            teleports=teleports,
            box_displacement=float(box_moves.sum()),
            max_box_displacement=float(box_moves.max(initial=0.0)),
        )

    # --- planning helpers (also used by the hierarchical policy) ------------------------------
    def goal_from_action(self, action: int) -> np.ndarray:
        """The goal of a spatial action: its pixel mapped from the action pose and clipped to the room."""
        return action_to_goal(action, self.action_pose(), self.layout.room_length, self.layout.room_width)

    def plan_path(self, goal: np.ndarray, start: np.ndarray | None = None) -> np.ndarray:
        """Shortest path from `start` (default: the robot) to `goal`, reusing this step's robot field."""
        start = self.scene.robot_pose[:2] if start is None else np.asarray(start, dtype=np.float64)
        field = self._robot_field
        if tuple(field.source) != self.planner.snap_source(start):  # a rounded start in another pixel
            field = None
        return self.planner.shortest_path(start, goal, True, field=field)

    def action_path(self, action: int) -> np.ndarray:
        """The waypoints `step(action)` would follow now (shortest path with the last-segment fix)."""
        return self._action_route(action)[0]

    def action_pose(self) -> np.ndarray:
        """The pose a spatial action is planned from: the robot's, rounded as the reference's policy reads it."""
        pose = self.scene.robot_pose
        decimals = self.config.action_pose_decimals
        return pose if decimals is None else np.round(pose, decimals)

    def _action_route(self, action: int) -> tuple[np.ndarray, np.ndarray]:
        path = self.plan_path(self.goal_from_action(check_action(action)), start=self.action_pose()[:2])
        heads = ctl.path_headings(path)  # before the fix: the final heading keeps the original segment's
        ctl.fix_last_segment(path, heads, ROBOT_RADIUS)
        return path, heads

    def path_pushes_box(self, path: np.ndarray) -> bool:
        return path_pushes_box(path, self.scene.box_vertices())

    @property
    def robot_pose(self) -> np.ndarray:
        return self.scene.robot_pose

    @property
    def num_boxes_left(self) -> int:
        return len(self.scene.boxes)

    def render(self, path: np.ndarray | None = None) -> np.ndarray:
        layout, body = self.layout, self.scene.robot
        robot_polys = [np.array([tuple(body.local_to_world(v)) for v in shape.get_vertices()]) for shape in body.shapes]
        return render_frame(
            layout.room_length,
            layout.room_width,
            layout.static_polygons,
            layout.receptacle,
            self.scene.box_vertices(),
            robot_polys,
            path=path,
        )

    # --- internals ----------------------------------------------------------------------------
    def _follow(self, path: np.ndarray, heads: np.ndarray) -> tuple[np.ndarray, int, int, bool]:
        """Drive along the path: compiled free motion where nothing is near, pymunk where contact is possible."""
        scene, p = self.scene, self._params
        st = ctl.new_state()
        x, y, th = scene.robot_pose
        pose = np.array([x, y, th])
        skip = self.config.physics.skip_free_motion
        scene.robot_hit_obstacle = False
        hit_any = False
        steps = contact = 0
        chunk = RECHECK_EVERY
        while st[ctl.STATUS] == ctl.RUNNING:
            if skip:
                pose[:] = x, y, th
                hit = scene.robot_hit_obstacle  # stays as the last contact left it: no contact runs here
                n = ctl.advance_free(path, heads, st, pose, scene.box_poses(), self._statics, p, hit)
                # back off the (costly) re-test while contact persists
                chunk = RECHECK_EVERY if n else min(8 * RECHECK_EVERY, 2 * chunk)
                if n:
                    steps += n
                    x, y, th = pose
                    scene.set_robot_pose(x, y, th)
                if st[ctl.STATUS] != ctl.RUNNING:
                    break
            x, y, th, n, hit = scene.follow(path, heads, st, p, x, y, th, chunk if skip else int(p[ctl.P_STEP_LIMIT]))
            contact += n
            hit_any |= hit
        scene.set_robot_velocity(0.0, 0.0, 0.0)
        return st, steps + contact, contact, hit_any

    def _settle(self) -> int:
        """Step until everything is still, moving boxes stuck in static obstacles to free space.

        Returns the number of such moves (one box moved at two physics steps counts twice).
        """
        scene = self.scene
        clearance, geom = self.cspaces.clearance, self.geom
        limit = max(1, round(self.config.controller.step_limit * ctl.REFERENCE_DT / self.config.physics.dt))
        still = self.config.controller.not_moving_threshold  # m per physics step (reference 0.005)
        prev = np.vstack([scene.box_centers(), scene.robot_pose[None, :2]])
        teleports = 0
        for _ in range(limit):
            scene.step()
            centers = scene.box_centers()
            if len(centers):
                ij = geom.world_to_pixel(centers)
                near = np.flatnonzero(clearance[ij[:, 0], ij[:, 1]] <= BOX_BOUND + 0.2)
                for i in near:
                    if scene.box_in_static(int(i)):
                        scene.teleport_box(int(i), self.planner.nearest_free_world(centers[i]))
                        centers[i] = scene.boxes[int(i)].position
                        teleports += 1
            now = np.vstack([centers, scene.robot_pose[None, :2]])
            if np.max(np.hypot(*(now - prev).T)) <= still:
                break
            prev = now
        return teleports

    def _box_distances(self) -> np.ndarray:
        return np.array([self.planner.receptacle_distance(c) for c in self.scene.box_centers()])

    def _deliver(self) -> list[int]:
        """Remove boxes whose four vertices lie inside the receptacle; returns their list positions."""
        verts = self.scene.box_vertices()
        inside = np.all((verts > self._rec_lo) & (verts < self._rec_hi), axis=(1, 2))
        delivered = [int(i) for i in np.flatnonzero(inside)]
        for i in reversed(delivered):
            self.scene.remove_box(i)
        return delivered

    def _observe(self) -> dict[str, np.ndarray]:
        pose = self.scene.robot_pose
        self._robot_field = self.planner.field_from(pose[:2])
        layout = self.layout
        return {
            "observation": self.observer.build(pose, self.scene.box_vertices(), self._robot_field.dist),
            "state": low_dim_state(
                self.scene.robot_main_vertices(),
                self.scene.box_centers(),
                pose[:2],
                layout.receptacle_center,
                layout.receptacle,
            ),
            "robot_pose": np.array([pose[0], pose[1], (pose[2] + math.pi) % (2 * math.pi) - math.pi], dtype=np.float32),
        }
