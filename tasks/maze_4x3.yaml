# The 4x3 maze of Russell & Norvig and Parr & Russell (1995), the classic POMDP
# benchmark "4x3.95": a robot in a 4 x 3 grid with a wall at (1, 1) does not know
# where it is. Moves succeed with probability 0.8 and slip to either side with 0.1
# each; bumping into the wall or the edge leaves it where it was. After every move it
# senses only whether there is a wall (or the edge) on its left and on its right,
# and whether it is at an exit. Entering the exit at (3, 2) pays +1, the one at
# (3, 1) costs 1, and every action costs 0.04; the next action from an exit puts the
# robot back at random into one of the 9 other free cells. No goal, no horizon:
# discount 0.95.
#
#   ipu plan tasks/maze_4x3.yaml --solver auto -o maze.json    # HSVI, with both bounds
#
# Cells are numbered c = x + 4 y (x the column 0..3, y the row 0..2 from the bottom):
#
#   y = 2:   8   9  10  11(+1)
#   y = 1:   4  [5]  6   7(-1)       [5] is the wall
#   y = 0:   0   1   2   3

ipu: 1
task: maze_4x3
doc: >
  A robot somewhere in a 4 x 3 maze, unsure where: it moves north, south, east or west
  (slipping sideways one time in five), feels walls on its left and right, and earns +1
  at one exit and -1 at the other, after which it starts again somewhere at random.

params:
  success: {type: float, default: 0.8, range: 0..1, doc: Probability that a move goes where it was meant to.}
  exit_reward: {type: float, default: 1.0, doc: "Reward for entering the good exit, cell 11."}
  pit_cost: {type: float, default: 1.0, doc: "Cost of entering the bad exit, cell 7."}
  step_cost: {type: float, default: 0.04, doc: Cost of every action (Russell & Norvig's living cost).}
  discount: {type: float, default: 0.95, doc: Discount per action.}

requires:
  - check: 0 < discount < 1
    message: the maze has no end, so only a discount below 1 makes its value finite

derived:
  # Where a move leads from each cell (the wall and the edges stop it).
  north_of: "[4, 1, 6, 7, 8, 5, 10, 11, 8, 9, 10, 11]"
  south_of: "[0, 1, 2, 3, 0, 5, 2, 3, 4, 9, 6, 7]"
  east_of: "[1, 2, 3, 3, 4, 5, 7, 7, 9, 10, 11, 11]"
  west_of: "[0, 0, 1, 2, 4, 5, 6, 6, 8, 8, 9, 10]"
  # What the robot senses in each cell: a wall (or the edge) on its left, on its
  # right, on both sides or neither, or an exit.
  sense_of: "[left, neither, neither, right, both, neither, left, bad, left, neither, neither, good]"
  slip: (1 - success) / 2

distributions:
  # The 9 free cells that are not exits, uniformly: the start, and every restart.
  free_cell: {0: 1/9, 1: 1/9, 2: 1/9, 3: 1/9, 4: 1/9, 6: 1/9, 8: 1/9, 9: 1/9, 10: 1/9}

enums:
  sense: [left, right, neither, both, good, bad]

types:
  robot:
    dynamic:
      cell:
        type: hidden int in 0..11
        prior: {0: 1/9, 1: 1/9, 2: 1/9, 3: 1/9, 4: 1/9, 6: 1/9, 8: 1/9, 9: 1/9, 10: 1/9}
        doc: Where the robot is (never the wall, 5).

objects:
  me: {type: robot}

actions:
  north:
    doc: Move north (slipping east or west one time in ten each).
    do:
      - if: me.cell == 7 or me.cell == 11
        then: ["me.cell ~ free_cell"]
        else:
          - one of:
              - {p: success, do: ["me.cell = north_of[me.cell]"]}
              - {p: slip, do: ["me.cell = east_of[me.cell]"]}
              - {p: slip, do: ["me.cell = west_of[me.cell]"]}
    # after the move: the only way to be at an exit now is to have entered it (an
    # action from an exit restarts in a free cell)
    reward: exit_reward if me.cell == 11 else (-pit_cost if me.cell == 7 else 0)
    cost: step_cost
    observe:
      felt: sense_of[me.cell]
  south:
    doc: Move south (slipping east or west one time in ten each).
    do:
      - if: me.cell == 7 or me.cell == 11
        then: ["me.cell ~ free_cell"]
        else:
          - one of:
              - {p: success, do: ["me.cell = south_of[me.cell]"]}
              - {p: slip, do: ["me.cell = east_of[me.cell]"]}
              - {p: slip, do: ["me.cell = west_of[me.cell]"]}
    reward: exit_reward if me.cell == 11 else (-pit_cost if me.cell == 7 else 0)
    cost: step_cost
    observe:
      felt: sense_of[me.cell]
  east:
    doc: Move east (slipping north or south one time in ten each).
    do:
      - if: me.cell == 7 or me.cell == 11
        then: ["me.cell ~ free_cell"]
        else:
          - one of:
              - {p: success, do: ["me.cell = east_of[me.cell]"]}
              - {p: slip, do: ["me.cell = north_of[me.cell]"]}
              - {p: slip, do: ["me.cell = south_of[me.cell]"]}
    reward: exit_reward if me.cell == 11 else (-pit_cost if me.cell == 7 else 0)
    cost: step_cost
    observe:
      felt: sense_of[me.cell]
  west:
    doc: Move west (slipping north or south one time in ten each).
    do:
      - if: me.cell == 7 or me.cell == 11
        then: ["me.cell ~ free_cell"]
        else:
          - one of:
              - {p: success, do: ["me.cell = west_of[me.cell]"]}
              - {p: slip, do: ["me.cell = north_of[me.cell]"]}
              - {p: slip, do: ["me.cell = south_of[me.cell]"]}
    reward: exit_reward if me.cell == 11 else (-pit_cost if me.cell == 7 else 0)
    cost: step_cost
    observe:
      felt: sense_of[me.cell]

discount: discount

# Checked by `ipu test tasks/maze_4x3.yaml` (pre(x): x before the last action).
properties:
  never_in_the_wall:
    doc: The robot is never inside the wall.
    invariant: me.cell != 5
  exits_restart:
    doc: An action from an exit always puts the robot into a free cell that is no exit.
    never: (pre(me.cell) == 7 or pre(me.cell) == 11) and (me.cell == 7 or me.cell == 11)
