"""What stands and walks on the floor besides the robot: obstacles not on the map, and people.

- `obstacles`: `Disc` (a bin, a drip stand) and `Box` (a trolley), and the arrays the kernels see.
- `routes`: `WalkGrid`, where people fit on a floor, and their ways to places (a distance field
  per destination, cached), not the robot's planner.
- `people`: `Crowd`, `Pedestrian`, `CrowdParams`, `PersonView`, `Activity`.
- `cells`: `CellList`, who of the people is near a point (what the robot's sensors can meet).

The simulator has no doors that open and close: a site's doorways are gaps in its wall raster.
"""
