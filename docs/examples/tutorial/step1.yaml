# Tutorial step 1: types and objects. See docs/tutorial.md.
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
    dynamic:
      at: {type: place, default: table, doc: Where the fruit is now.}

objects:
  apple: {type: fruit, count: 2, kind: apple}
  pear: {type: fruit, count: 2, kind: pear}
