"""The simulator's compiled fast paths (numba), fenced off from the value types around them.

`layout` names every slot and column of the arrays these kernels share with Python; the rest of
`rdbot.sim` (Floor, World, Wheels, Sonars, Crowd...) keeps its frozen parameters and objects and
hands the kernels a few named arrays and tuples. `geometry`: distances and rays; `walkers`: the
people's step; `body`: the whole per-step physics; `rangers`: the ultrasonic readings;
`foresight`: a pedestrian's way round the robot; `minds`: the crowd's routine thinking;
`routes`: people's distance fields to places and their ways down them; `edt`: the exact
distance transform.

Editing these: numba's on-disk cache notices a change to a function's own file only, so after
editing one kernel module, delete `src/rdbot/sim/kernels/__pycache__/*.nb?` (docs/simulator.md).
"""
