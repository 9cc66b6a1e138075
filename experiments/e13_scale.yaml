ipu-experiment: 1
id: E13
title: Scale, the basic problem up to 12 boxes
thesis: beyond the thesis
claim: >
  Planning time and value of PGI as the basic problem grows, against the exact optimum
  where the exact solver finishes (up to 10 boxes here: 88 s and 672,000 beliefs modulo
  swaps of the identical boxes at 9, about 10 minutes and 2.7 million at 10).
task: ../tasks/box_stacking.yaml
params: {setting: basic}
grid: {boxes: [2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]}
solvers: [pgi]
protocol: {policies: 3, episodes: 1000}
quick: {policies: 1, episodes: 200, grid: {boxes: [2, 4]}}
exact: {boxes: [2, 3, 4, 5, 6, 7, 8, 9, 10]}
checks:
  - {metric: plan_s, increasing: true, says: planning time grows with the boxes}
plots:
  - {file: e13_time.png, x: boxes, y: plan_s, log_y: true, title: "E13: planning time"}
  - {file: e13_value.png, x: boxes, y: value, exact: true, title: "E13: value, PGI and the exact optimum"}
