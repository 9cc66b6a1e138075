# A task whose only action is not legal at the start: planning must say so.
ipu: 1
task: stuck
doc: A lamp that can be switched on only when it has power, and it starts without.

types:
  lamp:
    dynamic:
      powered: {type: bool, default: false, doc: Whether the lamp is plugged in.}
      on: {type: bool, default: false, doc: Whether the lamp is lit.}

objects:
  lamp: {type: lamp}

actions:
  switch_on:
    when: lamp.powered
    do: [lamp.on = true]

goal: lamp.on
reward: {goal: 1}
discount: 0.9
