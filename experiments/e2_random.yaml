ipu-experiment: 1
id: E2
title: PGI against the random useful-action policy
thesis: §5.1.2, Fig. 5.4-5.5
claim: >
  PGI needs 1.5 actions with 2 boxes and grows linearly, at most 2(n-1); the random
  policy grows exponentially, 1941 actions for 6 boxes.
task: ../tasks/box_stacking.yaml
params: {setting: basic, max_actions: 100}
grid: {boxes: [2, 3, 4, 5, 6]}
solvers: [pgi, random]
protocol: {policies: 10, episodes: 1000}
quick: {policies: 2, episodes: 200, grid: {boxes: [2, 4]}}
checks:
  - {metric: actions, solver: pgi, linear: {param: boxes, scale: 2, offset: -2, relation: at_most},
     says: "PGI takes at most 2(n-1) actions"}
  - {metric: actions, below_solver: random, solver: pgi, says: PGI needs fewer actions than random}
  - {metric: actions, solver: random, increasing: true, says: random needs ever more actions}
plots:
  - {file: e2_actions.png, x: boxes, y: actions, log_y: true, title: "E2: actions per trial, PGI and random"}
notes: >
  The random policy runs until the tower is built (the thesis let it run on); here
  each trial is cut off after max_actions = 100 actions, so its means are lower bounds
  where it hits the cut-off.
