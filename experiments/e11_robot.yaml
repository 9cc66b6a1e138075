ipu-experiment: 1
id: E11
title: The robot setting in the pymunk world
thesis: §5.5
claim: The success share per level of the blue box, in physics with a simulated truthful user, against the model's prediction.
task: ../tasks/box_stacking.yaml
params: {setting: robot, height_limit: 1, questions: 1}
needs: >
  trials in the pymunk world, which experiment files cannot describe yet; run
  experiments/e11_robot.py (docs/physics.md shows its results)
