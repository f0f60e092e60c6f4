"""People's routes, compiled: a distance-to-destination field over the walk grid, and a route down it.

People are not robots: they plan nothing, they know which way a place is. `distance_field`
gives, for every free cell of the people's walk grid (`blocked`: True where a person's body
would not fit), the length of the shortest 8-connected way to the destination cell, a side
counting 5 and a diagonal 7 (a close integer match of 1 and √2, so a bucket queue finds it in
one pass over the cells); `UNREACHED` where the destination cannot be reached. `route` walks
down the field from where someone stands and keeps the corners: the farthest cell ahead they
can see in a straight line (within `_SIGHT_CELLS`), then the farthest seen from there, and so on.
"""

from __future__ import annotations

import numba
import numpy as np

UNREACHED = np.iinfo(np.int32).max
SIDE, DIAGONAL = 5, 7  # the cost of a step to a side or a diagonal neighbour
_BUCKETS = 8  # more than the dearest step: the bucket queue's ring
_SIGHT_CELLS = 20  # a route's straight legs are at most this many cells long
_STEPS = ((-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (-1, 1), (1, -1), (1, 1))  # sides first, then diagonals


@numba.njit(cache=True)
def _open(blocked: np.ndarray, r: int, c: int, dr: int, dc: int) -> bool:
    """Whether the step (dr, dc) from cell (r, c) lands on a free cell without cutting a blocked corner."""
    rows, cols = blocked.shape
    nr, nc = r + dr, c + dc
    if nr < 0 or nc < 0 or nr >= rows or nc >= cols or blocked[nr, nc]:
        return False
    return dr == 0 or dc == 0 or not (blocked[r + dr, c] or blocked[r, c + dc])


@numba.njit(cache=True)
def distance_field(blocked: np.ndarray, goal_r: int, goal_c: int) -> np.ndarray:
    """Every cell's cost (SIDE, DIAGONAL steps) to the goal cell over the free cells; UNREACHED if cut off.

    Dijkstra's search with a ring of buckets (Dial's): the costs are small integers, so cells leave
    the queue in cost order by walking the ring, no heap. It runs over the grid flattened with a
    blocked border one cell wide, so no step needs a bounds check.
    """
    rows, cols = blocked.shape
    width = cols + 2
    free = np.zeros((rows + 2) * width, dtype=np.bool_)
    for r in range(rows):
        for c in range(cols):
            free[(r + 1) * width + c + 1] = not blocked[r, c]
    flat = np.full((rows + 2) * width, UNREACHED, dtype=np.int32)
    sides = (-width, width, -1, 1)
    pool = rows * cols * len(_STEPS) + 1  # every cell is queued at most once per neighbour
    node_cell = np.empty(pool, dtype=np.int64)
    node_next = np.empty(pool, dtype=np.int64)
    heads = np.full(_BUCKETS, -1, dtype=np.int64)
    goal = (goal_r + 1) * width + goal_c + 1
    flat[goal] = 0
    node_cell[0], node_next[0], heads[0] = goal, -1, 0
    used, queued, d = 1, 1, 0
    while queued:
        bucket = d % _BUCKETS
        while heads[bucket] >= 0:
            node = heads[bucket]
            heads[bucket] = node_next[node]
            queued -= 1
            at = node_cell[node]
            if flat[at] != d:  # queued again since at a lower cost
                continue
            for k in range(8):
                if k < 4:
                    to, cost = at + sides[k], d + SIDE
                    if not free[to]:
                        continue
                else:  # a diagonal: both sides it passes between must be free
                    vertical, horizontal = sides[(k - 4) // 2], sides[2 + (k - 4) % 2]
                    to, cost = at + vertical + horizontal, d + DIAGONAL
                    if not (free[to] and free[at + vertical] and free[at + horizontal]):
                        continue
                if cost < flat[to]:
                    flat[to] = cost
                    ring = cost % _BUCKETS
                    node_cell[used], node_next[used], heads[ring] = to, heads[ring], used
                    used += 1
                    queued += 1
        d += 1
    return flat.reshape(rows + 2, width)[1:-1, 1:-1].copy()


@numba.njit(cache=True)
def _in_sight(blocked: np.ndarray, grid: float, x: float, y: float, tx: float, ty: float) -> bool:
    """Whether the straight line from (x, y) to (tx, ty) crosses only free cells (its start cell aside).

    A grid traversal (Amanatides & Woo) visits every cell the line enters; through a cell corner,
    both cells beside it must be free.
    """
    rows, cols = blocked.shape
    r, c = int(y / grid), int(x / grid)
    end_r, end_c = int(ty / grid), int(tx / grid)
    dx, dy = tx - x, ty - y
    step_c = 1 if dx > 0 else -1
    step_r = 1 if dy > 0 else -1
    next_x = ((c + (dx > 0)) * grid - x) / dx if dx != 0 else np.inf  # line fraction at the next column
    next_y = ((r + (dy > 0)) * grid - y) / dy if dy != 0 else np.inf
    span_x = grid / abs(dx) if dx != 0 else np.inf
    span_y = grid / abs(dy) if dy != 0 else np.inf
    for _ in range(abs(end_r - r) + abs(end_c - c)):
        if r == end_r and c == end_c:
            break
        if abs(next_x - next_y) < 1e-9:  # through a corner
            if not (_free(blocked, r, c + step_c) and _free(blocked, r + step_r, c)):
                return False
            r, c, next_x, next_y = r + step_r, c + step_c, next_x + span_x, next_y + span_y
        elif next_x < next_y:
            c, next_x = c + step_c, next_x + span_x
        else:
            r, next_y = r + step_r, next_y + span_y
        if not (0 <= r < rows and 0 <= c < cols) or blocked[r, c]:
            return False
    return True


@numba.njit(cache=True)
def _free(blocked: np.ndarray, r: int, c: int) -> bool:
    rows, cols = blocked.shape
    return 0 <= r < rows and 0 <= c < cols and not blocked[r, c]


@numba.njit(cache=True)
def route(dist: np.ndarray, blocked: np.ndarray, grid: float, x: float, y: float) -> np.ndarray:
    """The corners (k, 2), metres, of a way from (x, y) down `dist` to its goal cell's centre, the goal last.

    Empty when the goal cannot be reached from there. Someone standing off the walk grid (pressed to
    a wall, stepped aside) starts from the nearest reachable cell within two cells.
    """
    rows, cols = blocked.shape
    r = min(rows - 1, max(0, int(y / grid)))
    c = min(cols - 1, max(0, int(x / grid)))
    if dist[r, c] == UNREACHED:
        best = UNREACHED
        for dr in range(-2, 3):
            for dc in range(-2, 3):
                nr, nc = r + dr, c + dc
                if 0 <= nr < rows and 0 <= nc < cols and dist[nr, nc] < best:
                    best, br, bc = dist[nr, nc], nr, nc
        if best == UNREACHED:
            return np.empty((0, 2))
        r, c = br, bc
    chain = [(r, c)]
    while dist[r, c] > 0:  # down the field: a lower neighbour always exists (the one it was reached from)
        best, br, bc = dist[r, c], r, c
        for dr, dc in _STEPS:
            if _open(blocked, r, c, dr, dc) and dist[r + dr, c + dc] < best:
                best, br, bc = dist[r + dr, c + dc], r + dr, c + dc
        r, c = br, bc
        chain.append((r, c))
    corners = []
    ax, ay, at = x, y, 0
    while at < len(chain) - 1:
        ahead = at + 1
        while (ahead + 1 < len(chain) and ahead + 1 - at <= _SIGHT_CELLS
               and _in_sight(blocked, grid, ax, ay, (chain[ahead + 1][1] + 0.5) * grid,
                             (chain[ahead + 1][0] + 0.5) * grid)):
            ahead += 1
        ax, ay, at = (chain[ahead][1] + 0.5) * grid, (chain[ahead][0] + 0.5) * grid, ahead
        corners.append((ax, ay))
    if not corners:  # already in the goal cell: its centre
        corners.append(((c + 0.5) * grid, (r + 0.5) * grid))
    out = np.empty((len(corners), 2))
    for k in range(len(corners)):
        out[k, 0], out[k, 1] = corners[k]
    return out
