# Terminal constraints of thesis §5.4.3 (experiment E10): some boxes must end at given
# levels of the finished tower. This file fixes two of them: box 2 on level 1 and box 3
# on level 2. Boxes are chosen by their static id (1 is the foundation).
#
#   ipu plan tasks/box_stacking.yaml -p boxes=6 --prefs tasks/prefs/fixed_final_levels.yaml --solver cpgi
#
# E10 fixes the first 0..5 movable boxes: box j + 1 on level j for j = 1..k. Add or drop
# entries of the same shape, or write them all at once as
#   holds: all(b.level == b.id - 1 for b in box if 2 <= b.id <= k + 1)
# E11 (robot setting) fixes the blue box instead: where: {color: blue}, require: level == L.
# `scope: end` applies in terminal states only; a trial cut off by the horizon is a
# terminal state too, so an unfinished tower does not meet these constraints.

ipu-prefs: 1
task: box_stacking

constraints:
  # "All boxes with id 2 end on level 1": with a unique id, all and exists agree.
  - name: box_2_on_level_1
    for: all
    type: box
    where: {id: 2}
    require: level == 1
    scope: end
  # The thesis' second form (§4.2.4): "some box with id 3 ends on level 2".
  - name: box_3_on_level_2
    for: exists
    type: box
    where: {id: 3}
    require: level == 2
    scope: end
