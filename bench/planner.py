"""Planner benchmark: rdbot.nav.astar against python-pathfinding, networkx and pyastar2d, same queries.

Run: `pip install -e '.[bench]' && python bench/planner.py [--queries 50] [--seed 7]`.
Prints, per map, median and p95 time per query for each planner, its ratio to pyastar2d's median,
and how many of its paths are legal (no blocked cell, no corner cut) and optimal to 1e-9 against
scipy's Dijkstra on the same edges. pyastar2d always cuts corners: its row is a speed bound only.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import networkx as nx
import numpy as np
import pyastar2d
from pathfinding.core.diagonal_movement import DiagonalMovement
from pathfinding.core.grid import Grid
from pathfinding.finder.a_star import AStarFinder
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

import baseline
from rdbot.nav import MAX_PATH, GridCache, astar, waypoints
from rdbot.sites import demo_site

Cell = tuple[int, int]
Planner = Callable[[Cell, Cell], list[Cell]]
SQRT2 = math.sqrt(2.0)
# (dr, dc) of the 8 moves, and the two cardinal cells a diagonal move passes (SPEC §3).
MOVES = [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (-1, 1), (1, -1), (1, 1)]


@dataclass(frozen=True, slots=True)
class Row:
    """One planner's figures on one map."""

    name: str
    median_s: float
    p95_s: float
    legal: int
    optimal: int


def legal_edges(blocked: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every legal move as flat (from, to, cost) arrays, built with array operations."""
    rows, cols = blocked.shape
    free = ~blocked
    padded = np.zeros((rows + 2, cols + 2), bool)
    padded[1:-1, 1:-1] = free
    index = np.arange(blocked.size).reshape(blocked.shape)

    def shifted(dr: int, dc: int) -> np.ndarray:
        return padded[1 + dr:1 + dr + rows, 1 + dc:1 + dc + cols]

    sources, targets, costs = [], [], []
    for dr, dc in MOVES:
        ok = free & shifted(dr, dc)
        if dr and dc:
            ok &= shifted(dr, 0) & shifted(0, dc)
        origin = index[ok]
        sources.append(origin)
        targets.append(origin + dr * cols + dc)
        costs.append(np.full(origin.size, SQRT2 if dr and dc else 1.0))
    return np.concatenate(sources), np.concatenate(targets), np.concatenate(costs)


def path_cost(path: list[Cell], blocked: np.ndarray) -> float | None:
    """The cost of a path under our rules, or None if it enters a blocked cell or cuts a corner."""
    total = 0.0
    for (r0, c0), (r1, c1) in zip(path, path[1:], strict=False):
        dr, dc = r1 - r0, c1 - c0
        if max(abs(dr), abs(dc)) != 1 or blocked[r1, c1]:
            return None
        if dr and dc and (blocked[r0 + dr, c0] or blocked[r0, c0 + dc]):
            return None
        total += SQRT2 if dr and dc else 1.0
    return None if blocked[path[0]] else total


def random_map(seed: int) -> np.ndarray:
    """A 250 x 200 grid (50,000 cells) with about 25 % random walls."""
    return np.random.default_rng(seed).random((250, 200)) < 0.25


def queries(blocked: np.ndarray, edges: tuple, count: int, seed: int) -> list[tuple[Cell, Cell]]:
    """`count` seeded (start, goal) pairs drawn from the largest connected area."""
    source, target, cost = edges
    graph = coo_matrix((cost, (source, target)), shape=(blocked.size, blocked.size)).tocsr()
    _, label = connected_components(graph, directed=True, connection="strong")
    label = np.where(blocked.ravel(), -1, label)
    biggest = np.bincount(label[label >= 0]).argmax()
    cells = np.flatnonzero(label == biggest)
    picks = np.random.default_rng(seed).choice(cells, size=(count, 2))
    cols = blocked.shape[1]
    return [((int(a // cols), int(a % cols)), (int(b // cols), int(b % cols))) for a, b in picks]


def peers(blocked: np.ndarray, edges: tuple) -> dict[str, Planner]:
    """Each planner as `plan(start, goal) -> cells`, its set-up (graph building) done here, untimed."""
    weights = np.where(blocked, np.inf, 1.0).astype(np.float32)
    cache = GridCache()  # what the brain's pilot keeps: landmarks from the second query on
    pf_grid = Grid(matrix=(~blocked).astype(int).tolist())
    pf_finder = AStarFinder(diagonal_movement=DiagonalMovement.only_when_no_obstacle)
    cols = blocked.shape[1]
    graph = nx.DiGraph()
    graph.add_weighted_edges_from(zip(*(a.tolist() for a in edges), strict=True))

    def octile(a: int, b: int) -> float:
        dr, dc = abs(a // cols - b // cols), abs(a % cols - b % cols)
        return abs(dr - dc) + min(dr, dc) * SQRT2

    def pathfinding_plan(start: Cell, goal: Cell) -> list[Cell]:
        begin, end = pf_grid.node(start[1], start[0]), pf_grid.node(goal[1], goal[0])
        path, _ = pf_finder.find_path(begin, end, pf_grid)
        return [(node.y, node.x) for node in path]

    def networkx_plan(start: Cell, goal: Cell) -> list[Cell]:
        nodes = nx.astar_path(graph, start[0] * cols + start[1], goal[0] * cols + goal[1], octile)
        return [divmod(node, cols) for node in nodes]

    def pyastar2d_plan(start: Cell, goal: Cell) -> list[Cell]:
        path = pyastar2d.astar_path(weights, start, goal, allow_diagonal=True)
        return [tuple(cell) for cell in path.tolist()]

    return {
        "rdbot.nav.astar": lambda start, goal: astar(blocked, start, goal, cache),
        "pyastar2d (C++, cuts corners)": pyastar2d_plan,
        "python-pathfinding": pathfinding_plan,
        "networkx.astar_path": networkx_plan,
    }


def measure(name: str, plan: Planner, pairs: list, truth: list[float], blocked: np.ndarray) -> Row:
    """Times each query once, after two warm-up calls (printed): caches, and rdbot's landmarks."""
    warm = []
    for _ in range(2):
        began = time.perf_counter()
        plan(*pairs[0])
        warm.append((time.perf_counter() - began) * 1e3)
    print(f"  warm-up, untimed: {name}: 1st query on this grid {warm[0]:.1f} ms, 2nd {warm[1]:.1f} ms")
    times, legal, optimal = [], 0, 0
    for (start, goal), best in zip(pairs, truth, strict=True):
        began = time.perf_counter()
        path = plan(start, goal)
        times.append(time.perf_counter() - began)
        cost = path_cost(path, blocked) if path[0] == start and path[-1] == goal else None
        legal += cost is not None
        optimal += cost is not None and abs(cost - best) <= 1e-9
    return Row(name, float(np.median(times)), float(np.percentile(times, 95)), legal, optimal)


def bench_map(title: str, blocked: np.ndarray, count: int, seed: int) -> None:
    """Prints the table for one map."""
    edges = legal_edges(blocked)
    pairs = queries(blocked, edges, count, seed)
    source, target, cost = edges
    graph = coo_matrix((cost, (source, target)), shape=(blocked.size, blocked.size)).tocsr()
    cols = blocked.shape[1]
    truth = []
    for start, goal in pairs:
        distances = dijkstra(graph, indices=start[0] * cols + start[1])
        truth.append(float(distances[goal[0] * cols + goal[1]]))
    print(f"\n{title}: {blocked.shape[0]} x {blocked.shape[1]} cells, {blocked.mean():.0%} blocked, "
          f"{count} queries, mean optimal cost {np.mean(truth):.1f} cells")
    rows = [measure(name, plan, pairs, truth, blocked) for name, plan in peers(blocked, edges).items()]
    reference = rows[1].median_s
    print("| planner | median ms | p95 ms | median / pyastar2d | legal | optimal |")
    print("|---|---:|---:|---:|---:|---:|")
    for row in rows:
        print(f"| {row.name} | {row.median_s * 1e3:.3f} | {row.p95_s * 1e3:.3f} | "
              f"{row.median_s / reference:.2f} | {row.legal}/{count} | {row.optimal}/{count} |")
    ours = rows[0].median_s
    print(f"python-pathfinding / rdbot: {rows[2].median_s / ours:.0f}x, "
          f"networkx / rdbot: {rows[3].median_s / ours:.0f}x")
    paths = [astar(blocked, start, goal) for start, goal in pairs]
    merged = max(len(waypoints(path, blocked)) for path in paths)
    smoothed = max(len(waypoints(path, blocked, smooth=True)) for path in paths)
    print(f"most waypoints on one of these paths: {merged} merged, {smoothed} smoothed (MAX_PATH {MAX_PATH})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", type=int, default=50, help="queries per map (default 50)")
    parser.add_argument("--seed", type=int, default=7, help="seed of the random map and the queries")
    args = parser.parse_args()
    began = time.perf_counter()
    astar(np.zeros((2, 2), bool), (0, 0), (1, 1))
    print(f"first rdbot.nav.astar call in this process (numba load or compile): "
          f"{time.perf_counter() - began:.2f} s")
    bench_map("floor-f coarse grid", demo_site().grid().blocked, args.queries, args.seed)
    bench_map("random 25 % walls", random_map(args.seed), args.queries, args.seed)


if __name__ == "__main__":
    baseline.main_or_compare(main)
