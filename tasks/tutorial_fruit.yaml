# Sorting fruit with a hidden ripeness into two crates: the task built step by step
# in docs/tutorial.md (this is step 6, docs/examples/tutorial/step6.yaml).
#
#   ipu check tasks/tutorial_fruit.yaml
#   ipu check tasks/tutorial_fruit.yaml -p questions=0 -p bruise_probability=0.5
#   ipu check tasks/tutorial_fruit.yaml --prefs tasks/prefs/tutorial_fruit.yaml

ipu: 1
task: tutorial_fruit
doc: >
  Sort the fruit on the table into two crates: ripe fruit into the market crate,
  unripe fruit into the ripening crate. The robot cannot see whether a fruit is
  ripe. Looking is safe but unreliable; squeezing is certain, but may bruise a
  ripe fruit, and a bruised fruit ends the trial without reward. The robot may
  also ask the user, who knows ripe fruit when they see it.

params:
  look_accuracy:
    type: float
    default: 0.8
    range: 0.5..1
    doc: Probability that looking tells ripeness right.
  bruise_probability:
    type: float
    default: 0.3
    range: 0..1
    doc: Probability that squeezing a ripe fruit bruises it.
  max_actions:
    type: int
    default: 12
    range: 1..30
    doc: Actions before the trial is cut off.
  questions:
    type: int
    default: 1
    range: 0..4
    doc: Questions the user is willing to answer in one trial.
  answer_reliability:
    type: float
    default: 0.95
    range: 0..1
    doc: Probability that the user's answer is right.
  discount: {type: float, default: 0.95, doc: Discount per action.}

requires:
  - check: 0 < discount <= 1
    message: discount must be in (0, 1]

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
      bruised: {type: bool, default: false, doc: Squeezed too hard (a risk state).}
      squeezed:
        type: bool
        default: false
        doc: The robot has squeezed this fruit. User preferences can forbid it.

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
    doc: Look closely at fruit f; right with probability look_accuracy.
    when: f.at == table
    observe:
      looks_ripe: {value: f.ripe, accuracy: look_accuracy}

  "squeeze(f: fruit)":
    doc: >
      Squeeze fruit f: a ripe fruit feels soft, an unripe one hard, always. A ripe
      fruit is bruised with probability bruise_probability. Squeezing twice tells
      nothing new, so each fruit is squeezed at most once.
    when: f.at == table and not f.squeezed
    do:
      - f.squeezed = true
      - if: f.ripe
        then:
          - one of:
              - {p: bruise_probability, do: [f.bruised = true]}
              - {p: 1 - bruise_probability, do: []}
    observe:
      soft: f.ripe

  "ask(f: fruit)":
    doc: Ask the user whether fruit f is ripe. Uses one question of the budget.
    when: f.at == table
    oracle: f.ripe
    reliability: answer_reliability

goal: all(f.at == (market if f.ripe else ripening) for f in fruit)
risk: any(f.bruised for f in fruit)
reward: {goal: 100}
discount: discount
horizon: max_actions
questions: questions

# Checked by `ipu test tasks/tutorial_fruit.yaml` (pre(x): x before the last action).
properties:
  bruises_last:
    doc: A bruised fruit stays bruised.
    never: any(pre(f.bruised) and not f.bruised for f in fruit)
  only_squeezed_fruit_bruises:
    doc: A fruit can be bruised only by squeezing it.
    invariant: all(f.squeezed or not f.bruised for f in fruit)
  the_goal_is_reachable:
    doc: Every fruit can reach the right place.
    reachable: all(f.at == (market if f.ripe else ripening) for f in fruit)
