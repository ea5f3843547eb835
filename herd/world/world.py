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
from herd.world.recorder import MotionRecorder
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
    ministeps: float  # charged distance (reward.distance: chord or odometry) / ministep_size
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
    # the main body penetrated a static obstacle at some physics step of path following (the "any" rule),
    # whatever physics.collision_flag reports in `collision`
    collision_any: bool = False


@dataclass
class VelocityResult:
    """What one control period of a velocity command did (teleoperation, reference §11)."""

    pose: np.ndarray  # robot (x, y, theta) after the period
    robot_distance: float  # chord from the start to the end of the period (m)
    odometry: float  # integrated length driven (m)
    collision: bool  # the main body penetrated a static obstacle at some physics step
    boxes_delivered: int
    boxes_total: int
    terminated: bool  # every box delivered
    teleports: int
    box_displacement: float  # sum over boxes of centre displacement (m), delivered ones before removal
    physics_steps: int


@dataclass(frozen=True)
class WorldSnapshot:
    """Enough to rebuild the scene as it is now: the episode's draw, then the poses and counters."""

    episode_rng_state: tuple
    rng_state: tuple
    robot_pose: np.ndarray
    box_ids: tuple[int, ...]
    box_poses: np.ndarray  # (n, 3) x, y, angle of the remaining boxes, in box_ids order
    inactivity: int
    boxes_total: int
    done: bool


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
    def reset(self, seed: int | None = None, layout: Layout | None = None) -> dict[str, np.ndarray]:
        """A new episode in a room drawn from the seed, or in `layout` as given (a measured room: herd.deploy)."""
        if seed is not None:
            self.rng = np.random.RandomState(seed)
        # replaying from here redraws this episode (exact training resume at an episode boundary)
        self.episode_rng_state = self.rng.get_state()
        layout = sample_layout(self.config.layout, self.rng) if layout is None else layout
        self.layout = layout
        self.geom = MapGeometry.for_room(layout.room_length, layout.room_width)
        self.static_map = static_obstacle_map(self.geom, layout.static_polygons)
        self.cspaces = configuration_spaces(self.static_map)
        self.planner = Planner(self.geom, self.cspaces)
        self.planner.set_receptacle(layout.receptacle_center)
        self._distance_memo: dict[tuple[float, float], float] = {}  # box centre -> receptacle_distance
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

    def step(
        self, action: int | None = None, path: np.ndarray | None = None, recorder: MotionRecorder | None = None
    ) -> StepResult:
        """Follow the action's shortest path or the given one; `recorder` records the robot on the way."""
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
        st, physics_steps, contact_steps, hit_any = self._follow(path, heads, recorder)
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
        odometry = float(st[ctl.ODO])
        charged = odometry if self.config.reward.distance == "odometry" else robot_distance
        terminated = len(self.scene.boxes) == 0
        terms = step_terms(
            deltas,
            n_delivered,
            robot_distance,
            turn,
            hit,
            self.config.reward,
            charged_distance=charged,
            all_delivered=terminated and n_delivered > 0,
        )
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
            odometry=odometry,
            ministeps=charged / self.config.ministep_size,  # the discount exponent charges the same distance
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
            collision_any=hit_any,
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

    # --- recording, teleoperation, snapshots -------------------------------------------------
    def observe(self) -> dict[str, np.ndarray]:
        """The observation of the scene now, as reset and step return it (a policy asked between steps)."""
        if self.layout is None:
            raise RuntimeError("call reset() before observe()")
        return self._observe()

    def low_dim_state(self) -> np.ndarray:
        """The 24-number `state` of the scene now (also mid-step, for motion recorders)."""
        layout, scene = self.layout, self.scene
        return low_dim_state(
            scene.robot_main_vertices(),
            scene.box_centers(),
            scene.robot_pose[:2],
            layout.receptacle_center,
            layout.receptacle,
        )

    def overhead_channel(self) -> np.ndarray:
        """uint8 (96, 96) channel 0 of the observation now (the overhead map), without the distance fields."""
        zeros = np.zeros((self.geom.rows, self.geom.cols))
        return self.observer.build(self.scene.robot_pose, self.scene.box_vertices(), zeros)[0]

    def drive_velocity(
        self,
        linear: float,
        angular: float,
        recorder: MotionRecorder | None = None,
        steer_each_step: bool = False,
    ) -> VelocityResult:
        """Apply (linear m/s along the heading, angular rad/s) for one control period through pymunk.

        Reference §11 teleoperation: the velocities are set, then control_dt / dt (0.2 s / 0.002 s = 100)
        physics steps run. Set once (default), a wall push-out reflects the velocity for the rest of the
        period, as in the reference; `steer_each_step` re-aims it along the heading at every step (a
        differential drive). Boxes stuck in statics are moved out each step as while settling; delivered
        boxes are removed and counted. Inactivity is not counted (the reference's teleop disables it).
        """
        if self.layout is None:
            raise RuntimeError("call reset() before drive_velocity()")
        if self._done:
            raise RuntimeError("the episode has ended; call reset() before driving again")
        if not (math.isfinite(linear) and math.isfinite(angular)):
            raise ValueError(f"velocity command must be finite, got linear={linear!r} angular={angular!r}")
        scene = self.scene
        steps = max(1, round(self.config.controller.control_dt / self.config.physics.dt))
        x0, y0, _ = scene.robot_pose
        boxes_before = scene.box_centers()
        scene.robot_hit_obstacle = False
        hit, odometry, teleports, (px, py) = False, 0.0, 0, (x0, y0)
        if recorder is not None:
            recorder.start(np.array([x0, y0]))
        for k in range(steps):
            if k == 0 or steer_each_step:
                th = scene.robot.angle
                scene.set_robot_velocity(linear * math.cos(th), linear * math.sin(th), angular)
            scene.step()
            hit |= scene.robot_hit_obstacle
            teleports += self._unstick(scene.box_centers())
            x, y, _ = scene.robot_pose
            odometry += math.hypot(x - px, y - py)
            px, py = x, y
            if recorder is not None:
                recorder.observe(self)
        scene.set_robot_velocity(0.0, 0.0, 0.0)
        box_moves = np.hypot(*(scene.box_centers() - boxes_before).T)
        delivered = self._deliver()
        self.boxes_total += len(delivered)
        self._box_dist = self._box_distances()
        terminated = len(scene.boxes) == 0
        self._done = terminated
        return VelocityResult(
            pose=scene.robot_pose,
            robot_distance=math.hypot(px - x0, py - y0),
            odometry=odometry,
            collision=hit,
            boxes_delivered=len(delivered),
            boxes_total=self.boxes_total,
            terminated=terminated,
            teleports=teleports,
            box_displacement=float(box_moves.sum()),
            physics_steps=steps,
        )

    def snapshot(self) -> WorldSnapshot:
        """The scene now, for `restore`: e.g. to drive two ways from the same state and compare."""
        if self.layout is None:
            raise RuntimeError("call reset() before snapshot()")
        return WorldSnapshot(
            episode_rng_state=self.episode_rng_state,
            rng_state=self.rng.get_state(),
            robot_pose=self.scene.robot_pose,
            box_ids=tuple(self.scene.box_ids),
            box_poses=self.scene.box_poses(),
            inactivity=self.inactivity,
            boxes_total=self.boxes_total,
            done=self._done,
        )

    def restore(self, snap: WorldSnapshot) -> dict[str, np.ndarray]:
        """Rebuild the snapshot's scene (its episode's room, then its poses and counters); returns the obs.

        Two restores of one snapshot are bit-identical. A restored world matches the one the snapshot was
        taken from up to pymunk's contact caches, which start afresh (sub-millimetre solver corrections).
        """
        self.rng.set_state(snap.episode_rng_state)
        self.reset()
        scene = self.scene
        keep = set(snap.box_ids)
        for i in reversed(range(len(scene.boxes))):
            if scene.box_ids[i] not in keep:
                scene.remove_box(i)
        if tuple(scene.box_ids) != snap.box_ids:
            raise ValueError("snapshot does not belong to this world's episode (its boxes differ)")
        for i, (x, y, angle) in enumerate(snap.box_poses):
            scene.set_box_pose(i, x, y, angle)
        scene.set_robot_pose(*snap.robot_pose)
        self.inactivity, self.boxes_total, self._done = snap.inactivity, snap.boxes_total, snap.done
        self._box_dist = self._box_distances()
        self.rng.set_state(snap.rng_state)
        return self._observe()

    @property
    def done(self) -> bool:
        """The episode has ended (every box delivered, or the inactivity cutoff): reset before stepping."""
        return self._done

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
    def _follow(
        self, path: np.ndarray, heads: np.ndarray, recorder: MotionRecorder | None = None
    ) -> tuple[np.ndarray, int, int, bool]:
        """Drive along the path: compiled free motion where nothing is near, pymunk where contact is possible.

        With a recorder, both loops pause where a record can fall due (`steps_before_due`); a pause
        changes where a loop returns, not the motion: the robot's path is the same as without one.
        """
        scene, p = self.scene, self._params
        st = ctl.new_state()
        x, y, th = scene.robot_pose
        pose = np.array([x, y, th])
        skip = self.config.physics.skip_free_motion
        scene.robot_hit_obstacle = False
        if recorder is None and scene.compiled:  # the same loop as below, in one compiled call
            steps, contact, hit_any = scene.drive(path, heads, st, p, self._statics, skip, RECHECK_EVERY)
            return st, steps, contact, hit_any
        hit_any = False
        steps = contact = 0
        chunk = RECHECK_EVERY
        max_move = p[ctl.P_SPEED] * p[ctl.P_DT]  # the kinematic robot moves at most this per physics step
        if recorder is not None:
            recorder.start(np.array([x, y]))
        while st[ctl.STATUS] == ctl.RUNNING:
            cap = ctl.UNLIMITED if recorder is None else recorder.steps_before_due(x, y, max_move)
            if skip:
                pose[:] = x, y, th
                hit = scene.robot_hit_obstacle  # stays as the last contact left it: no contact runs here
                n = ctl.advance_free(path, heads, st, pose, scene.box_poses(), self._statics, p, hit, cap)
                # back off the (costly) re-test while contact persists
                chunk = RECHECK_EVERY if n else min(8 * RECHECK_EVERY, 2 * chunk)
                if n:
                    steps += n
                    x, y, th = pose
                    scene.set_robot_pose(x, y, th)
                    if recorder is not None:
                        recorder.observe(self)
                if st[ctl.STATUS] != ctl.RUNNING:
                    break
                if n == cap:  # paused for the recorder, not stopped by contact: stay in free motion
                    continue
            limit = chunk if skip else int(p[ctl.P_STEP_LIMIT])
            x, y, th, n, hit = scene.follow(path, heads, st, p, x, y, th, min(limit, cap))
            contact += n
            hit_any |= hit
            if recorder is not None:
                recorder.observe(self)
        scene.set_robot_velocity(0.0, 0.0, 0.0)
        return st, steps + contact, contact, hit_any

    def _settle(self) -> int:
        """Step until everything is still, moving boxes stuck in static obstacles to free space.

        Returns the number of such moves (one box moved at two physics steps counts twice).
        """
        scene = self.scene
        limit = max(1, round(self.config.controller.step_limit * ctl.REFERENCE_DT / self.config.physics.dt))
        still = self.config.controller.not_moving_threshold  # m per physics step (reference 0.005)
        prev = np.vstack([scene.box_centers(), scene.robot_pose[None, :2]])
        teleports = 0
        for _ in range(limit):
            scene.step()
            centers = scene.box_centers()
            teleports += self._unstick(centers)
            now = np.vstack([centers, scene.robot_pose[None, :2]])
            if np.max(np.hypot(*(now - prev).T)) <= still:
                break
            prev = now
        return teleports

    def _unstick(self, centers: np.ndarray) -> int:
        """Move boxes with a vertex inside a static obstacle to free space; `centers` is updated in place."""
        scene = self.scene
        teleports = 0
        if len(centers):
            ij = self.geom.world_to_pixel(centers)
            near = np.flatnonzero(self.cspaces.clearance[ij[:, 0], ij[:, 1]] <= BOX_BOUND + 0.2)
            for i in near:
                if scene.box_in_static(int(i)):
                    scene.teleport_box(int(i), self.planner.nearest_free_world(centers[i]))
                    centers[i] = scene.boxes[int(i)].position
                    teleports += 1
        return teleports

    def _box_distances(self) -> np.ndarray:
        """Receptacle path length of each box; a box still where it was keeps its number (no recomputation)."""
        memo = self._distance_memo
        out = []
        for x, y in self.scene.box_centers().tolist():
            d = memo.get((x, y))
            if d is None:
                d = memo[x, y] = self.planner.receptacle_distance((x, y))
            out.append(d)
        return np.array(out)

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
        return {
            "observation": self.observer.build(pose, self.scene.box_vertices(), self._robot_field.dist),
            "state": self.low_dim_state(),
            "robot_pose": np.array([pose[0], pose[1], (pose[2] + math.pi) % (2 * math.pi) - math.pi], dtype=np.float32),
        }
