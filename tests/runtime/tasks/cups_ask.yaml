# The cups task with a person to ask and a wish to keep: the robot points at the cup it
# believes hides the ball (wrong is a loss). Lifting a cup shows the ball with some
# error; the person knows where it is but is busy one time in five and wrong one time
# in ten; and the first cup is fragile, so the user would rather it were never lifted.
# A policy that keeps the wish must judge cup 1 from the other two and the answer.
# tests/runtime/test_honest_values.py plans it with PGI and cPGI.
ipu: 1
task: cups_ask
doc: A ball hides under one of three cups; the robot may lift cups (seeing the ball with some error) or ask.

params:
  accuracy: {type: float, default: 0.85, doc: Probability that a lifted cup is seen truly.}
  reliability: {type: float, default: 0.9, doc: Probability that an answer is right.}
  availability: {type: float, default: 0.8, doc: Probability that the person answers.}

types:
  cup:
    static:
      id: {type: int in 0..2, doc: Which cup.}
      fragile: {type: bool, doc: The user would rather this cup were not lifted.}
    dynamic:
      lifted: {type: bool, default: false, doc: The cup has been lifted.}
      pointed: {type: bool, default: false, doc: The robot pointed at this cup.}
  ball:
    hidden:
      under: {type: int in 0..2, doc: The cup the ball is under.}

objects:
  cup: {type: cup, count: 3, id: i, fragile: i == 0}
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
  "point(c: cup)":
    doc: Point at the cup that hides the ball; this ends the trial.
    do: [c.pointed = true]
  ask:
    oracle: ball.under
    reliability: reliability
    availability: availability
    cost: 0.5

goal: any(c.pointed and c.id == ball.under for c in cup)
risk: any(c.pointed and c.id != ball.under for c in cup)
reward: {goal: 10, risk: -10}
discount: 0.9
horizon: 6
questions: 1

constraints:
  - name: fragile_cup_stays_down
    for: all
    type: cup
    where: {fragile: true}
    require: not lifted
    scope: always
