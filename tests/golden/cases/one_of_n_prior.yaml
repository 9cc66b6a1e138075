# Hidden bools with a 1/n prior each, meant as "exactly one cup", without a start condition.
ipu: 1
task: trap
types:
  cup:
    static:
      id: {type: int in 0..2}
    hidden:
      has_ball: {type: bool, prior: {true: 1/3, false: 2/3}, doc: The ball is under this cup.}
    dynamic:
      pointed: {type: bool, default: false}
objects:
  cup: {type: cup, count: 3, id: i}
actions:
  "point(c: cup)":
    do: [c.pointed = true]
goal: any(c.pointed and c.has_ball for c in cup)
horizon: 2
