# The start of the classic 4x3 maze: the agent is anywhere but the wall at (1, 1) and
# the two exits at (3, 1) and (3, 2), uniformly over the 9 cells left: a joint start
# distribution over x and y, written as uniform priors conditioned on a start condition.
ipu: 1
task: grid_start
doc: An agent somewhere in a 4x3 grid, not in the wall and not at an exit.

types:
  agent:
    hidden:
      x: {type: int in 0..3, doc: Column.}
      y: {type: int in 0..2, doc: Row.}
    dynamic:
      done: {type: bool, default: false, doc: The agent has said where it is.}

objects:
  me: {type: agent}

start:
  - not (me.x == 1 and me.y == 1)
  - not (me.x == 3 and me.y >= 1)

actions:
  "guess(c: int in 0..3)":
    doc: Say which column the agent is in.
    do: [me.done = true]
    reward: 1 if c == me.x else 0

goal: me.done
discount: 1
horizon: 1
