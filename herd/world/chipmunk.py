"""Chipmunk's C functions called from compiled code: the contact loop and the wall push-out without Python.

Each cffi call from Python costs about as much as a contact step of Chipmunk itself, and the push-out ran
as a Python callback inside every such step. Here numba calls the functions of pinned pymunk 7.4.0 through
their addresses, which `new_context` writes into a per-scene int64 array at run time (never compiled in:
numba's cache outlives the process, the library's load address does not). The calls follow the x86-64
System V convention: a cpVect argument is two doubles, a cpVect result comes back in two registers and a
larger struct result is written through a hidden first pointer. Elsewhere `SUPPORTED` is False and
physics.py keeps its Python path, which computes the same numbers.
"""

from __future__ import annotations

import platform
import sys

import numpy as np
from llvmlite import ir
from numba import carray, cfunc, njit, types
from numba.extending import intrinsic
from pymunk._chipmunk import ffi, lib

from herd.world import controller as ctl

SUPPORTED = platform.machine().lower() in ("x86_64", "amd64") and sys.platform != "win32"

# Context slots (int64): the array's own address, Chipmunk function addresses, the scene's pointers, the
# robot-static contact flag (the value the last robot-static call left) and scratch for out-parameters.
_FUNCTIONS = (
    "cpSpaceStep",
    "cpBodySetVelocity",
    "cpBodySetAngularVelocity",
    "cpBodyGetPosition",
    "cpBodyGetAngle",
    "cpBodyGetVelocity",
    "cpBodySetPosition",
    "cpBodySetAngle",
    "cpArbiterGetContactPointSet",
    "cpArbiterGetBodies",
)
SELF = 0
F_STEP, F_SET_V, F_SET_W, F_GET_P, F_GET_A, F_GET_V, F_SET_P, F_SET_A, F_POINTS, F_BODIES = range(1, 11)
SPACE, ROBOT, FLAG, BODY_A, BODY_B = range(11, 16)
POINTS = 16  # cpContactPointSet, 104 bytes
CONTEXT_SIZE = POINTS + 13
# cpContactPointSet layout (int count; cpVect normal; {cpVect pointA, pointB; double distance} points[2])
_NORMAL_X, _NORMAL_Y, _DEPTH0 = POINTS + 1, POINTS + 2, POINTS + 7
assert ffi.sizeof("cpContactPointSet") == 104 and ffi.offsetof("cpContactPointSet", "normal") == 8
assert ffi.offsetof("cpContactPointSet", "points") == 24 and ffi.sizeof("cpVect") == 16


def address(cdata) -> int:
    """A cffi pointer as an int."""
    return int(ffi.cast("uintptr_t", cdata))


def new_context(space, robot) -> np.ndarray:
    """The int64 context of one scene (pymunk Space and robot Body); it must live as long as the space."""
    ctx = np.zeros(CONTEXT_SIZE, dtype=np.int64)
    ctx[SELF] = ctx.ctypes.data
    for slot, name in enumerate(_FUNCTIONS, start=1):
        ctx[slot] = address(ffi.addressof(lib, name))
    ctx[SPACE], ctx[ROBOT] = address(space._space), address(robot._body)
    return ctx


# --- calls through an address (i8* stands for every pointer) ---------------------------------------
_I8P, _F64 = ir.IntType(8).as_pointer(), ir.DoubleType()
_VEC = ir.LiteralStructType([_F64, _F64])


def _function(builder, addr, ret, args):
    return builder.inttoptr(addr, ir.FunctionType(ret, args).as_pointer())


@intrinsic
def _call_pd(typingctx, fn, a, x):
    """void fn(void *a, double x)"""

    def codegen(context, builder, sig, args):
        f = _function(builder, args[0], ir.VoidType(), [_I8P, _F64])
        builder.call(f, [builder.inttoptr(args[1], _I8P), args[2]])
        return context.get_dummy_value()

    return types.void(types.int64, types.int64, types.float64), codegen


@intrinsic
def _call_pdd(typingctx, fn, a, x, y):
    """void fn(void *a, cpVect (x, y))"""

    def codegen(context, builder, sig, args):
        f = _function(builder, args[0], ir.VoidType(), [_I8P, _F64, _F64])
        builder.call(f, [builder.inttoptr(args[1], _I8P), args[2], args[3]])
        return context.get_dummy_value()

    return types.void(types.int64, types.int64, types.float64, types.float64), codegen


@intrinsic
def _call_pp(typingctx, fn, a, b):
    """void fn(void *a, void *b); also a struct result written to a (the hidden pointer) of fn(b)"""

    def codegen(context, builder, sig, args):
        f = _function(builder, args[0], ir.VoidType(), [_I8P, _I8P])
        builder.call(f, [builder.inttoptr(args[1], _I8P), builder.inttoptr(args[2], _I8P)])
        return context.get_dummy_value()

    return types.void(types.int64, types.int64, types.int64), codegen


@intrinsic
def _call_ppp(typingctx, fn, a, b, c):
    """void fn(void *a, void *b, void *c)"""

    def codegen(context, builder, sig, args):
        f = _function(builder, args[0], ir.VoidType(), [_I8P, _I8P, _I8P])
        builder.call(f, [builder.inttoptr(v, _I8P) for v in args[1:]])
        return context.get_dummy_value()

    return types.void(types.int64, types.int64, types.int64, types.int64), codegen


@intrinsic
def _call_p_vec(typingctx, fn, a):
    """cpVect fn(void *a), as a tuple"""
    ret = types.UniTuple(types.float64, 2)

    def codegen(context, builder, sig, args):
        f = _function(builder, args[0], _VEC, [_I8P])
        v = builder.call(f, [builder.inttoptr(args[1], _I8P)])
        return context.make_tuple(builder, ret, [builder.extract_value(v, 0), builder.extract_value(v, 1)])

    return ret(types.int64, types.int64), codegen


@intrinsic
def _call_p_d(typingctx, fn, a):
    """double fn(void *a)"""

    def codegen(context, builder, sig, args):
        return builder.call(_function(builder, args[0], _F64, [_I8P]), [builder.inttoptr(args[1], _I8P)])

    return types.float64(types.int64, types.int64), codegen


@intrinsic
def _as_int(typingctx, ptr):
    """A void pointer as an int64."""

    def codegen(context, builder, sig, args):
        return builder.ptrtoint(args[0], ir.IntType(64))

    return types.int64(types.voidptr), codegen


# --- wall push-out (pre-solve handlers of robot-static and box-static contacts) ---------------------
@njit(cache=True)
def _push_out(ctx, ctxf, body, arb):
    """physics._push_out on the C API: reflect and halve the velocity, move the body out by the depth."""
    _call_pp(ctx[F_POINTS], ctx[SELF] + 8 * POINTS, arb)
    count = ctx[POINTS] & 0xFFFFFFFF  # the set's int count, then padding
    nx, ny = ctxf[_NORMAL_X], ctxf[_NORMAL_Y]
    depth = ctxf[_DEPTH0] if count else 0.0
    vx, vy = _call_p_vec(ctx[F_GET_V], body)
    vn = vx * nx + vy * ny
    _call_pdd(ctx[F_SET_V], body, 0.5 * (vx - 2 * vn * nx), 0.5 * (vy - 2 * vn * ny))
    px, py = _call_p_vec(ctx[F_GET_P], body)
    _call_pdd(ctx[F_SET_P], body, px + nx * depth, py + ny * depth)
    return depth


_PRE_SOLVE = types.void(types.voidptr, types.voidptr, types.voidptr)


@cfunc(_PRE_SOLVE, cache=True)
def _robot_wall(arb, space, data):
    ctx, ctxf = carray(data, CONTEXT_SIZE, np.int64), carray(data, CONTEXT_SIZE, np.float64)
    ctx[FLAG] = 1 if _push_out(ctx, ctxf, ctx[ROBOT], _as_int(arb)) < 0 else 0  # last call wins


@cfunc(_PRE_SOLVE, cache=True)
def _box_wall(arb, space, data):
    ctx, ctxf = carray(data, CONTEXT_SIZE, np.int64), carray(data, CONTEXT_SIZE, np.float64)
    _call_ppp(ctx[F_BODIES], _as_int(arb), ctx[SELF] + 8 * BODY_A, ctx[SELF] + 8 * BODY_B)
    _push_out(ctx, ctxf, ctx[BODY_A], _as_int(arb))


ROBOT_WALL, BOX_WALL = _robot_wall.address, _box_wall.address


def install_pre_solve(space, type_a: int, type_b: int, function: int, ctx: np.ndarray) -> None:
    """Make `function` (a cfunc address) the pre-solve of the (a, b) handler, with the context as data."""
    handler = lib.cpSpaceAddCollisionHandler(space._space, type_a, type_b)
    handler.preSolveFunc = ffi.cast("cpCollisionPreSolveFunc", function)
    handler.userData = ffi.cast("void *", ctx.ctypes.data)


# --- scene state and the follow loops ---------------------------------------------------------------
@njit(cache=True)
def box_poses(ctx, bodies):
    """(n, 3) x, y, angle of the bodies at the given addresses."""
    out = np.empty((bodies.shape[0], 3))
    for i in range(bodies.shape[0]):
        out[i, 0], out[i, 1] = _call_p_vec(ctx[F_GET_P], bodies[i])
        out[i, 2] = _call_p_d(ctx[F_GET_A], bodies[i])
    return out


@njit(cache=True)
def follow(ctx, path, heads, st, p, x, y, th, max_steps, dt):
    """PhysicsScene.follow: up to `max_steps` pymunk steps of the path follower."""
    body, space = ctx[ROBOT], ctx[SPACE]
    hit_any = False
    n = 0
    vx, vy, w = ctl.command(path, heads, st, x, y, th, p)
    while n < max_steps:
        _call_pdd(ctx[F_SET_V], body, vx, vy)
        _call_pd(ctx[F_SET_W], body, w)
        _call_pd(ctx[F_STEP], space, dt)
        x0, y0 = x, y
        x, y = _call_p_vec(ctx[F_GET_P], body)
        th = _call_p_d(ctx[F_GET_A], body)
        hit = ctx[FLAG] != 0
        hit_any |= hit
        n += 1
        status, vx, vy, w = ctl.finish_then_command(path, heads, st, x0, y0, x, y, th, hit, p)
        if status != ctl.RUNNING:
            break
    return x, y, th, n, hit_any


@njit(cache=True)
def drive(ctx, bodies, path, heads, st, p, statics, skip, recheck, dt):
    """BoxDeliveryWorld._follow without a recorder, in one call: free motion and contact chunks alternate.

    Returns (physics steps, of which through pymunk, main body hit a static at some step).
    """
    body = ctx[ROBOT]
    x, y = _call_p_vec(ctx[F_GET_P], body)
    th = _call_p_d(ctx[F_GET_A], body)
    pose = np.empty(3)
    hit_any = False
    steps = contact = 0
    chunk = recheck
    while st[ctl.STATUS] == ctl.RUNNING:
        if skip:
            pose[0], pose[1], pose[2] = x, y, th
            hit = ctx[FLAG] != 0
            n = ctl.advance_free(path, heads, st, pose, box_poses(ctx, bodies), statics, p, hit, ctl.UNLIMITED)
            chunk = recheck if n else min(8 * recheck, 2 * chunk)
            if n:
                steps += n
                x, y, th = pose[0], pose[1], pose[2]
                _call_pdd(ctx[F_SET_P], body, x, y)
                _call_pd(ctx[F_SET_A], body, th)
            if st[ctl.STATUS] != ctl.RUNNING:
                break
        limit = chunk if skip else int(p[ctl.P_STEP_LIMIT])
        x, y, th, n, hit = follow(ctx, path, heads, st, p, x, y, th, limit, dt)
        contact += n
        hit_any |= hit
    _call_pdd(ctx[F_SET_V], body, 0.0, 0.0)
    _call_pd(ctx[F_SET_W], body, 0.0)
    return steps + contact, contact, hit_any
