# A small task with every kind of randomness the exact solver enumerates: a noisy
# look, a user who may not answer and may answer wrongly, and a carry that may slip.
# tests/runtime/test_exact_stochastic.py checks the exact solver on it against a
# search over every action-observation history of its flat model.
ipu: 1
task: melon
doc: >
  One melon, ripe or not. Ripe melons go to market, the others to compost; the wrong
  crate is a loss. Looking costs a little and is often wrong; the user answers one
  question when they have time, and is sometimes wrong; carrying may slip, which
  leaves the melon on the table.

params:
  look_accuracy: {type: float, default: 0.75, doc: Probability that a look is right.}
  answer_reliability: {type: float, default: 0.9, doc: Probability that an answer is right.}
  answer_availability: {type: float, default: 0.7, doc: Probability that the user answers.}
  slip_probability: {type: float, default: 0.2, doc: Probability that carrying slips.}
  max_actions: {type: int, default: 4, range: 0..8, doc: Most actions of a trial; 0 for none.}

enums:
  place: [table, market, compost]

types:
  melon:
    hidden:
      ripe: {type: bool, prior: {true: 0.6, false: 0.4}, doc: Whether it is ripe.}
    dynamic:
      at: {type: place, default: table, doc: Where the melon is.}

objects:
  melon: {type: melon}

actions:
  look:
    cost: 1
    observe:
      looks_ripe: {value: melon.ripe, accuracy: look_accuracy}
  ask:
    oracle: melon.ripe
    reliability: answer_reliability
    availability: answer_availability
    cost: 0.5
  "carry(p: place)":
    when: melon.at == table and p != table
    do:
      - one of:
          - {p: slip_probability, do: []}
          - {p: 1 - slip_probability, do: [melon.at = p]}
    observe:
      on_table: melon.at == table

goal: melon.at == (market if melon.ripe else compost)
risk: melon.at == (compost if melon.ripe else market)
reward: {goal: 10, risk: -20}
discount: 0.9
horizon: max_actions
questions: 1
