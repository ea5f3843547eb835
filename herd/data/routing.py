"""Compiled grid routines of the scripted demonstrator: cost-weighted Dijkstra, line costs, shortcuts, arcs.

Kept apart from the demonstrator's heuristics (herd.data.scripted_demonstrator) so that file reads as the
decisions it makes; these are the geometry it makes them with.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _heap_push(keys, nodes, size, key, node):
    k = size
    keys[k], nodes[k] = key, node
    while k > 0:
        parent = (k - 1) // 2
        if keys[parent] <= keys[k]:
            break
        keys[parent], keys[k] = keys[k], keys[parent]
        nodes[parent], nodes[k] = nodes[k], nodes[parent]
        k = parent
    return size + 1


@njit(cache=True)
def _heap_pop(keys, nodes, size):
    key, node = keys[0], nodes[0]
    size -= 1
    keys[0], nodes[0] = keys[size], nodes[size]
    k = 0
    while True:
        a, b, m = 2 * k + 1, 2 * k + 2, k
        if a < size and keys[a] < keys[m]:
            m = a
        if b < size and keys[b] < keys[m]:
            m = b
        if m == k:
            break
        keys[m], keys[k] = keys[k], keys[m]
        nodes[m], nodes[k] = nodes[k], nodes[m]
        k = m
    return key, node, size


@njit(cache=True)
def cost_dijkstra(free, cost, si, sj, target):
    """8-connected Dijkstra on `free`; an edge costs its length (px) times the mean cost of its cells.

    Stops once the flat `target` is settled (target < 0: settles everything). Returns (g, parent).
    """
    rows, cols = free.shape
    n = rows * cols
    g = np.full(n, np.inf)
    parent = np.full(n, -1, np.int64)
    done = np.zeros(n, np.bool_)
    cap = 8 * n + 1
    keys = np.empty(cap)
    nodes = np.empty(cap, np.int64)
    s = si * cols + sj
    g[s] = 0.0
    size = _heap_push(keys, nodes, 0, 0.0, s)
    while size > 0:
        d, u, size = _heap_pop(keys, nodes, size)
        if done[u]:
            continue
        done[u] = True
        if u == target:
            break
        i, j = u // cols, u % cols
        for di in range(-1, 2):
            for dj in range(-1, 2):
                ni, nj = i + di, j + dj
                if (di == 0 and dj == 0) or ni < 0 or nj < 0 or ni >= rows or nj >= cols:
                    continue
                v = ni * cols + nj
                if done[v] or not free[ni, nj]:
                    continue
                step = 1.4142135623730951 if di != 0 and dj != 0 else 1.0
                nd = d + step * 0.5 * (cost[i, j] + cost[ni, nj])
                if nd < g[v]:
                    g[v] = nd
                    parent[v] = u
                    size = _heap_push(keys, nodes, size, nd, v)
    return g, parent


@njit(cache=True)
def polyline_cost(free, cost, xs, ys, step, exempt):
    """(integral of cost along the polyline in m, every sample on free space or inside an exempt disc).

    `exempt` rows are (x, y, r): discs around a start or goal that lie off the free space.
    """
    rows, cols = free.shape
    total = 0.0
    ok = True
    for k in range(xs.shape[0] - 1):
        x0, y0, x1, y1 = xs[k], ys[k], xs[k + 1], ys[k + 1]
        length = math.hypot(x1 - x0, y1 - y0)
        n = max(1, int(math.ceil(length / step)))
        for m in range(n + 1):
            t = m / n
            x, y = x0 + t * (x1 - x0), y0 + t * (y1 - y0)
            i = min(max(int(math.floor(rows / 2 - y * 9.6)), 0), rows - 1)
            j = min(max(int(math.floor(cols / 2 + x * 9.6)), 0), cols - 1)
            if m < n:
                total += cost[i, j] * length / n
            if not free[i, j]:
                inside = False
                for e in range(exempt.shape[0]):
                    if math.hypot(x - exempt[e, 0], y - exempt[e, 1]) <= exempt[e, 2]:
                        inside = True
                if not inside:
                    ok = False
    return total, ok


@njit(cache=True)
def shortcut(free, cost, xs, ys, g_m, tolerance, exempt):
    """Greedy line-of-sight straightening: from each kept point, the farthest point whose straight
    segment stays free and costs at most (1 + tolerance) times the route it replaces (+ 1 cm)."""
    n = xs.shape[0]
    keep = [0]
    i = 0
    seg_x = np.empty(2)
    seg_y = np.empty(2)
    while i < n - 1:
        j = n - 1
        while j > i + 1:
            seg_x[0], seg_x[1], seg_y[0], seg_y[1] = xs[i], xs[j], ys[i], ys[j]
            c, ok = polyline_cost(free, cost, seg_x, seg_y, 0.05, exempt)
            if ok and c <= (g_m[j] - g_m[i]) * (1.0 + tolerance) + 0.01:
                break
            j -= 1
        keep.append(j)
        i = j
    return np.array(keep)


def corner_arc(corner: np.ndarray, u_in: np.ndarray, u_out: np.ndarray, turn: float, tangent: float) -> np.ndarray:
    """Points of the circular arc tangent to both legs of a corner, `tangent` m from it on each leg."""
    a = corner - tangent * u_in
    radius = tangent / math.tan(abs(turn) / 2)
    left = np.array([-u_in[1], u_in[0]]) * math.copysign(1.0, turn)  # towards the turn
    centre = a + radius * left
    start_angle = math.atan2(*(a - centre)[::-1])
    n = max(2, int(math.ceil(abs(turn) * radius / 0.05)) + 1)
    angles = start_angle + np.linspace(0.0, turn, n)
    return centre + radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
