# A tour of the task language: one small task that uses every construct of
# docs/language.md, so that each example there is checked. It is a real (if toy)
# task: a robot packs parcels into bins; what is inside a parcel is hidden, who it
# belongs to only the user knows.
#
#   ipu check docs/examples/language_tour.yaml
#   ipu check docs/examples/language_tour.yaml -p parcels=4 -p mode=careful

ipu: 1
task: language_tour
doc: >
  Pack every parcel into a bin. A parcel with glass inside breaks when a heavy one is
  put on it; the robot can weigh parcels, shake them (noisy) or ask the user.

params:
  parcels:
    type: int
    default: 3
    range: 1..5
    doc: Number of parcels besides the sample parcel.
  bins: {type: int, default: 2, range: 1..3, doc: Number of bins.}
  shake_accuracy: {type: float, default: 0.75, range: 0.5..1, doc: Shaking tells glass from metal this often.}
  mode:
    type: enum
    values: [quick, careful]
    default: quick
    doc: careful makes every move cost more.
  questions: {type: int, default: 1, range: 0..3}
  max_actions: {type: int, default: 10, range: 1..40}
  discount: 0.95                                   # a literal: the type (float) is inferred

requires:
  - check: 0 < discount <= 1
    message: discount must be in (0, 1]
  - check: bins <= parcels + 1
    message: more bins than parcels makes no sense

enums:
  color: [red, green, blue]
  content: [glass, metal]

derived:
  # Names with parameters are written as a head with typed parameters.
  "load(k: int)": count(p for p in parcel if p.bin == k)
  "mass_in(k: int)": sum(p.weight for p in parcel if p.bin == k)
  fullest: argmax(load(k) for k in 0..bins - 1)
  lightest_packed: min(p.weight for p in parcel if p.bin >= 0, default=0.0)
  packed: count(p for p in parcel if p.bin >= 0)
  all_packed: all(p.bin >= 0 for p in parcel)
  "heavy(p: parcel)": p.weight >= 2.0
  "fits(p: parcel, k: int)": load(k) < 3 and not (p.fragile and mass_in(k) > 4.0)
  "over(k: int)": any(p.content == glass and heavy(q) for p in parcel for q in parcel if p.bin == k and q.bin == k and p != q)
  move_cost: 2 if mode == careful else 1
  same_color_pairs: count(p for p in parcel for q in parcel if p != q and p.color == q.color)
  scaled: round(sqrt(abs(-16)) + exp(0) + log(1)) + floor(2.5) + ceil(0.2) + int(1.9)
  odd: 7 // 2 + 7 % 3 - 2 ** 2
  tidy: 0 <= packed <= parcels + 1 and (packed == 0 implies not all_packed)
  first_color: color.red if parcels > 2 else green
  late: t >= max_actions - 2

types:
  parcel:
    doc: A parcel; its colour and weight are on the label.
    static:
      id: {type: int in 1..6, doc: Label number.}
      weight: {type: float, default: 1.0, doc: Kilograms (static constants may be floats).}
      color: color
      size: int in 1..3
      fragile: {type: bool, default: false}
      shape: [box, tube]                            # an inline enum
      handle: enum(none, strap)                     # the same, written as a type
    hidden:
      content:
        type: content
        prior: {glass: 0.3, metal: 0.7}             # a prior on the type
        doc: What is inside; static, learnable by shaking or asking.
      spot: {type: int in 0..size - 1, doc: Where in the parcel the weight sits.}
    unobservable:
      owner: {type: "enum(ann, bob)", doc: Only the user knows.}
    dynamic:
      bin: {type: int in -1..bins - 1, default: -1, doc: -1 is the table.}
      broken: bool = false                          # type = default, the short form
      tilt: {type: hidden int in 0..2, default: 0, doc: Hidden and dynamic.}

objects:
  # One object, every hidden value given: content known, spot with an explicit prior.
  sample: {type: parcel, id: 1, weight: 2.5, color: red, size: 2, shape: box, handle: strap, content: metal, spot: {0: 0.5, 1: 0.5}}
  # A generated group: parcel_1 .. parcel_N; i counts from 0.
  parcel:
    type: parcel
    count: parcels
    id: i + 2
    weight: "[1.0, 3.0, 0.5, 2.0, 1.5][i]"
    color: red if i % 3 == 0 else green if i % 3 == 1 else blue
    size: 1 + i % 3
    fragile: i == 0
    shape: tube if i == 1 else box
    handle: none
  # Dropped unless its condition holds.
  extra: {type: parcel, if: parcels >= 4, id: 6, color: blue, size: 1, shape: box, handle: none, content: uniform}

actions:
  "pack(p: parcel, k: int in 0..bins - 1)":
    doc: Put parcel p from the table into bin k.
    when: p.bin == -1 and fits(p, k)
    do:
      - p.bin = k
      - every: q in parcel if q.bin == k and q != p and q.content == glass and heavy(p)
        do: [q.broken = true]
      - if: p.size == 3
        then: [p.tilt = 2]
        else: ["p.tilt = 1 if p.shape == tube else 0"]
      - one of:
          - {p: 0.1, do: ["p.tilt ~ uniform"]}
          - {p: 0.9, do: []}
    cost: move_cost
    observe:
      broke: count(q for q in parcel if q.broken and not pre(q.broken))
  "unpack(p: parcel)":
    when: p.bin >= 0
    do:
      - p.bin = -1
      - "p.tilt ~ {0: 0.8, 1: 0.2}"
    cost: move_cost
  "shake(p: parcel)":
    when: p.bin == -1 and not p.fragile
    observe:
      rattle: {value: p.content, accuracy: shake_accuracy}
  weigh:
    observe:
      heavy_left: count(p for p in parcel if p.bin == -1 and heavy(p))
  wait:
    observe:
      noise: {distribution: {0: 0.5, 1: 0.5}}
  "ask_content(p: parcel)":
    when: p.bin == -1
    oracle: p.content
    reliability: 0.9
    availability: 0.8
  "ask_owner(p: parcel)":
    oracle: p.owner

settle:
  max_rounds: 2
  rules:
    # After packing, an overloaded bin tips: the first (lowest-numbered) such bin
    # empties onto the table.
    - name: tip_over
      after: [pack]
      for: k in 0..bins - 1
      when: load(k) > 2 and mass_in(k) > 5.0
      do:
        - "every q in parcel if q.bin == k: q.bin = -1"
      then: stop
    - name: settle_tilt
      unless: all(p.tilt < 2 for p in parcel if p.bin >= 0)
      do:
        - "every p in parcel if p.bin >= 0 and p.tilt == 2: p.tilt = 1"

observe:
  packed_now: packed

goal: all_packed
risk:
  - any(p.broken for p in parcel)
  - any(over(k) for k in 0..bins - 1)
reward: {goal: 100, risk: -20, step: "-0.5 if late else 0"}
discount: discount
horizon: max_actions
questions: questions

constraints:
  - name: red_parcels_in_bin_0
    holds: all(p.bin in (-1, 0) for p in parcel if p.color == red)
    scope: always
  - name: some_green_packed_early
    for: exists
    type: parcel
    where: {color: green}
    require: bin >= 0
    scope: t in 3..max_actions
  - name: tubes_end_in_last_bin
    for: all
    type: parcel
    where: {shape: tube, fragile: false}
    require: bin == bins - 1
    scope: end
