ipu-experiment: 1
id: E1
title: The basic problem
thesis: §5.1.1, Fig. 5.2-5.3
claim: >
  PGI converges in fewer than 15 iterations; with 6 boxes planning takes about 200 s,
  about 30 s per iteration, in 2-9 iterations.
task: ../tasks/box_stacking.yaml
params: {setting: basic}
grid: {boxes: [2, 3, 4, 5, 6]}
solvers: [pgi]
protocol: {policies: 10, episodes: 1000}
quick: {policies: 2, episodes: 200, grid: {boxes: [2, 4]}}
exact: true
checks:
  - {metric: iterations, at_most: 15, says: converges in fewer than 15 iterations}
  - {metric: plan_s, at_most: 200, where: {boxes: [6]}, says: 6 boxes plan in about 200 s}
  - {metric: actions, increasing: true, says: more boxes take more actions}
plots:
  - {file: e1_actions.png, x: boxes, y: actions, title: "E1: actions per trial"}
  - {file: e1_value.png, x: boxes, y: value, exact: true, title: "E1: value, PGI and the exact optimum"}
notes: >
  Planning time here is on a 2-core machine with the compiled kernels; the thesis'
  figure is its own implementation's. ipu stops after 5 iterations in a row that gain
  less than 1e-6 and counts them, so a count of k means the last gain came at about
  k - 5 (at 6 boxes about 13, under the thesis' 15); at most 30 iterations run. The exact optimum is the same model's, found by
  the exact solver over the belief tree.
