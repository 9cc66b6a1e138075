ipu-experiment: 1
id: E5
title: Coins known in advance
thesis: §5.2.3, Fig. 5.11
claim: >
  Fewer actions and far fewer iterations as more coins are known; no difference
  between 0 and 1 known (box 1 is the foundation).
task: ../tasks/box_stacking.yaml
params: {setting: basic, boxes: 5}
grid: {known_coins: [0, 1, 2, 3, 4, 5]}
solvers: [pgi]
protocol: {policies: 10, episodes: 1000}
quick: {policies: 2, episodes: 200, grid: {known_coins: [0, 3]}}
checks:
  - {metric: actions, increasing: false, says: fewer actions as more are known}
  - {metric: iterations, increasing: false, says: fewer iterations as more are known}
plots:
  - {file: e5_actions.png, x: known_coins, y: actions, title: "E5: actions per trial"}
  - {file: e5_iterations.png, x: known_coins, y: iterations, title: "E5: iterations"}
