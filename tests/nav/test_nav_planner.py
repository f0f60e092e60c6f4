"""rdbot.nav.astar: optimal under SPEC §3's moves, legal paths, clear failures, the 5-cell snap rule."""

import contextlib
import math
import threading

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import lil_matrix
from scipy.sparse.csgraph import dijkstra

from rdbot.nav import GridCache, NoPath, astar
from rdbot.nav.planner import MAX_CELLS


def dijkstra_cost(blocked: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> float:
    """Ground truth, written independently of the planner: one explicit edge per legal move."""
    rows, cols = blocked.shape
    graph = lil_matrix((blocked.size, blocked.size))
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
                    graph[r * cols + c, nr * cols + nc] = math.sqrt(2) if dr and dc else 1.0
    return float(dijkstra(graph.tocsr(), indices=start[0] * cols + start[1])[goal[0] * cols + goal[1]])


def legal_cost(path: list[tuple[int, int]], blocked: np.ndarray) -> float:
    """The path's cost, asserting every cell is free and no step cuts a corner."""
    cost = 0.0
    for (r0, c0), (r1, c1) in zip(path, path[1:], strict=False):
        dr, dc = r1 - r0, c1 - c0
        assert max(abs(dr), abs(dc)) == 1, f"{(r0, c0)} -> {(r1, c1)} is not a move to a neighbour"
        if dr and dc:
            assert not blocked[r0 + dr, c0] and not blocked[r0, c0 + dc], f"{(r0, c0)} -> {(r1, c1)} cuts"
        cost += math.sqrt(2) if dr and dc else 1.0
    assert not any(blocked[cell] for cell in path)
    return cost


@st.composite
def maps_with_query(draw):
    rows = draw(st.integers(1, 14))
    cols = draw(st.integers(1, 14))
    density = draw(st.sampled_from([0.0, 0.15, 0.3, 0.45]))
    seed = draw(st.integers(0, 2**32 - 1))
    blocked = np.random.default_rng(seed).random((rows, cols)) < density
    free = np.argwhere(~blocked)
    if len(free) == 0:
        blocked[0, 0] = False
        free = np.argwhere(~blocked)
    start = tuple(int(v) for v in free[draw(st.integers(0, len(free) - 1))])
    goal = tuple(int(v) for v in free[draw(st.integers(0, len(free) - 1))])
    return blocked, start, goal


@settings(max_examples=250, deadline=None)
@given(maps_with_query())
def test_path_cost_equals_independent_dijkstra_and_path_is_legal(case):
    blocked, start, goal = case
    best = dijkstra_cost(blocked, start, goal)
    if math.isinf(best):
        with pytest.raises(NoPath, match="walls separate them"):
            astar(blocked, start, goal)
        return
    path = astar(blocked, start, goal)
    assert path[0] == start and path[-1] == goal
    assert abs(legal_cost(path, blocked) - best) <= 1e-9


@settings(max_examples=60, deadline=None)
@given(maps_with_query(), st.lists(st.tuples(st.integers(0, 13), st.integers(0, 13)), min_size=4, max_size=4))
def test_repeated_queries_on_one_grid_stay_optimal(case, others):
    # From the second query on an identical grid the planner adds landmark distances to its heuristic.
    blocked, start, goal = case
    cache = GridCache()
    rows, cols = blocked.shape
    goals = [goal] + [(r % rows, c % cols) for r, c in others if not blocked[r % rows, c % cols]]
    for target in goals:
        best = dijkstra_cost(blocked, start, target)
        if math.isinf(best):
            with pytest.raises(NoPath):
                astar(blocked, start, target, cache)
        else:
            assert abs(legal_cost(astar(blocked.copy(), start, target, cache), blocked) - best) <= 1e-9


@pytest.mark.parametrize("seed", range(6))
def test_optimal_on_larger_random_maps(seed):
    rng = np.random.default_rng(seed)
    blocked = rng.random((40, 55)) < 0.3
    free = np.argwhere(~blocked)
    cache = GridCache()
    for _ in range(4):
        start, goal = (tuple(int(v) for v in free[i]) for i in rng.integers(0, len(free), 2))
        best = dijkstra_cost(blocked, start, goal)
        if math.isinf(best):
            with pytest.raises(NoPath):
                astar(blocked, start, goal, cache)
        else:
            assert abs(legal_cost(astar(blocked, start, goal, cache), blocked) - best) <= 1e-9
    assert cache.lookup(blocked) is not None  # the later queries ran with landmarks


def test_open_floor_path_is_straight_and_diagonal_as_short_as_octile():
    path = astar(np.zeros((30, 40), bool), (2, 3), (20, 37))
    assert legal_cost(path, np.zeros((30, 40), bool)) == pytest.approx(16 + 18 * math.sqrt(2), abs=1e-9)


def test_no_corner_cutting_between_two_diagonal_walls():
    blocked = np.array([[False, True], [True, False]])
    with pytest.raises(NoPath):
        astar(blocked, (0, 0), (1, 1))
    blocked = np.array([[False, True], [False, False]])
    assert astar(blocked, (0, 0), (1, 1)) == [(0, 0), (1, 0), (1, 1)]


def test_start_equal_to_goal_is_a_one_cell_path():
    assert astar(np.zeros((3, 3), bool), (1, 2), (1, 2)) == [(1, 2)]


def test_disconnected_areas_raise_no_path_with_reason():
    blocked = np.zeros((10, 10), bool)
    blocked[:, 5] = True
    with pytest.raises(NoPath, match=r"no path from start \(2, 1\) to goal \(7, 8\).*walls separate them"):
        astar(blocked, (2, 1), (7, 8))


def test_enclosed_goal_raises_no_path():
    blocked = np.zeros((9, 9), bool)
    blocked[3:6, 3:6] = True
    blocked[4, 4] = False
    with pytest.raises(NoPath, match="walls separate them"):
        astar(blocked, (0, 0), (4, 4))


@pytest.mark.parametrize("cell", [(-1, 0), (0, 10), (10, 3)])
def test_cells_outside_the_map_raise_no_path(cell):
    with pytest.raises(NoPath, match=r"outside the 10 x 10 map"):
        astar(np.zeros((10, 10), bool), cell, (1, 1))
    with pytest.raises(NoPath, match=r"goal .* outside"):
        astar(np.zeros((10, 10), bool), (1, 1), cell)


def walled_in(radius_free: float) -> np.ndarray:
    """A 31 x 31 map, free except cells nearer than `radius_free` to the centre (15, 15)."""
    r, c = np.mgrid[:31, :31]
    return np.hypot(r - 15, c - 15) < radius_free


def test_goal_inside_a_wall_moves_to_the_nearest_free_cell_five_cells_away():
    blocked = walled_in(5)  # the nearest free cells are exactly 5 away: (10, 15) first (smaller row)
    path = astar(blocked, (0, 0), (15, 15))
    assert path[-1] == (10, 15)
    assert astar(blocked, (15, 15), (0, 0))[0] == (10, 15)


def test_nearest_free_cell_is_euclidean_not_chebyshev():
    blocked = np.ones((15, 15), bool)
    blocked[10, 10] = False  # offset (3, 3): 3 by Chebyshev, 4.24 by Euclid
    blocked[11, 7] = False  # offset (4, 0): 4 by both
    assert astar(blocked, (7, 7), (7, 7)) == [(11, 7)]


def test_snap_ties_go_to_the_smaller_row_then_the_smaller_column():
    blocked = np.ones((7, 7), bool)
    blocked[3, 1] = blocked[3, 5] = blocked[1, 3] = blocked[5, 3] = False  # all 2 away from (3, 3)
    assert astar(blocked, (3, 3), (3, 3)) == [(1, 3)]
    blocked[1, 3] = blocked[5, 3] = True
    assert astar(blocked, (3, 3), (3, 3)) == [(3, 1)]


def test_no_free_cell_within_five_cells_raises_no_path():
    blocked = walled_in(6)  # nearest free cells are 6 away
    with pytest.raises(NoPath, match=r"goal \(15, 15\) is inside a wall and no free cell lies within 5"):
        astar(blocked, (0, 0), (15, 15))
    with pytest.raises(NoPath, match=r"start \(15, 15\) is inside a wall"):
        astar(blocked, (15, 15), (0, 0))


@pytest.mark.parametrize(
    ("blocked", "message"),
    [
        ([[False, False]], "numpy array"),
        (np.zeros((3, 3), int), "dtype int64: pass `grid != 0`"),
        (np.zeros((2, 2, 2), bool), r"2-D array .* shape \(2, 2, 2\)"),
        (np.zeros((0, 4), bool), "non-empty"),
    ],
)
def test_bad_grids_are_refused_with_what_was_expected(blocked, message):
    with pytest.raises(ValueError, match=message):
        astar(blocked, (0, 0), (0, 1))


def test_too_large_a_grid_is_refused():
    with pytest.raises(ValueError, match=f"more than the {MAX_CELLS}"):
        astar(np.zeros((MAX_CELLS // 100 + 1, 100), bool), (0, 0), (0, 1))


@pytest.mark.parametrize("cell", [(1.5, 2), (1,), "ab", None])
def test_bad_cells_are_refused(cell):
    with pytest.raises(ValueError, match=r"start must be a \(row, col\) pair of integers"):
        astar(np.zeros((4, 4), bool), cell, (0, 0))


def test_numpy_integer_cells_are_accepted():
    assert astar(np.zeros((4, 4), bool), (np.int64(0), np.int32(0)), (0, 2)) == [(0, 0), (0, 1), (0, 2)]


def test_reused_work_arrays_do_not_leak_between_grids_or_threads():
    rng = np.random.default_rng(3)
    grids = [rng.random((30, 30)) < 0.25, rng.random((20, 45)) < 0.25]
    for grid in grids:
        grid[0, 0] = grid[-1, -1] = False
    expected = []
    for grid in grids:
        try:
            expected.append(astar(grid, (0, 0), (grid.shape[0] - 1, grid.shape[1] - 1)))
        except NoPath:
            expected.append(None)
    results = []

    def plan_all():
        for _ in range(3):
            for grid in grids:
                try:
                    results.append(astar(grid, (0, 0), (grid.shape[0] - 1, grid.shape[1] - 1)))
                except NoPath:
                    results.append(None)

    threads = [threading.Thread(target=plan_all) for _ in range(3)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert len(results) == 18
    assert sorted(map(repr, results)) == sorted(map(repr, expected * 9))


def test_the_callers_grid_is_left_untouched():
    grid = np.random.default_rng(5).random((15, 15)) < 0.3
    grid[0, 0] = grid[14, 14] = False
    copy = grid.copy()
    with contextlib.suppress(NoPath):
        astar(grid, (0, 0), (14, 14))
    assert np.array_equal(grid, copy)
