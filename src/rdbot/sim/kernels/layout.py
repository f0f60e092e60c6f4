"""The layouts of every array the simulator's compiled kernels share with Python, named in one place.

numba reads these module-level integers as compile-time constants, so `state[X]` costs what
`state[0]` does. Shapes and tuples passed to the kernels:

- `scene`, a tuple (field, cell, discs, boxes): the floor's wall field (metres from each cell
  centre to the nearest wall cell, a blocked border one cell wide; row r, column c centred at
  ((c - 0.5) · cell, (r - 0.5) · cell)), its cell (m), and the obstacles not on the map, discs
  (n, DISC_COLUMNS) and boxes (m, BOX_COLUMNS). `Floor.scene` builds it once.
- `raster`, a tuple (walls, mpp): the fine bool wall raster and its metres per pixel (rays only).
- `walkers` (n, WALKER_COLUMNS): each person's disc, then their motion. Every kernel that takes
  `people` reads only the disc columns, so the walkers array is passed as it is.
- the body `state` (STATE_SIZE,): the robot's pose, wheels, gyro and battery, and its figures.
- `draws` (cells, DRAWS): each cell of the noise grid's standard-normal draws (`kernels.glide`).
- `manner` (MANNER_SIZE,): how the crowd foresees the robot (`kernels.foresight`).
- `echo` (ECHO_SIZE,): the rangers' figures (`kernels.rangers`).
"""

from __future__ import annotations

# Kinds of the nearest thing (`geometry.nearest`) and of a contact.
WALL, OBSTACLE, PERSON = 0, 1, 2

# A disc: obstacle discs and the walkers' first columns.
DISC_X, DISC_Y, DISC_R = 0, 1, 2
DISC_COLUMNS = 3

# A box (a trolley): centre, half its length along theta, half its width, theta.
BOX_X, BOX_Y, BOX_HALF_LENGTH, BOX_HALF_WIDTH, BOX_THETA = 0, 1, 2, 3, 4
BOX_COLUMNS = 5

# A walker: its disc (DISC_X, DISC_Y, DISC_R), then its motion.
VX, VY = 3, 4  # velocity, m/s
WANT_X, WANT_Y = 5, 6  # the velocity the walker wants, m/s
KEEP_OFF = 7  # the least distance kept to the robot's centre, m
ROOM = 8  # a lower bound on the walker's clearance to walls and obstacles, m (-inf: not known yet)
WALKER_COLUMNS = 9

# The body state. Its pose and motion:
X, Y, THETA = 0, 1, 2
LEFT_MPS, RIGHT_MPS = 3, 4  # the wheels' speeds over the floor before slip
SLIP_L, SLIP_R = 5, 6  # fractional slip of each wheel (an Ornstein-Uhlenbeck process)
DISTANCE = 7  # the true path length, m
MIN_GAP = 8  # the smallest gap seen between the body and anything, m
TOUCHING = 9  # 1.0 during a contact episode
# What the motor drivers are told (set by `robot.Wheels`):
LEFT_TARGET, RIGHT_TARGET = 10, 11  # the speeds the drive asks for, m/s, gains included
LEFT_TAU, RIGHT_TAU = 12, 13  # each wheel's motor lag now (the braking lag while its brake is on), s
# Gyro and battery:
BIAS = 14  # the gyro's zero-rate offset, °/s
ENERGY = 15  # the battery's charge, Wh
WATTS = 16  # the power drawn now, net of the charger, W
# Figures that never change:
WHEELBASE, RADIUS, RELEASE = 17, 18, 19  # m; RELEASE: the gap that ends a contact episode
GYRO_NOISE, LSB_PER_DPS, CAPACITY = 20, 21, 22
STEP = 23  # the people's step (the noise grid's cell, `glide.SAMPLE_S`), s
CELL = 24  # the floor's distance-field cell, m
ACCEL = 25  # the walkers' bounded acceleration, m/s²
SLIP_TIME, SLIP_STD = 26, 27  # the slip's time constant, s, and its standard deviation
BIAS_RATE = 28  # the gyro bias's random walk, °/s per √s
# The noise grid (`kernels.glide`):
GRID_NEXT = 29  # when the noise grid's current cell ends (and the people step), s
GRID_NOISE = 30  # the gyro's bias and white noise in the current cell, °/s
STATE_SIZE = 31

# Columns of the noise grid's draws (one row a cell): the body's stream, then the gyro's.
SLIP_L_DRAW, SLIP_R_DRAW, BIAS_DRAW, GYRO_DRAW = 0, 1, 2, 3
DRAWS = 4

# What `body.track` and `glide.glide` say of contact, besides the kind of one that begins.
NO_CONTACT = -1  # the body is free
HELD = -2  # it still touches what it touched before (no new contact episode)

# The crowd's manner of foreseeing the robot.
M_ACCEL = 0  # the people's bounded acceleration, m/s²
M_REACH = 1  # how far ahead they foresee, s
M_TOUCH = 2  # the distance between a person's centre and the robot's when they touch, m
M_PERSONAL = 3  # the least gap they keep to the robot's body, m
M_ROOM = 4  # the least clearance to walls and obstacles a way out keeps, m
MANNER_SIZE = 5

# The rangers' figures.
E_RIM = 0  # the rangers' distance from the robot's centre, m
E_MAX_M = 1  # the farthest echo, m
E_DROPOUT = 2  # chance one reading gets no echo
E_NOISE_CM = 3  # noise of a reading, cm, plus
E_NOISE_FRACTION = 4  # this share of the distance
E_MIN_CM, E_MAX_CM = 5, 6  # the nearest reading and the one that means no echo, whole cm
ECHO_SIZE = 7

# A person's mind (`scenery.people.Crowd`'s `minds`, one row a person; `kernels.minds`).
MIND_ACTIVITY = 0  # what they are doing: one of the A_ codes below
MIND_UNTIL = 1  # when a wait, pause or block ends, s
MIND_SPEED = 2  # their own pace, m/s
MIND_LEG, MIND_LEGS = 3, 4  # the corner of their way they head for now (its row in `routes`), how many
MIND_LAST_X, MIND_LAST_Y = 5, 6  # where they were when they last made headway
MIND_STUCK_SINCE = 7  # since when they have made no headway, s
MIND_ENCOUNTER = 8  # this encounter with the robot: 1 yield, 0 block, -1 none yet
MIND_SCRIPTED = 9  # 1.0: a scripted route (stand at its end), 0.0: a wanderer
MIND_COLUMNS = 10
A_WAITING, A_WALKING, A_PAUSED, A_BLOCKING, A_STANDING = 0, 1, 2, 3, 4
