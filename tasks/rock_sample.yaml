# RockSample[n,k] (Smith & Simmons, "Heuristic search value iteration for POMDPs", 2004)
# with the five standard layouts of the literature (figures in docs/benchmarks.md).
#
#   ipu check tasks/rock_sample.yaml                          RS(4,4)
#   ipu check tasks/rock_sample.yaml -p n=7 -p k=8            RS(7,8)
#   ipu check tasks/rock_sample.yaml -p illegal_penalty=0     RockSample.jl convention
#
# Approximate published values (discount 0.95): RS(4,4) 18.0, RS(5,5) 19.2, RS(5,7) 24.7,
# RS(7,8) 21.3, RS(11,11) 21.5; RS(15,15), beyond the offline solvers, about 15 for
# POMCP and 18.6 to 18.8 for DESPOT. Say which illegal_penalty a reported number used. The
# sensor is the standard instance's for each layout (half_efficiency below).

ipu: 1
task: rock_sample
doc: >
  A rover on an n×n grid knows where k rocks lie but not which are good. Sampling a good
  rock pays 10 and leaves it bad; sampling a bad rock costs 10. A long-range sensor
  checks one rock at a time and is the more reliable the closer the rover is. Driving
  off the east edge ends the episode with 10.

params:
  n:
    type: int
    default: 4
    range: 4..15
    doc: Side of the grid.
  k:
    type: int
    default: 4
    range: 4..15
    doc: Number of rocks. (n, k) must be a standard layout.
  illegal_penalty:
    type: float
    default: -100.0
    doc: >
      Reward for an illegal action: moving north, south or west off the grid (the rover
      stays put) or sampling where there is no rock. -100 is the APPL/DESPOT convention,
      0 that of RockSample.jl.
  rock_reward:
    type: float
    default: 10.0
    doc: Reward for sampling a good rock; sampling a bad rock gives minus this.
  exit_reward: {type: float, default: 10.0, doc: Reward for leaving the grid to the east.}
  half_efficiency:
    type: float
    default: 0.0
    doc: >
      Sensor half-efficiency distance d0: a check at distance d is right with
      probability (1 + 2^(-d/d0)) / 2, from 1 at the rock down to 1/2 far away. 0 (the
      default) takes the standard instance's: ln 2 for RockSample(4,4) (the original
      generator's efficiency e^(-d)), 20 for the larger layouts.
  discount: {type: float, default: 0.95, doc: Discount per action.}

requires:
  - check: >-
      n == 4 and k == 4 or n == 5 and k in (5, 7) or n == 7 and k == 8
      or n == 11 and k == 11 or n == 15 and k == 15
    message: >-
      (n, k) must be a standard layout: (4, 4), (5, 5), (5, 7), (7, 8), (11, 11) or
      (15, 15)
  - check: half_efficiency >= 0
    message: half_efficiency is a distance (0 for the standard instance's)

enums:
  dir: [north, east, south, west]

derived:
  # North is +y. The layouts are given as (x = column, y = row); which way "north"
  # points does not matter, as both north and south exist.
  "dx(d: dir)": 1 if d == east else -1 if d == west else 0
  "dy(d: dir)": 1 if d == north else -1 if d == south else 0
  # Moves that would leave the grid anywhere but east. Moving east from the last column
  # is the exit, so it is never blocked.
  "blocked(d: dir)": >-
    d == north and rover.y == n - 1
    or d == south and rover.y == 0
    or d == west and rover.x == 0
  "at(r: rock)": r.x == rover.x and r.y == rover.y
  on_rock: any(at(r) for r in rock)
  "distance(r: rock)": sqrt((r.x - rover.x) ** 2 + (r.y - rover.y) ** 2)
  # The half-efficiency distance of the standard instances: 2^(-d / ln 2) = e^(-d).
  sensor_d0: "half_efficiency if half_efficiency > 0 else log(2) if n == 4 else 20.0"
  "sensor_accuracy(r: rock)": (1 + 2 ** (-distance(r) / sensor_d0)) / 2

types:
  robot:
    doc: The rover. Its position is known at all times.
    dynamic:
      # x = n is the exit column east of the grid: reaching it is the goal.
      x: {type: int in 0..n, default: 0, doc: Column; n means the rover has left the grid.}
      y: {type: int in 0..n - 1, default: 0, doc: Row.}
  rock:
    doc: A rock at a known cell; whether it is worth sampling is hidden.
    static:
      x: {type: int in 0..n - 1, doc: Column.}
      y: {type: int in 0..n - 1, doc: Row.}
    dynamic:
      # Hidden and dynamic: a sampled rock turns bad. No prior is given, so it is
      # uniform: good with probability 0.5, independently per rock.
      good: {type: hidden bool, doc: The rock is worth sampling.}

objects:
  # Start on the west edge, in the middle row (0,2), (0,2), (0,2), (0,3), (0,5), (0,7).
  rover: {type: robot, x: 0, y: n // 2}
  # One group per standard layout, copied from pgi.md; `if:` keeps exactly one of them
  # (requires: above rules out the rest). A group's objects are numbered in the order of
  # pgi.md, so rs7_8_3 is rock 3 of RS(7,8) as in the papers' tables. The groups need
  # different names because names must be unique; x and y are the two columns of the
  # coordinate list, indexed by i (0-based position in the group).
  rs4_4:                      # (3,1) (2,1) (1,3) (1,0)
    if: n == 4 and k == 4
    type: rock
    count: 4
    x: "[3, 2, 1, 1][i]"
    y: "[1, 1, 3, 0][i]"
  rs5_5:                      # (2,4) (0,4) (3,3) (2,2) (4,1)
    if: n == 5 and k == 5
    type: rock
    count: 5
    x: "[2, 0, 3, 2, 4][i]"
    y: "[4, 4, 3, 2, 1][i]"
  rs5_7:                      # (1,0) (2,1) (1,2) (2,2) (4,2) (0,3) (3,4)
    if: n == 5 and k == 7
    type: rock
    count: 7
    x: "[1, 2, 1, 2, 4, 0, 3][i]"
    y: "[0, 1, 2, 2, 2, 3, 4][i]"
  rs7_8:                      # (2,0) (0,1) (3,1) (6,3) (2,4) (3,4) (5,5) (1,6)
    if: n == 7 and k == 8
    type: rock
    count: 8
    x: "[2, 0, 3, 6, 2, 3, 5, 1][i]"
    y: "[0, 1, 1, 3, 4, 4, 5, 6][i]"
  rs11_11:                    # (0,3) (0,7) (1,8) (2,4) (3,3) (3,8) (4,3) (5,8) (6,1) (9,3) (9,9)
    if: n == 11 and k == 11
    type: rock
    count: 11
    x: "[0, 0, 1, 2, 3, 3, 4, 5, 6, 9, 9][i]"
    y: "[3, 7, 8, 4, 3, 8, 3, 8, 1, 3, 9][i]"
  # The large instance of the online planners' papers (POMCP, DESPOT): 7,372,800
  # states, too many for any offline solver here. The rock positions are those of
  # the RockSample(15,15) layout in POMCP's rocksample code (Init_15_15), start (0,7).
  rs15_15:                    # (0,4) (0,11) (1,8) (2,4) (2,12) (3,9) (4,3) (5,14) (6,0)
    if: n == 15 and k == 15   # (6,8) (9,3) (10,2) (11,7) (12,12) (14,9)
    type: rock
    count: 15
    x: "[0, 0, 1, 2, 2, 3, 4, 5, 6, 6, 9, 10, 11, 12, 14][i]"
    y: "[4, 11, 8, 4, 12, 9, 3, 14, 0, 8, 3, 2, 7, 12, 9][i]"

actions:
  "move(d: dir)":
    doc: >
      Move one cell. Off the grid to the north, south or west the rover stays put and
      gets illegal_penalty; off the east edge it leaves the grid (the goal).
    do:
      - if: not blocked(d)
        then: ["rover.x = rover.x + dx(d)", "rover.y = rover.y + dy(d)"]
    # pre(): the reward is computed after the effects, when the rover may have moved
    # next to a wall.
    reward: illegal_penalty if pre(blocked(d)) else 0

  sample:
    doc: >
      Sample the rock under the rover: +rock_reward if it was good (it is bad now),
      -rock_reward if it was bad. Sampling where there is no rock gives illegal_penalty.
    do:
      - "every r in rock if at(r): r.good = false"
    reward: >-
      sum((rock_reward if pre(r.good) else -rock_reward) for r in rock if at(r))
      + (0 if on_rock else illegal_penalty)

  "check(r: rock)":
    doc: >
      Point the sensor at rock r. It reports whether the rock is good, right with a
      probability that falls from 1 (at the rock) towards 1/2 with distance.
    observe:
      reading: {value: r.good, accuracy: sensor_accuracy(r)}

# Moves and sampling observe nothing (the rover's position is known anyway): one
# uninformative symbol, like the "none" observation of the original model.
observe: {}

goal: rover.x == n
reward: {goal: exit_reward}
discount: discount

# Checked by `ipu test tasks/rock_sample.yaml` (pre(x): x before the last action).
properties:
  one_cell_at_a_time:
    doc: Every action moves the rover to a neighbouring cell at most.
    invariant: abs(rover.x - pre(rover.x)) + abs(rover.y - pre(rover.y)) <= 1
  rocks_stay_bad:
    doc: A bad rock never turns good (sampling only makes rocks bad).
    never: any(not pre(r.good) and r.good for r in rock)
  the_exit_is_reachable:
    doc: The rover can leave the grid to the east.
    reachable: rover.x == n
