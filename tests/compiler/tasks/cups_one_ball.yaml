# Exactly one of three cups hides the ball: a joint prior, written as independent
# priors per cup conditioned on a start condition. Without `start:` every combination
# of the three hidden bools would be possible, none and all three included.
ipu: 1
task: cups_one_ball
doc: A ball hides under exactly one of three cups; the robot lifts cups, then points.

params:
  cups: {type: int, default: 3, range: 2..6, doc: Number of cups.}

types:
  cup:
    static:
      id: {type: int in 0..5, doc: Which cup.}
    hidden:
      has_ball: {type: bool, doc: The ball is under this cup.}
    dynamic:
      lifted: {type: bool, default: false, doc: The cup has been lifted.}
      pointed: {type: bool, default: false, doc: The robot pointed at this cup.}

objects:
  cup: {type: cup, count: cups, id: i}

start: count(c.has_ball for c in cup) == 1

actions:
  "lift(c: cup)":
    when: not c.lifted
    do: [c.lifted = true]
    observe:
      seen: c.has_ball
  "point(c: cup)":
    doc: Point at the cup that hides the ball; this ends the trial.
    do: [c.pointed = true]

goal: any(c.pointed and c.has_ball for c in cup)
risk: any(c.pointed and not c.has_ball for c in cup)
reward: {goal: 10, risk: -10}
discount: 0.9
horizon: 4

properties:
  one_ball:
    invariant: count(c.has_ball for c in cup) == 1
    doc: The start condition holds in every reachable state (has_ball never changes).
