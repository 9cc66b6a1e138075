# Tutorial step 3: a hidden property and an observation that reveals it.
# See docs/tutorial.md.
ipu: 1
task: tutorial_fruit
doc: >
  Sort the fruit on the table into two crates: ripe fruit into the market crate,
  unripe fruit into the ripening crate. The robot cannot see whether a fruit is
  ripe; looking closely tells it, but not always correctly.

enums:
  kind: [apple, pear]
  place: [table, market, ripening]

types:
  fruit:
    doc: One piece of fruit.
    static:
      kind: {type: kind, doc: Apple or pear; the camera tells them apart.}
    hidden:
      ripe: {type: bool, doc: Ripe fruit goes to market. The robot cannot see it.}
    dynamic:
      at: {type: place, default: table, doc: Where the fruit is now.}

objects:
  # No value for ripe: each apple is ripe with probability 1/2 (uniform prior).
  apple: {type: fruit, count: 2, kind: apple}
  # Pears are bought hard: an explicit prior.
  pear: {type: fruit, count: 2, kind: pear, ripe: {true: 0.25, false: 0.75}}

actions:
  "put(f: fruit, p: place)":
    doc: Move fruit f to place p, a crate or back to the table.
    when: f.at != p
    do: [f.at = p]

  "look(f: fruit)":
    doc: Look closely at fruit f. The colour says whether it is ripe, right 8 times in 10.
    when: f.at == table
    observe:
      looks_ripe: {value: f.ripe, accuracy: 0.8}

goal: all(f.at == (market if f.ripe else ripening) for f in fruit)
reward: {goal: 100}
discount: 0.95
