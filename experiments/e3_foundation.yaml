ipu-experiment: 1
id: E3
title: Boxes of sizes 1..n, the largest the foundation
thesis: §5.2.1, Fig. 5.7
claim: Exactly n-1 actions, no exploration.
task: ../tasks/box_stacking.yaml
params: {setting: foundation}
grid: {boxes: [2, 3, 4, 5, 6]}
solvers: [pgi]
protocol: {policies: 10, episodes: 1000}
quick: {policies: 2, episodes: 200, grid: {boxes: [2, 4]}}
checks:
  - {metric: actions, linear: {param: boxes, offset: -1, relation: equals},
     says: exactly n-1 actions}
  - {metric: success, at_least: 1.0, says: every tower is built}
plots:
  - {file: e3_actions.png, x: boxes, y: actions, title: "E3: actions per trial"}
notes: >
  Up to 5 boxes every policy takes exactly n - 1 actions; at 6 boxes some of the ten
  policies try a placement that fails and retry it (6.24 actions on average, reward
  below the n - 1 policy's): PGI's local search at N = M = 15 misses the optimum
  there, the shortfall docs/planning.md measures on the basic problem.
