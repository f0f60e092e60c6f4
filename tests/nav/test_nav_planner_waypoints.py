"""rdbot.nav.waypoints: collinear merging, smoothing that never crosses walls nor cuts corners, MAX_PATH."""

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rdbot.nav import MAX_PATH, NoPath, PathTooLong, astar, waypoints
from rdbot.nav.planner import astar_cells
from rdbot.nav.waypoints import corners


def segment_touches_cell(a: tuple[int, int], b: tuple[int, int], cell: tuple[int, int]) -> bool:
    """Whether the segment between two cell centres meets the closed unit square of `cell` (exact)."""
    (r0, c0), (r1, c1) = a, b
    low, high = Fraction(0), Fraction(1)
    for start, delta, centre in ((r0, r1 - r0, cell[0]), (c0, c1 - c0, cell[1])):
        lo, hi = Fraction(2 * centre - 1, 2), Fraction(2 * centre + 1, 2)
        if delta == 0:
            if not lo <= start <= hi:
                return False
            continue
        t0, t1 = (lo - start) / delta, (hi - start) / delta
        low, high = max(low, min(t0, t1)), min(high, max(t0, t1))
    return low <= high


def assert_clear(a, b, blocked):
    for cell in map(tuple, np.argwhere(blocked)):
        assert not segment_touches_cell(a, b, cell), f"segment {a} -> {b} touches blocked cell {cell}"


def test_the_exact_segment_oracle_counts_corner_touches():
    assert segment_touches_cell((0, 0), (2, 2), (0, 1))  # through the corner (0.5, 0.5)
    assert not segment_touches_cell((0, 0), (0, 3), (1, 1))
    assert not segment_touches_cell((0, 0), (1, 3), (1, 0))


def test_collinear_cells_are_merged_start_and_goal_kept():
    path = [(0, 0), (0, 1), (0, 2), (1, 3), (2, 4), (3, 4), (4, 4)]
    assert waypoints(path, np.zeros((5, 5), bool)) == [(0, 0), (0, 2), (2, 4), (4, 4)]


def test_short_paths_keep_their_cells():
    blocked = np.zeros((3, 3), bool)
    assert waypoints([(1, 1)], blocked) == [(1, 1)]
    assert waypoints([(1, 1)], blocked, smooth=True) == [(1, 1)]
    assert waypoints([(1, 1), (1, 2)], blocked, smooth=True) == [(1, 1), (1, 2)]


def test_smoothing_takes_the_straight_line_across_open_floor():
    blocked = np.zeros((10, 10), bool)
    path = astar(blocked, (0, 0), (9, 3))
    assert waypoints(path, blocked, smooth=True) == [(0, 0), (9, 3)]


def test_smoothing_does_not_cut_the_corner_of_a_pillar():
    blocked = np.zeros((5, 5), bool)
    blocked[2, 2] = True
    path = [(1, 0), (1, 1), (1, 2), (1, 3), (2, 3), (3, 3)]
    # (1, 0) -> (2, 3) passes exactly through the pillar's corner: the shortcut is refused.
    smoothed = waypoints(path, blocked, smooth=True)
    assert smoothed[0] == (1, 0) and smoothed[-1] == (3, 3)
    for a, b in zip(smoothed, smoothed[1:], strict=False):
        assert_clear(a, b, blocked)
    assert len(smoothed) == 3


def test_exact_corner_crossing_counts_both_cells():
    blocked = np.zeros((3, 3), bool)
    blocked[0, 1] = True  # the segment (0, 0) -> (2, 2) passes the corner it shares with (1, 1)
    assert waypoints([(0, 0), (1, 0), (1, 1), (2, 2)], blocked, smooth=True) == [(0, 0), (1, 0), (2, 2)]


@st.composite
def planned_paths(draw):
    rows, cols = draw(st.integers(2, 16)), draw(st.integers(2, 16))
    density = draw(st.sampled_from([0.1, 0.25, 0.4]))
    blocked = np.random.default_rng(draw(st.integers(0, 2**32 - 1))).random((rows, cols)) < density
    free = np.argwhere(~blocked)
    if len(free) < 2:
        blocked[:] = False
        free = np.argwhere(~blocked)
    start, goal = (tuple(int(v) for v in free[draw(st.integers(0, len(free) - 1))]) for _ in range(2))
    try:
        return blocked, astar(blocked, start, goal)
    except NoPath:
        return blocked, [start]


@settings(max_examples=150, deadline=None)
@given(planned_paths())
def test_waypoints_are_path_cells_in_order_and_smoothing_never_touches_a_wall(case):
    blocked, path = case
    merged = waypoints(path, blocked)
    smoothed = waypoints(path, blocked, smooth=True)
    for points in (merged, smoothed):
        assert points[0] == path[0] and points[-1] == path[-1]
        indices = [path.index(point) for point in points]
        assert indices == sorted(set(indices))
    assert len(smoothed) <= len(merged)
    for a, b in zip(smoothed, smoothed[1:], strict=False):
        assert_clear(a, b, blocked)


@settings(max_examples=100, deadline=None)
@given(planned_paths())
def test_the_unchecked_corners_of_astars_array_are_the_checked_waypoints_of_its_list(case):
    """What the pilot calls (astar_cells, corners: no list, no walk check) answers as astar, waypoints."""
    blocked, path = case
    if len(path) > 1:
        assert astar_cells(blocked, path[0], path[-1]).tolist() == [list(cell) for cell in path]
    cells = np.asarray(path, dtype=np.int64)
    for smooth in (False, True):
        assert corners(cells, blocked, smooth) == waypoints(path, blocked, smooth)


def serpentine(corridors: int, width: int = 6) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """Corridors one cell wide joined by gaps at alternate ends, and its only path end to end."""
    blocked = np.zeros((2 * corridors - 1, width), bool)
    for i in range(corridors - 1):
        wall = 2 * i + 1
        blocked[wall, :] = True
        blocked[wall, width - 1 if i % 2 == 0 else 0] = False
    goal = (2 * corridors - 2, width - 1 if corridors % 2 else 0)
    return blocked, astar(blocked, (0, 0), goal)


def test_a_maze_needing_more_than_max_path_waypoints_raises_path_too_long():
    blocked, path = serpentine(160)
    with pytest.raises(PathTooLong, match=f"more than MAX_PATH = {MAX_PATH}"):
        waypoints(path, blocked)
    with pytest.raises(PathTooLong, match="even after smoothing"):
        waypoints(path, blocked, smooth=True)


def test_a_maze_within_max_path_waypoints_is_kept_whole():
    blocked, path = serpentine(60)
    points = waypoints(path, blocked, smooth=True)
    assert len(points) <= MAX_PATH
    assert points[0] == path[0] and points[-1] == path[-1]


@pytest.mark.parametrize(
    ("path", "message"),
    [
        ([], "non-empty"),
        ([(0, 0, 0)], "non-empty sequence of"),
        ([(0, 0), (0, 2)], r"step 0 -> 1 from \(0, 0\) to \(0, 2\) is not a move to a neighbouring cell"),
        ([(0, 0), (0, 0)], "is not a move"),
        ([(0, 0), (1, 1)], "cuts the corner"),
        ([(0, 0), (5, 0)], r"path cell 1 \(5, 0\) is outside the 3 x 3 map"),
        ([(0, 0), (0, 1)], r"path cell 1 \(0, 1\) is blocked"),
        ([("a", 0)], "integer pairs"),
    ],
)
def test_paths_that_are_not_legal_walks_are_refused(path, message):
    blocked = np.zeros((3, 3), bool)
    blocked[0, 1] = True
    with pytest.raises(ValueError, match=message):
        waypoints(path, blocked)
