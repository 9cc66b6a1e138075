# A goal that reads a hidden property: the trial ends when the cup hiding the ball is
# lifted, and what the robot sees when it lifts a cup is not always true. Particles that
# put the ball under a lifted cup reach the goal although the real trial goes on; the
# executor must drop them (tests/runtime/test_physical.py).
ipu: 1
task: cups
doc: A ball hides under one of three cups; lifting a cup shows, with some error, whether the ball is there.

params:
  accuracy: {type: float, default: 0.8, doc: Probability that a lifted cup is seen truly.}

types:
  cup:
    static:
      id: {type: int in 0..2, doc: Which cup.}
    dynamic:
      lifted: {type: bool, default: false, doc: The cup has been lifted.}
  ball:
    hidden:
      under: {type: int in 0..2, doc: The cup the ball is under.}

objects:
  cup: {type: cup, count: 3, id: i}
  ball: {type: ball}

actions:
  "lift(c: cup)":
    when: not c.lifted
    do: [c.lifted = true]
    observe:
      seen: {value: c.id == ball.under, accuracy: accuracy}
  "put_back(c: cup)":
    when: c.lifted
    do: [c.lifted = false]

goal: any(c.lifted and c.id == ball.under for c in cup)
reward: {goal: 10}
discount: 0.9
horizon: 8
