# The colour constraint of thesis §5.4.2 (experiment E9): the box directly on the
# foundation is never yellow, at any time, not only in the finished tower.
#
#   ipu plan tasks/box_stacking.yaml -p boxes=6 --prefs tasks/prefs/no_yellow_on_level_1.yaml --solver cpgi
#
# E9 sweeps the number of yellow boxes with -p yellow_boxes=0..5 (a -p value wins over
# the one below). With 5 yellow boxes out of 5 movable ones the constraint cannot be
# met; constrained PGI then falls back to reward and still completes the tower.

ipu-prefs: 1
task: box_stacking

params:
  # The scene this preference is about: two of the movable boxes are yellow.
  yellow_boxes: 2

constraints:
  # The form a preferences dialog generates: all boxes selected by a static property
  # (colour yellow) must satisfy a relation on a dynamic one (level != 1).
  - name: no_yellow_on_level_1
    for: all
    type: box
    where: {color: yellow}
    require: level != 1
    scope: always
