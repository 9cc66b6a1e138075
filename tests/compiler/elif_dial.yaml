# if / elif / else in effects: the first branch whose condition holds runs.
ipu: 1
task: dial
types:
  dial:
    dynamic:
      value: {type: int in 0..4, default: 0}
      mode: {type: int in 0..3, default: 0}
objects:
  d: {type: dial}
actions:
  turn:
    do:
      - if: d.value == 0
        then: [d.mode = 1]
        elif:
          - {if: d.value == 1, then: [d.mode = 2]}
          - {if: d.value == 2, then: [d.mode = 3]}
        else: [d.mode = 0]
      - d.value = (d.value + 1) % 5
goal: d.value == 4
reward: {goal: 1}
discount: 0.9
horizon: 6
properties:
  mode_follows_value:
    doc: After a turn from value v, the mode is v + 1 for v < 3 and 0 after.
    invariant: "t == 0 or d.mode == (pre(d.value) + 1 if pre(d.value) < 3 else 0)"
