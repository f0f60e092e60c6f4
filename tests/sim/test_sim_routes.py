"""People's ways: the distance field to a place is the shortest way over the walk grid, and a route
down it keeps to free cells, turns only where the line of sight ends, and gets through doorways."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from sim_floors import MPP, WALL_M, corridor_walls

from rdbot.sim.floor import Floor
from rdbot.sim.kernels import routes
from rdbot.sim.scenery.routes import WalkGrid

GRID = 0.2


def _reference_field(blocked: np.ndarray, goal: tuple[int, int]) -> np.ndarray:
    """scipy's Dijkstra over the same moves: sides 5, diagonals 7, no diagonal between two blocked cells."""
    rows, cols = blocked.shape
    tails, heads, costs = [], [], []
    for r in range(rows):
        for c in range(cols):
            if blocked[r, c]:
                continue
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    nr, nc = r + dr, c + dc
                    if (dr, dc) == (0, 0) or not (0 <= nr < rows and 0 <= nc < cols) or blocked[nr, nc]:
                        continue
                    if dr and dc and (blocked[r + dr, c] or blocked[r, c + dc]):
                        continue
                    tails.append(r * cols + c)
                    heads.append(nr * cols + nc)
                    costs.append(routes.DIAGONAL if dr and dc else routes.SIDE)
    graph = coo_matrix((costs, (tails, heads)), shape=(rows * cols, rows * cols)).tocsr()
    return dijkstra(graph, indices=goal[0] * cols + goal[1]).reshape(rows, cols)


def _free_line(blocked: np.ndarray, a: tuple[float, float], b: tuple[float, float]) -> bool:
    """Whether the segment a-b crosses only free cells, sampled every 1 cm (its first cell aside)."""
    first = (int(a[1] / GRID), int(a[0] / GRID))
    for t in np.linspace(0.0, 1.0, max(2, int(math.dist(a, b) / 0.01))):
        cell = (int((a[1] + t * (b[1] - a[1])) / GRID), int((a[0] + t * (b[0] - a[0])) / GRID))
        if cell != first and blocked[cell]:
            return False
    return True


@pytest.mark.parametrize("seed", range(6))
def test_the_distance_field_is_the_shortest_way_to_the_goal_over_free_cells(seed):
    rng = np.random.default_rng(seed)
    blocked = rng.random((23, 31)) < 0.3
    goal = tuple(int(v) for v in np.argwhere(~blocked)[rng.integers((~blocked).sum())])
    field = routes.distance_field(blocked, *goal)
    expected = _reference_field(blocked, goal)
    reached = np.isfinite(expected)
    assert np.array_equal(field[reached], expected[reached].astype(np.int32))
    assert np.all(field[~reached] == routes.UNREACHED)


@pytest.mark.parametrize("seed", range(6))
def test_a_route_keeps_to_free_cells_and_ends_at_the_goal(seed):
    rng = np.random.default_rng(seed)
    blocked = rng.random((23, 31)) < 0.2
    free = np.argwhere(~blocked)
    goal = tuple(int(v) for v in free[rng.integers(len(free))])
    field = routes.distance_field(blocked, *goal)
    for r, c in free[rng.permutation(len(free))[:20]]:
        start = ((c + 0.5) * GRID, (r + 0.5) * GRID)
        corners = [tuple(p) for p in routes.route(field, blocked, GRID, *start)]
        if field[r, c] == routes.UNREACHED:
            assert corners == []
            continue
        assert corners[-1] == pytest.approx(((goal[1] + 0.5) * GRID, (goal[0] + 0.5) * GRID))
        legs = zip([start, *corners], corners, strict=False)
        assert all(_free_line(blocked, a, b) for a, b in legs)


def test_in_the_open_the_way_is_straight():
    blocked = np.zeros((30, 30), dtype=bool)
    field = routes.distance_field(blocked, 17, 11)
    corners = routes.route(field, blocked, GRID, 0.3, 0.5)
    assert corners.tolist() == [[11.5 * GRID, 17.5 * GRID]]  # one leg: no staircase of 8 directions


def test_people_find_the_doorway_between_two_rooms():
    walls = corridor_walls(6.0, 12.0)
    middle = walls.shape[1] // 2
    walls[:, middle - 5 : middle + 5] = True  # a wall across the hall at x = 6.2 m
    door = slice(round((WALL_M + 0.5) / MPP), round((WALL_M + 1.7) / MPP))  # 1.2 m wide, near y = 1.3 m
    walls[door, middle - 5 : middle + 5] = False
    grid = WalkGrid(Floor(walls, MPP), body_radius_m=0.22, grid_m=GRID)
    corners = grid.route((10.1, 5.1), 2.0, 5.0)  # from the west room's far side to the east room's
    assert corners[-1] == pytest.approx((10.1, 5.1))
    assert any(abs(x - 6.2) < 0.5 and 0.5 < y < 2.0 for x, y in corners)  # by way of the doorway
    assert all(_free_line(grid.blocked, a, b) for a, b in zip([(2.0, 5.0), *corners], corners, strict=False))
    assert grid.route((10.1, 5.1), 2.0, 5.0) == corners  # the field kept: the same way again


def test_a_place_out_of_reach_has_no_route():
    walls = corridor_walls(6.0, 12.0)
    middle = walls.shape[1] // 2
    walls[:, middle - 5 : middle + 5] = True  # no doorway
    grid = WalkGrid(Floor(walls, MPP), body_radius_m=0.22, grid_m=GRID)
    assert grid.route((10.0, 5.0), 2.0, 5.0) == []
