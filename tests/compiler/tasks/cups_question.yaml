# A yes/no question about a condition: "is the ball under cup c?", not "where is the
# ball?". The person may be wrong (reliability) or not answer (availability).
ipu: 1
task: cups_question
doc: A ball under one of three cups; the robot may ask whether it is under a given cup.

params:
  reliability: {type: float, default: 1.0, doc: Probability that an answer is right.}
  availability: {type: float, default: 1.0, doc: Probability that the person answers.}
types:
  cup:
    static:
      id: {type: int in 0..2, doc: Which cup.}
    dynamic:
      pointed: {type: bool, default: false}
  ball:
    hidden:
      under: {type: int in 0..2, doc: The cup the ball is under.}
objects:
  cup: {type: cup, count: 3, id: i}
  ball: {type: ball}
actions:
  "ask_under(c: cup)":
    doc: Is the ball under this cup?
    oracle: ball.under == c.id
    reliability: reliability
    availability: availability
  "point(c: cup)":
    do: [c.pointed = true]
goal: any(c.pointed and c.id == ball.under for c in cup)
risk: any(c.pointed and c.id != ball.under for c in cup)
reward: {goal: 10, risk: -10}
discount: 0.9
horizon: 4
questions: 2
