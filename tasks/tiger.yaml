# The Tiger problem (Kaelbling, Littman & Cassandra 1998), exactly as in the classic
# tiger.pomdp file (published figures: docs/benchmarks.md). With the defaults the optimal value
# from the uniform start is about 19.4 (SARSOP/HSVI). There is no goal and no horizon:
# the problem runs forever and only the discount makes its value finite, so PGI plans
# a periodic policy graph for it. `-p horizon=H` ends each trial after H actions
# instead, which the exact solver needs:
#
#   ipu plan tasks/tiger.yaml -p horizon=3 --solver exact -o tiger3.json

ipu: 1
task: tiger
doc: >
  A tiger hides behind one of two doors, the treasure behind the other. Listening costs
  1 and tells, with probability 0.85, behind which door the tiger growls. Opening the
  tiger's door costs 100, the other door pays 10. After either door is opened the game
  starts again with the tiger placed at random.

params:
  listen_accuracy:
    type: float
    default: 0.85
    doc: Probability that listening names the tiger's door; otherwise it names the other.
  listen_cost: {type: float, default: 1.0, doc: Cost of one listen.}
  tiger_penalty: {type: float, default: 100.0, doc: Cost of opening the tiger's door.}
  treasure: {type: float, default: 10.0, doc: Reward for opening the other door.}
  discount: {type: float, default: 0.95, doc: Discount per action.}
  horizon:
    type: int
    default: 0
    range: 0..1000
    doc: Most actions of one trial; 0 (the classic problem) for none.

requires:
  - check: 0 <= listen_accuracy <= 1
    message: listen_accuracy is a probability

enums:
  side: [left, right]

types:
  animal:
    doc: The tiger. Its door is hidden, and it changes whenever a door is opened.
    dynamic:
      # Hidden *and* dynamic: the thesis assumes dynamic properties are observable, but
      # here the tiger moves after a door opens and nobody sees where.
      door:
        type: hidden side
        doc: The door the tiger is behind; uniform at the start (no value given below).

objects:
  tiger: {type: animal}

actions:
  listen:
    doc: Listen at the doors. Costs listen_cost; the tiger does not move.
    cost: listen_cost
    observe:
      heard: {value: tiger.door, accuracy: listen_accuracy}

  "open(d: side)":
    doc: >
      Open door d: -tiger_penalty if the tiger is behind it, +treasure otherwise. Then
      the tiger is placed uniformly again (the problem resets; it is not terminal).
    do:
      - tiger.door ~ uniform
    # The reward is computed after the effects, so it must look at the tiger's door
    # before the reset.
    reward: -tiger_penalty if pre(tiger.door) == d else treasure
    # As in tiger.pomdp: after opening, both growls are equally likely, so the
    # observation carries no information. Same channel and symbols as listening (not a
    # separate "nothing" symbol), which keeps the alphabet at two symbols like the
    # classic file and makes .pomdp exports comparable.
    observe:
      heard: {distribution: {left: 0.5, right: 0.5}}

discount: discount
horizon: horizon

# Checked by `ipu test tasks/tiger.yaml` (pre(x): x before the last action).
properties:
  listening_keeps_the_tiger:
    doc: Listening never moves the tiger; only opening a door does.
    after: listen
    holds: tiger.door == pre(tiger.door)
  time_stays_within_the_horizon:
    doc: The clock never passes the horizon, when one is set.
    never: horizon > 0 and t > horizon
  the_tiger_can_be_behind_either_door:
    doc: Both doors are possible (the prior is not degenerate).
    reachable: tiger.door == right
