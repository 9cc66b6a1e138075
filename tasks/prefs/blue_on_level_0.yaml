# Level 0 of the fixed-level experiment of thesis §5.5 (E11): the small blue box (length
# 1) is the foundation, so it stands on level 0 whatever the robot does and all three
# other boxes balance on it. The constraint always holds; planning with it is planning
# for reward alone, and the file lets `experiments/e11_robot.yaml` treat every level
# alike (one preference file per level).
#
#   ipu plan tasks/box_stacking.yaml -p setting=robot -p height_limit=1 -p questions=1 --prefs tasks/prefs/blue_on_level_0.yaml --solver cpgi

ipu-prefs: 1
task: box_stacking

params:
  # The robot box set of §5.5 with the small blue box as the foundation.
  setting: robot
  robot_base: small

constraints:
  - name: blue_on_level_0
    for: all
    type: box
    where: {color: blue}
    require: level == 0
    scope: end
