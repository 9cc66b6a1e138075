# Shelving books of unknown height: the book example of the thesis (§3.1.1, §3.1.4,
# §3.4.1) made into a task of the same kind as box stacking. Small enough to solve
# exactly: 4 books, 3 shelves, 16 hidden size configurations.
#
#   ipu check tasks/bookshelf.yaml
#   ipu plan  tasks/bookshelf.yaml --solver exact
#   ipu plan  tasks/bookshelf.yaml -p questions=0
#
# Exact optimal values (reward only, the constraint ignored; horizon 12, discount 0.9),
# for regression tests of solvers:
#   defaults (damage 0.5, 1 question, reliability 0.9)  value 51.43  success 0.795
#   -p questions=0                                      value 46.91  success 0.664
#   -p damage_probability=0                             value 63.56  success 0.938
# (0.938 = 15/16: only the all-tall configuration cannot be shelved.)
#
# Why information matters here: the two high shelves hold only 3 books, so at least one
# book must go on the low middle shelf, and only a short book fits there. The robot can
# try (a tall book does not go in, and may be damaged when pushed), or ask. The user
# constraint (red books never on the top shelf) leaves the top shelf to a blue book.
# If all four books are tall (probability tall_prior^4, 1/16 by default), no arrangement
# exists and the trial runs to the horizon: such unlucky configurations are part of the
# model, not an error in it.

ipu: 1
task: bookshelf
doc: >
  Put four books on a three-shelf bookcase. The middle shelf is low: tall books do not
  fit, and trying tells the robot so, at the risk of damaging the book. The robot cannot
  see a book's height; it may ask the user, who may be wrong or not answer. Red books
  must never stand on the top shelf. The reward is 100 when every book is on a shelf.

params:
  tall_prior:
    type: float
    default: 0.5
    doc: Prior probability that a book is tall, the same for every book.
  damage_probability:
    type: float
    default: 0.5
    doc: Probability that pushing a tall book into the low shelf damages it (the trial fails).
  answer_reliability:
    type: float
    default: 0.9
    doc: Probability that the user's answer about a book's height is right.
  answer_availability:
    type: float
    default: 1.0
    doc: Probability that the user answers a question at all.
  questions:
    type: int
    default: 1
    range: 0..4
    doc: Questions the user is willing to answer in one trial.
  max_actions:
    type: int
    default: 12
    range: 1..50
    doc: Actions (questions included) before the trial is cut off.
  discount: {type: float, default: 0.9, doc: Discount per action.}

requires:
  - check: 0 <= tall_prior <= 1 and 0 <= damage_probability <= 1
    message: tall_prior and damage_probability are probabilities
  - check: 0 <= answer_reliability <= 1 and 0 <= answer_availability <= 1
    message: answer_reliability and answer_availability are probabilities

imports:
  - {from: lib/colors.yaml, take: [color]}

enums:
  size: [short, tall]

derived:
  "used(s: shelf)": count(b for b in book if b.on == s.level)
  # A short book fits every shelf, a tall one only a shelf of height tall.
  "fits(b: book, s: shelf)": b.size == short or s.height == tall

types:
  shelf:
    doc: One shelf of the bookcase. Everything about it is visible.
    static:
      level: {type: int in 0..2, doc: 0 is the bottom shelf and 2 the top one.}
      height: {type: size, doc: The tallest book size that fits.}
      slots: {type: int in 1..4, doc: How many books the shelf holds.}
  book:
    doc: A book; its colour is visible, its height is not.
    static:
      color: {type: color, doc: Colour of the cover; the user's constraint uses it.}
    hidden:
      size:
        type: size
        prior: {short: 1 - tall_prior, tall: tall_prior}
        doc: Height class; static, so what the robot learns (by trying or asking) stays true.
    dynamic:
      on:
        type: int in -1..2
        default: -1
        doc: Level of the shelf the book stands on, -1 = still on the table.
      damaged:
        type: bool
        default: false
        doc: Bent by being forced into a shelf too low for it (a risk state).

objects:
  bottom: {type: shelf, level: 0, height: tall, slots: 2}
  middle: {type: shelf, level: 1, height: short, slots: 2}
  top: {type: shelf, level: 2, height: tall, slots: 1}
  atlas: {type: book, color: red}
  cookbook: {type: book, color: red}
  novel: {type: book, color: blue}
  diary: {type: book, color: blue}

actions:
  "put(b: book, s: shelf)":
    doc: >
      Put book b from the table onto shelf s, if s has a free slot. A book that is too
      tall does not go in: it stays on the table, and with probability
      damage_probability it is damaged while the robot pushes.
    when: b.on == -1 and used(s) < s.slots
    do:
      - if: fits(b, s)
        then: [b.on = s.level]
        else:
          - one of:
              - {p: damage_probability, do: [b.damaged = true]}
              - {p: 1 - damage_probability, do: []}
    # The robot sees whether the book went in: trying the low shelf reveals the height.
    observe:
      fitted: b.on >= 0

  "take(b: book)":
    doc: Take book b off its shelf and put it back on the table, to free the slot.
    when: b.on >= 0
    do: [b.on = -1]

  "ask(b: book)":
    doc: >
      Ask the user whether book b is short or tall. Uses one question; the answer is right
      with probability answer_reliability, and the user answers at all with probability
      answer_availability.
    oracle: b.size
    reliability: answer_reliability
    availability: answer_availability

goal: all(b.on >= 0 for b in book)
risk: any(b.damaged for b in book)
reward: {goal: 100}
discount: discount
horizon: max_actions
questions: questions

# Checked by `ipu test tasks/bookshelf.yaml` (pre(x): x before the last action).
properties:
  shelves_never_overfill:
    doc: No shelf holds more books than it has slots.
    invariant: all(count(b for b in book if b.on == s.level) <= s.slots for s in shelf)
  a_shelved_book_has_a_shelf:
    doc: A book is on the table (-1) or on a shelf that exists.
    invariant: all(b.on == -1 or any(s.level == b.on for s in shelf) for b in book)
  the_goal_is_reachable:
    doc: Every book can be shelved.
    reachable: all(b.on >= 0 for b in book)

constraints:
  # The user's wish, in the form a preferences dialog generates (thesis §3.3.2):
  # every red book, at every time step, stands anywhere but on level 2 (the top shelf).
  - name: no_red_on_top
    for: all
    type: book
    where: {color: red}
    require: on != 2
    scope: always
