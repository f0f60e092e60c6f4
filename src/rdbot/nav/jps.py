"""Jump Point Search with an ALT heuristic, compiled: the planner's search (`planner.astar` its front door).

JPS (Harabor & Grastien, in the no-corner-cutting form of their 2014 paper) runs over the padded,
flattened grid (`alt.padded_free`: free cells True, a blocked border one cell wide), with costs
held exactly as step counts (a straight, b diagonal) and the heuristic max(octile, the ALT
landmark bounds |d(L, goal) - d(L, n)|) when the grid has landmarks (`alt`). docs/planner.md
says why the result is exactly optimal.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from rdbot.nav import heap


@njit(cache=True, nogil=True, inline="always")
def _straight(free, x, step, side, goal):
    """Steps to the next jump point from x along a cardinal `step`, or 0 if a wall comes first."""
    k = 0
    while True:
        x += step
        k += 1
        if not free[x]:
            return 0
        if x == goal:
            return k
        if (free[x - side] and not free[x - step - side]) or (free[x + side] and not free[x - step + side]):
            return k


@njit(cache=True, nogil=True, inline="always")
def _jump(free, x, d_row, d_col, width, goal):
    """Steps to the next jump point from x in direction (d_row, d_col), or 0 if there is none."""
    if d_row == 0:
        return _straight(free, x, d_col, width, goal)
    vertical = d_row * width
    if d_col == 0:
        return _straight(free, x, vertical, 1, goal)
    k = 0
    while free[x + d_col] and free[x + vertical] and free[x + vertical + d_col]:
        x += vertical + d_col
        k += 1
        if x == goal or _straight(free, x, d_col, width, goal) or _straight(free, x, vertical, 1, goal):
            return k
    return 0


@njit(cache=True, nogil=True)
def _successors(free, u, d_row, d_col, width, rows, cols):
    """The directions JPS explores from u reached along (d_row, d_col); returns how many it wrote."""
    if d_row == 0 and d_col == 0:
        count = 0
        for r in (-1, 0, 1):
            for c in (-1, 0, 1):
                if r or c:
                    rows[count], cols[count] = r, c
                    count += 1
        return count
    rows[0], cols[0] = d_row, d_col
    if d_row and d_col:
        rows[1], cols[1], rows[2], cols[2] = d_row, 0, 0, d_col
        return 3
    count = 1
    for side in (-1, 1):
        # A free side cell whose cell behind is blocked is a forced neighbour: go there, and diagonally on.
        s_row, s_col = (0, side) if d_row else (side, 0)
        beside = u + s_row * width + s_col
        if free[beside] and not free[beside - d_row * width - d_col]:
            rows[count], cols[count] = s_row, s_col
            rows[count + 1], cols[count + 1] = s_row + d_row, s_col + d_col
            count += 2
    return count


@njit(cache=True, nogil=True)
def search(free, width, start, goal, landmarks, state, steps_a, steps_b, parent, d_row, d_col, pos, keys,
            nodes):
    """JPS + ALT from start to goal on the padded flat grid: the path as padded indices, empty if none.

    `landmarks` holds `alt`'s landmark distances per padded cell, or no column (octile alone);
    the other arrays are the planner's work arrays (`planner._Workspace`), overwritten.
    """
    sqrt2 = np.sqrt(2.0)
    state[:] = 0  # 0 unseen, 1 open, 2 closed
    goal_r, goal_c = goal // width, goal % width
    to_goal = landmarks[goal if landmarks.shape[1] else 0]
    steps_a[start] = 0
    steps_b[start] = 0
    parent[start] = -1
    d_row[start] = 0
    d_col[start] = 0
    state[start] = 1
    size = heap.push(keys, nodes, pos, 0, 0, start)
    todo_r = np.empty(8, np.int64)
    todo_c = np.empty(8, np.int64)
    while size > 0:
        u, size = heap.pop(keys, nodes, pos, size)
        state[u] = 2
        if u == goal:
            return _trace(parent, d_row, d_col, width, goal)
        u_r, u_c = u // width, u % width
        for i in range(_successors(free, u, d_row[u], d_col[u], width, todo_r, todo_c)):
            e_r, e_c = todo_r[i], todo_c[i]
            k = _jump(free, u, e_r, e_c, width, goal)
            if k == 0:
                continue
            v = u + k * (e_r * width + e_c)
            seen = state[v]
            if seen == 2:
                continue
            diagonal = e_r != 0 and e_c != 0
            a = steps_a[u] + (0 if diagonal else k)
            b = steps_b[u] + (k if diagonal else 0)
            g = a + b * sqrt2
            if seen == 1 and g >= steps_a[v] + steps_b[v] * sqrt2:
                continue
            steps_a[v] = a
            steps_b[v] = b
            parent[v] = u
            d_row[v] = e_r
            d_col[v] = e_c
            h_r, h_c = abs(u_r + k * e_r - goal_r), abs(u_c + k * e_c - goal_c)
            h = abs(h_r - h_c) + min(h_r, h_c) * sqrt2
            for j in range(landmarks.shape[1]):
                if to_goal[j] >= 0.0:
                    h = max(h, abs(to_goal[j] - landmarks[v, j]))
            key = heap.cost_key(g + h, g)
            if seen == 1:
                heap.decrease(keys, nodes, pos, key, v)
            else:
                state[v] = 1
                size = heap.push(keys, nodes, pos, size, key, v)
    return np.empty(0, np.int64)


@njit(cache=True, nogil=True)
def _trace(parent, d_row, d_col, width, goal):
    """Every cell from the start to `goal`, filling in the straight runs between jump points."""
    length = 1
    node = goal
    while parent[node] != -1:
        length += max(abs(node // width - parent[node] // width), abs(node % width - parent[node] % width))
        node = parent[node]
    path = np.empty(length, np.int64)
    node = goal
    i = length - 1
    path[i] = node
    while parent[node] != -1:
        back = -(d_row[node] * width + d_col[node])
        target = parent[node]
        while node != target:
            node += back
            i -= 1
            path[i] = node
    return path
