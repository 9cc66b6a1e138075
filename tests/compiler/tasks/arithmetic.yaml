# Integer and float semantics every back end must share: floor division and modulo of
# negative numbers, rounding, powers, aggregates with filters and defaults, faults
# (division by zero, values outside their domain, list indices) and noisy channels.
ipu: 1
task: arithmetic
doc: Expressions whose value depends on getting Python's rules exactly right.

params:
  scale: {type: float, default: 2.5}
  words: {type: int, default: 3}

enums:
  mood: [calm, odd, wild]

derived:
  "q(k: int)": c.x // k if k != 0 else 0
  "r(k: int)": c.x % k if k != 0 else 0
  nearest: argmin(abs(c.x - 4 * k) for k in -4..4)
  widest: argmax(abs(c.y * k) for k in -2..2)
  lowest: min(c.x * k for k in -3..3)
  fallback: max(k for k in 0..5 if k > c.y + 10, default=-1)
  "ratio(a: int, b: int)": a / b
  spread: sum(q(k) + r(k) for k in -3..3)

types:
  cell:
    dynamic:
      x: {type: int in -20..20, default: 0}
      y: {type: int in -6..6, default: 1}
      flag: {type: bool, default: false}
      mood: {type: mood, default: calm}
  coin:
    hidden:
      side: {type: int in 0..2, prior: {0: 0.2, 1: 0.3, 2: 0.5}}
    dynamic:
      seen: {type: int in 0..3, default: 0}

objects:
  c: {type: cell}
  coin: {type: coin, count: 2}

actions:
  shuffle:
    do: ["c.x ~ uniform", "c.y ~ uniform", "c.flag ~ uniform", "c.mood ~ uniform"]
    reward: >-
      q(c.y) * 1000 + r(c.y) + round(c.x / 3) * 0.5 + floor(c.x / 4) + ceil(c.x / 4) * 0.25
      + int(c.x / 3) * 0.125 + abs(c.x) * 0.01 + min(c.x, c.y) + max(c.x, c.y, 3)
      + (2 ** c.y if c.y >= 0 else 0) + (-c.x) % 7 + (-c.x) // 7 + c.x / scale
      + (1 if c.x in (1, 2, 3) else 0) + (1 if c.x not in -2..2 else 0)
      + (1 if c.flag implies c.x > 0 else 0) + (1 if -5 < c.x <= c.y * 3 < 9 else 0)
  roots:
    when: c.x >= 0
    reward: sqrt(c.x) + log(c.x + 1) + exp(c.y) + c.x ** 0.5 + 1.5 ** c.y + ratio(c.x, 7)
  stats:
    reward: nearest + widest * 10 + lowest * 100 + fallback + spread * 0.001
  divide:
    reward: c.x // c.y
  index:
    reward: "[10, 20, 30, 40][c.y]"
  triple:
    do: [c.x = c.x * 3]
  gamble:
    do:
      - one of:
          - {p: 0.3, do: [c.x = 1]}
          - {p: 0.7, do: ["c.y ~ {1: 0.25, 2: 0.75}"]}
      - every: b in coin if b.side >= c.y
        do: [b.seen = b.seen + 1 if b.seen < 3 else 0]
    observe:
      sign: {value: c.x > 0, accuracy: 0.8}
      maybe: {distribution: {1: 0.2, 2: 0.3, 3: 0.5}}
      mood: c.mood
  "peek(b: coin)":
    oracle: b.side
    reliability: 0.7
    availability: 0.9
  "nudge(d: int in -2..2, up: bool)":
    when: d != 0 or up
    do:
      - if: up
        then: ["c.y = max(min(c.y + d, 6), -6)"]
        else: ["c.x = max(min(c.x - d, 20), -20)"]

settle:
  max_rounds: 2
  rules:
    - name: wrap
      for: k in -1..1
      when: c.x == 20 + k
      do: [c.x = -20]
    - name: calm_down
      after: [shuffle, gamble]
      when: c.mood == wild and c.y > 4
      do: [c.mood = calm]
      then: stop

observe:
  sign: c.x > 0
  small: min(max(c.x // 5, -4), 4)

goal: c.x == 19 and c.y == -6
risk: c.x == -19 and c.flag
reward: {goal: 50, risk: -50, step: -0.5}
discount: 0.95
horizon: 40
questions: words

constraints:
  - name: moderate
    holds: abs(c.x) < 15
    scope: t in 2..5
  - name: tidy
    holds: not c.flag
    scope: end
  - name: calm_coins
    holds: all(b.seen <= 2 for b in coin)
