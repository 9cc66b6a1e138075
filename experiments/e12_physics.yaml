ipu-experiment: 1
id: E12
title: Model against physics
thesis: beyond the thesis
claim: How often the discrete stability rule predicts what pymunk does, with coin-only mass and with a shell mass.
task: ../tasks/box_stacking.yaml
needs: >
  trials in the pymunk world, which experiment files cannot describe yet; run
  experiments/e12_model_vs_physics.py (docs/physics.md shows its results)
