"""Where people can walk on a floor, and their way to a place: a distance field per destination, cached.

    grid = WalkGrid(floor, body_radius_m=0.22, grid_m=0.2)
    x, y = grid.place(k)                       # the centre of free cell k (0 <= k < grid.places)
    grid.route((x, y), from_x, from_y)         # the corners of a way there, [] if none

The walk grid keeps a person's body off walls and obstacles: a cell is free when its centre has
`body_radius_m` and three quarters of a cell of clearance. A destination's field
(`kernels.routes.distance_field`) is computed the first time someone heads there and kept for
everyone after; a route is then a walk down it, its corners where the straight line of sight
ends (`kernels.routes.route`). No search per walk: people are not robots.
"""

from __future__ import annotations

import numpy as np

from rdbot.sim.floor import Floor
from rdbot.sim.kernels import geometry, routes


class WalkGrid:
    """A floor's free cells for people, and the fields to their destinations (cached per destination)."""

    def __init__(self, floor: Floor, body_radius_m: float, grid_m: float) -> None:
        self.grid_m = grid_m
        rows = int(floor.height_m // grid_m)
        cols = int(floor.width_m // grid_m)
        ys, xs = np.mgrid[0:rows, 0:cols]
        room = geometry.clearances(
            floor.scene, ((xs.ravel() + 0.5) * grid_m).astype(np.float64),
            ((ys.ravel() + 0.5) * grid_m).astype(np.float64),
        ).reshape(rows, cols)
        self.blocked = room < body_radius_m + grid_m * 0.75
        self._free = np.argwhere(~self.blocked)
        self._fields: dict[tuple[int, int], np.ndarray] = {}

    @property
    def places(self) -> int:
        """How many free cells there are."""
        return len(self._free)

    def place(self, index: int) -> tuple[float, float]:
        """The centre (m) of free cell `index`."""
        row, col = self._free[index]
        return (col + 0.5) * self.grid_m, (row + 0.5) * self.grid_m

    def _cell(self, x: float, y: float) -> tuple[int, int]:
        rows, cols = self.blocked.shape
        return min(rows - 1, max(0, int(y // self.grid_m))), min(cols - 1, max(0, int(x // self.grid_m)))

    def route(self, goal: tuple[float, float], x: float, y: float) -> list[tuple[float, float]]:
        """The corners (m) of a way from (x, y) to `goal`'s cell centre, the goal last; [] if out of reach."""
        cell = self._cell(*goal)
        field = self._fields.get(cell)
        if field is None:
            field = self._fields[cell] = routes.distance_field(self.blocked, *cell)
        return [(float(cx), float(cy)) for cx, cy in routes.route(field, self.blocked, self.grid_m, x, y)]
