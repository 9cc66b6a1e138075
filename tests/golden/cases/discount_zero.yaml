# A discount of 0.
ipu: 1
task: tiny_tiger

params:
  accuracy: {type: float, default: 0.85}

enums:
  side: [left, right]

types:
  animal:
    dynamic:
      door: {type: hidden side}

objects:
  tiger: {type: animal}

actions:
  listen:
    cost: 1
    observe:
      heard: {value: tiger.door, accuracy: accuracy}
  "open(d: side)":
    do: [tiger.door ~ uniform]
    reward: -100 if pre(tiger.door) == d else 10
    observe:
      heard: {distribution: {left: 0.5, right: 0.5}}

discount: 0
