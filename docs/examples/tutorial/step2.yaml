# Tutorial step 2: an action and a goal. See docs/tutorial.md.
ipu: 1
task: tutorial_fruit
doc: >
  Sort the fruit on the table into two crates: ripe fruit into the market crate,
  unripe fruit into the ripening crate.

enums:
  kind: [apple, pear]
  place: [table, market, ripening]

types:
  fruit:
    doc: One piece of fruit.
    static:
      kind: {type: kind, doc: Apple or pear; the camera tells them apart.}
      ripe: {type: bool, doc: Ripe fruit goes to market. For now the robot sees it.}
    dynamic:
      at: {type: place, default: table, doc: Where the fruit is now.}

objects:
  apple: {type: fruit, count: 2, kind: apple, ripe: i == 0}
  pear: {type: fruit, count: 2, kind: pear, ripe: false}

actions:
  "put(f: fruit, p: place)":
    doc: Move fruit f to place p, a crate or back to the table.
    when: f.at != p
    do: [f.at = p]

goal: all(f.at == (market if f.ripe else ripening) for f in fruit)
reward: {goal: 100}
discount: 0.95
