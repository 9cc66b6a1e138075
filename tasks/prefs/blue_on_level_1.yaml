# The fixed-level constraint of thesis §5.5 (robot experiment E11): the small blue box
# (length 1) must stand on level 1 of the finished tower. The large yellow box is the
# foundation (robot_base=large, the default), so 1 box(es) above the foundation stand
# below the blue one and 2 balance on it.
#
#   ipu plan tasks/box_stacking.yaml -p setting=robot -p height_limit=1 -p questions=1 --prefs tasks/prefs/blue_on_level_1.yaml --solver cpgi --length 15 --width 15 --particles 1000
#
# experiments/e11_robot.py runs E11 with this file (blue on level 1, 2 and 3 use
# blue_on_level_1.yaml, blue_on_level_2.yaml and blue_on_level_3.yaml; level 0 is
# -p robot_base=small without a preference file). `scope: end` applies in terminal
# states only; a trial cut off by the horizon is a terminal state too, so an
# unfinished tower does not meet this constraint.

ipu-prefs: 1
task: box_stacking

params:
  # The scene this preference is about: the robot box set of §5.5, yellow foundation.
  setting: robot
  robot_base: large

constraints:
  # The blue box is unique by colour, so all and exists agree.
  - name: blue_on_level_1
    for: all
    type: box
    where: {color: blue}
    require: level == 1
    scope: end
