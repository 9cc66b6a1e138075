# A named distribution drawn in two places: an agent that falls into the pit or reaches
# the exit of a small maze starts again in one of its free cells, the same restart
# written once under distributions:. The cells are numbered; xs/ys look them up.
ipu: 1
task: maze_restart
doc: An agent walks a 3x2 grid; the pit and the exit send it back to a random free cell.

params:
  pit_cell: {type: int, default: 4, doc: The cell of the pit.}

derived:
  xs: "[0, 1, 2, 0, 1, 2]"
  ys: "[0, 0, 0, 1, 1, 1]"

distributions:
  restart: {0: 0.25, 1: 0.25, 2: 0.25, 3: 0.25}

types:
  agent:
    dynamic:
      cell: {type: hidden int in 0..5, prior: {0: 0.25, 1: 0.25, 2: 0.25, 3: 0.25}, doc: Where it is.}
      exits: {type: int in 0..3, default: 0, doc: How often it got out.}

objects:
  me: {type: agent}

actions:
  east:
    do:
      - if: me.cell == 5
        then: ["me.exits = min(me.exits + 1, 3)", "me.cell ~ restart"]
        else:
          - if: xs[me.cell] < 2
            then: [me.cell = me.cell + 1]
  north:
    do:
      - if: me.cell + 3 == pit_cell
        then: ["me.cell ~ restart"]
        else:
          - if: ys[me.cell] == 0
            then: [me.cell = me.cell + 3]
    observe:
      wall: ys[me.cell] == 1

goal: me.exits >= 1
discount: 0.95
horizon: 8
