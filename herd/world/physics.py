"""pymunk 7 scene of the box-delivery task: kinematic robot with bumper, quasi-static boxes (reference §1)."""

from __future__ import annotations

import math

import numpy as np
import pymunk
from pymunk._chipmunk import ffi as _ffi
from pymunk._chipmunk import lib as _cp  # the C API of pinned pymunk 7.4.0, for the per-step hot loop

from herd.world import chipmunk as cpk
from herd.world import controller as ctl
from herd.world.config import (
    BOX_SIZE,
    ROBOT_BUMPER_POLY,
    ROBOT_MAIN_POLY,
    ROBOT_WHEEL_X,
    ROBOT_WHEEL_Y,
    PhysicsConfig,
)
from herd.world.layout import Layout

# Collision types of the reference; wheels and bumper keep type 0 so they push without flagging collisions.
ROBOT_TYPE, BOX_TYPE, STATIC_TYPE = 1, 2, 3
# Query categories only (every mask stays "all", so they change no collision): a point query with the
# static mask must not find the box's own shape or the robot.
STATIC_CATEGORY, BOX_CATEGORY, ROBOT_CATEGORY = 0b10, 0b100, 0b1000
SHAPE_RADIUS = 0.02  # rounding radius of boxes, corner fillets, wheels and bumper
BOX_HALF = BOX_SIZE / 2
# Bounding radii (body origin to farthest shape point) for the free-motion test.
ROBOT_BOUND = max(math.hypot(x, y) for x, y in ROBOT_BUMPER_POLY + ROBOT_MAIN_POLY) + SHAPE_RADIUS
BOX_BOUND = BOX_HALF * math.sqrt(2) + SHAPE_RADIUS
# Contact loop and wall push-out through Chipmunk from compiled code (chipmunk.py); False: the Python path
# below, which computes the same numbers (tests/world/test_compiled_physics.py compares the two).
COMPILED = cpk.SUPPORTED


def _wheel_polys() -> list[list[tuple[float, float]]]:
    x0, x1 = ROBOT_WHEEL_X
    y0, y1 = ROBOT_WHEEL_Y
    polys = []
    for sx in (1, -1):
        for sy in (1, -1):
            xs, ys = sorted((sx * x0, sx * x1)), sorted((sy * y0, sy * y1))
            polys.append([(xs[0], ys[0]), (xs[1], ys[0]), (xs[1], ys[1]), (xs[0], ys[1])])
    return polys


def _push_out(body, arbiter: pymunk.Arbiter) -> float:
    """Reference `prevent_boundary_intersection`: reflect and halve velocity, move the body out by the depth.

    The Python twin of chipmunk._push_out (`body` is a cpBody pointer), used where that one is not.
    """
    points = _cp.cpArbiterGetContactPointSet(arbiter._arbiter)
    nx, ny = points.normal.x, points.normal.y
    depth = points.points[0].distance if points.count else 0.0
    v = _cp.cpBodyGetVelocity(body)
    vn = v.x * nx + v.y * ny
    _cp.cpBodySetVelocity(body, (0.5 * (v.x - 2 * vn * nx), 0.5 * (v.y - 2 * vn * ny)))
    p = _cp.cpBodyGetPosition(body)
    _cp.cpBodySetPosition(body, (p.x + nx * depth, p.y + ny * depth))
    return depth


def _robot_wall(arbiter: pymunk.Arbiter, space: pymunk.Space, scene: PhysicsScene) -> None:
    scene.robot_hit_obstacle = _push_out(scene.robot._body, arbiter) < 0  # last call wins, as in the reference


def _box_wall(arbiter: pymunk.Arbiter, space: pymunk.Space, scene: PhysicsScene) -> None:
    _cp.cpArbiterGetBodies(arbiter._arbiter, scene._body_a, scene._body_b)
    _push_out(scene._body_a[0], arbiter)


_ROBOT_WALL, _BOX_WALL = _robot_wall, _box_wall  # replaced ones (a test's spy) run instead of the compiled


class PhysicsScene:
    """One episode's pymunk space; rebuilt at every reset so that episodes never share solver state."""

    def __init__(self, layout: Layout, config: PhysicsConfig) -> None:
        self.config = config
        self.space = pymunk.Space()
        self.space.iterations = config.iterations
        self.space.gravity = (0.0, 0.0)
        self.space.damping = 0.0  # velocity fully removed every step: boxes move only while pushed
        self.compiled = COMPILED
        self._body_a, self._body_b = _ffi.new("cpBody **"), _ffi.new("cpBody **")  # out-params for the handler
        self.robot = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self._ctx = cpk.new_context(self.space, self.robot)  # holds the robot-static flag, compiled or not
        self._install_handlers()
        self._add_statics(layout)
        self._add_robot(layout.robot_start)
        self.boxes: list[pymunk.Body] = [self._add_box(c) for c in layout.box_centers]
        self.box_ids = list(range(len(self.boxes)))  # original index of each remaining box
        self._bodies = self._box_addresses()  # the boxes' cpBody addresses; remove_box keeps them in step
        # box_in_static's point query, without pymunk's per-call objects (every box has _add_box's square)
        self._static_filter = pymunk.ShapeFilter(mask=STATIC_CATEGORY)
        self._query = _ffi.new("cpPointQueryInfo *")
        self._box_local = [tuple(v) for v in next(iter(self.boxes[0].shapes)).get_vertices()] if self.boxes else []

    def _install_handlers(self) -> None:
        for (a, b), handler, python, compiled in (
            ((ROBOT_TYPE, STATIC_TYPE), _robot_wall, _ROBOT_WALL, cpk.ROBOT_WALL),
            ((BOX_TYPE, STATIC_TYPE), _box_wall, _BOX_WALL, cpk.BOX_WALL),
        ):
            if self.compiled and handler is python:
                cpk.install_pre_solve(self.space, a, b, compiled, self._ctx)
            else:
                self.space.on_collision(a, b, pre_solve=handler, data=self)

    def _box_addresses(self) -> np.ndarray:
        return np.array([cpk.address(b._body) for b in self.boxes], dtype=np.int64)

    @property
    def robot_hit_obstacle(self) -> bool:
        """The value the last robot-static contact call left (the reference's collision flag)."""
        return bool(self._ctx[cpk.FLAG])

    @robot_hit_obstacle.setter
    def robot_hit_obstacle(self, value: bool) -> None:
        self._ctx[cpk.FLAG] = 1 if value else 0

    def _add_statics(self, layout: Layout) -> None:
        static = self.space.static_body
        rounded = {id(p) for p in layout.corners}
        for poly in layout.static_polygons:
            radius = SHAPE_RADIUS if id(poly) in rounded else 0.0
            shape = pymunk.Poly(static, [tuple(v) for v in np.asarray(poly, dtype=float)], radius=radius)
            shape.elasticity, shape.friction = 0.01, 1.0
            shape.collision_type = STATIC_TYPE
            shape.filter = pymunk.ShapeFilter(categories=STATIC_CATEGORY)
            self.space.add(shape)

    def _add_robot(self, start: np.ndarray) -> None:
        body = self.robot
        body.position = (float(start[0]), float(start[1]))
        body.angle = float(start[2])
        main = pymunk.Poly(body, ROBOT_MAIN_POLY)
        main.mass, main.elasticity, main.friction = 10.0, 0.01, 1.0
        main.collision_type = ROBOT_TYPE
        main.filter = pymunk.ShapeFilter(categories=ROBOT_CATEGORY)
        shapes = [main]
        for verts in [list(ROBOT_BUMPER_POLY), *_wheel_polys()]:
            part = pymunk.Poly(body, verts, radius=SHAPE_RADIUS)
            part.mass, part.elasticity = 1.0, 0.01  # friction stays pymunk's default 0, as in the reference
            part.filter = pymunk.ShapeFilter(categories=ROBOT_CATEGORY)
            shapes.append(part)
        self.robot_main = main
        self.space.add(body, *shapes)

    def _add_box(self, center: np.ndarray) -> pymunk.Body:
        body = pymunk.Body()
        shape = pymunk.Poly.create_box(body, (BOX_SIZE, BOX_SIZE), radius=SHAPE_RADIUS)
        shape.density, shape.elasticity, shape.friction = 0.001, 0.01, 1.0
        shape.collision_type = BOX_TYPE
        shape.filter = pymunk.ShapeFilter(categories=BOX_CATEGORY)
        body.position = (float(center[0]), float(center[1]))  # axis-aligned: the drawn heading is unused
        self.space.add(body, shape)
        return body

    # --- state access -------------------------------------------------------------------------
    @property
    def robot_pose(self) -> np.ndarray:
        p = self.robot.position
        return np.array([p.x, p.y, self.robot.angle])

    def box_centers(self) -> np.ndarray:
        """(n, 2) centres of the remaining boxes."""
        return self.box_poses()[:, :2]

    def box_poses(self) -> np.ndarray:
        """(n, 3) x, y, angle of the remaining boxes (read through the C API: this runs in the step loop)."""
        if self.compiled:
            return cpk.box_poses(self._ctx, self._bodies)
        get_p, get_a = _cp.cpBodyGetPosition, _cp.cpBodyGetAngle
        out = np.empty((len(self.boxes), 3))
        for i, b in enumerate(self.boxes):
            ptr = b._body
            q = get_p(ptr)
            out[i] = q.x, q.y, get_a(ptr)
        return out

    def box_vertices(self) -> np.ndarray:
        """(n, 4, 2) world vertices of the remaining boxes (the polygon without its rounding radius)."""
        poses = self.box_poses()
        local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float) * BOX_HALF
        c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        rot = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)  # (n, 2, 2)
        return np.einsum("nij,kj->nki", rot, local) + poses[:, None, :2]

    def robot_main_vertices(self) -> np.ndarray:
        """(4, 2) world vertices of the robot's main poly, in pymunk order."""
        body = self.robot
        return np.array([tuple(body.local_to_world(v)) for v in self.robot_main.get_vertices()])

    # --- actions on the scene -----------------------------------------------------------------
    def set_robot_velocity(self, vx: float, vy: float, omega: float) -> None:
        self.robot.velocity = (vx, vy)
        self.robot.angular_velocity = omega

    def set_robot_pose(self, x: float, y: float, angle: float) -> None:
        """Place the kinematic robot (after a stretch integrated outside pymunk)."""
        self.robot.position = (x, y)
        self.robot.angle = angle

    def step(self, n: int = 1) -> None:
        dt = self.config.dt
        for _ in range(n):
            self.space.step(dt)

    def follow(
        self,
        path: np.ndarray,
        heads: np.ndarray,
        st: np.ndarray,
        p: np.ndarray,
        x: float,
        y: float,
        th: float,
        max_steps: int,
    ) -> tuple[float, float, float, int, bool]:
        """Up to `max_steps` physics steps of the path follower through pymunk (contact is possible).

        Calls Chipmunk directly: pymunk's Python wrappers cost more than the physics step itself, and
        this loop sets no shapes or bodies that the wrappers would need to track.
        Returns the robot pose, the steps taken and whether the main body hit a static obstacle.
        """
        if self.compiled:
            return cpk.follow(self._ctx, path, heads, st, p, x, y, th, max_steps, self.config.dt)
        step_on = ctl.finish_then_command
        body, space, dt = self.robot._body, self.space._space, self.config.dt
        set_v, set_w, step = _cp.cpBodySetVelocity, _cp.cpBodySetAngularVelocity, _cp.cpSpaceStep
        get_p, get_a = _cp.cpBodyGetPosition, _cp.cpBodyGetAngle
        hit_any = False
        n = 0
        vx, vy, w = ctl.command(path, heads, st, x, y, th, p)
        while n < max_steps:
            set_v(body, (vx, vy))
            set_w(body, w)
            step(space, dt)
            q = get_p(body)
            x0, y0, x, y, th = x, y, q.x, q.y, get_a(body)
            hit = self.robot_hit_obstacle
            hit_any |= hit
            n += 1
            status, vx, vy, w = step_on(path, heads, st, x0, y0, x, y, th, hit, p)
            if status != ctl.RUNNING:
                break
        return x, y, th, n, hit_any

    def drive(
        self,
        path: np.ndarray,
        heads: np.ndarray,
        st: np.ndarray,
        p: np.ndarray,
        statics: np.ndarray,
        skip: bool,
        recheck: int,
    ) -> tuple[int, int, bool]:
        """The whole path in one compiled call (BoxDeliveryWorld._follow without a recorder; `compiled` only).

        Returns the physics steps, those through pymunk and whether the main body hit a static obstacle.
        """
        return cpk.drive(self._ctx, self._bodies, path, heads, st, p, statics, skip, recheck, self.config.dt)

    def box_in_static(self, index: int) -> bool:
        """True if a vertex of box `index` lies inside a wall, column, divider or corner."""
        body, space, query, mask = self.boxes[index]._body, self.space._space, self._query, self._static_filter
        for v in self._box_local:
            hit = _cp.cpSpacePointQueryNearest(space, _cp.cpBodyLocalToWorld(body, v), 0.0, mask, query)
            if hit and query.distance <= 0.0:  # Space.point_query_nearest: a shape, at this distance
                return True
        return False

    def set_box_pose(self, index: int, x: float, y: float, angle: float) -> None:
        """Place box `index` at rest (restoring a snapshot)."""
        body = self.boxes[index]
        body.position = (float(x), float(y))
        body.angle = float(angle)
        body.velocity = (0.0, 0.0)
        body.angular_velocity = 0.0
        self.space.reindex_shapes_for_body(body)

    def teleport_box(self, index: int, xy: np.ndarray) -> None:
        body = self.boxes[index]
        body.position = (float(xy[0]), float(xy[1]))
        body.velocity = (0.0, 0.0)
        body.angular_velocity = 0.0
        self.space.reindex_shapes_for_body(body)

    def remove_box(self, index: int) -> int:
        """Remove the box at list position `index`; returns its original id."""
        body = self.boxes.pop(index)
        self.space.remove(body, *body.shapes)
        self._bodies = self._box_addresses()
        return self.box_ids.pop(index)
