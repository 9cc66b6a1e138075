# Parcels of unknown weight: light ones go on the shelf, heavy ones on the floor. A
# heavy parcel on the shelf falls off (a loss). The robot can weigh a parcel on the
# table, but the scale is sometimes wrong; and a heavy parcel slips from the gripper
# more often than a light one, so a slip is itself a hint that the parcel is heavy.
#
#   ipu plan tasks/parcel_sorting.yaml -o parcels.json
#   ipu plan tasks/parcel_sorting.yaml --solver exact     # the optimum, for comparison
ipu: 1
task: parcel_sorting
doc: >
  Sort parcels of hidden weight: light ones onto the shelf, heavy ones onto the floor.
  Weighing is noisy; carrying may slip, and slips more often with a heavy parcel.

params:
  parcels: {type: int, default: 2, range: 1..4, doc: Number of parcels.}
  heavy_share: {type: float, default: 0.5, doc: Prior probability that a parcel is heavy.}
  scale_accuracy: {type: float, default: 0.8, doc: Probability that the scale reads a parcel's weight class right.}
  light_slip: {type: float, default: 0.05, doc: Probability that carrying a light parcel slips.}
  heavy_slip: {type: float, default: 0.3, doc: Probability that carrying a heavy parcel slips.}
  max_actions: {type: int, default: 6, range: 0..20, doc: Most actions of a trial; 0 for none.}

enums:
  weight: [light, heavy]
  place: [table, shelf, floor]

types:
  parcel:
    static:
      id: {type: int in 0..parcels - 1, doc: Which parcel.}
    hidden:
      weight: {type: weight, doc: The parcel's weight class.}
    dynamic:
      at: {type: place, default: table, doc: Where the parcel is.}

objects:
  parcel:
    type: parcel
    count: parcels
    id: i
    weight: {light: 1 - heavy_share, heavy: heavy_share}

derived:
  "right_place(p: parcel)": shelf if p.weight == light else floor
  "slip(p: parcel)": heavy_slip if p.weight == heavy else light_slip

actions:
  "weigh(p: parcel)":
    doc: Put the parcel on the scale; the reading is right with probability scale_accuracy.
    when: p.at == table
    cost: 1
    observe:
      reads_heavy: {value: p.weight == heavy, accuracy: scale_accuracy}
  "carry(p: parcel, to: place)":
    doc: Carry the parcel to the shelf or the floor (or back); it may slip and stay put.
    when: to != table and p.at != to
    cost: 1
    do:
      - one of:
          - {p: slip(p), do: []}
          - {p: 1 - slip(p), do: [p.at = to]}
    observe:
      slipped: p.at != to

goal: all(p.at == right_place(p) for p in parcel)
risk: any(p.at == shelf and p.weight == heavy for p in parcel)
reward: {goal: 20, risk: -20}
discount: 0.95
horizon: max_actions

# Checked by `ipu test tasks/parcel_sorting.yaml`.
properties:
  the_goal_is_reachable:
    doc: Every parcel can be brought to its place.
    reachable: all(p.at == right_place(p) for p in parcel)
  weighing_is_noisy:
    doc: The scale can read the same parcel either way.
    stochastic: weigh
