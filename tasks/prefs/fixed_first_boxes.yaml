# Terminal constraints of thesis §5.4.3 (experiment E10) for any number of boxes: the
# first -p fixed_boxes=K movable boxes must end on given levels, box j + 1 on level j
# for j = 1..K (box 1 is the foundation). K = 0 asks nothing.
#
#   ipu plan tasks/box_stacking.yaml -p boxes=6 -p fixed_boxes=2 --prefs tasks/prefs/fixed_first_boxes.yaml --solver cpgi
#
# tasks/prefs/fixed_final_levels.yaml writes K = 2 out as two constraints of the thesis'
# form; this file says the same for every K with one formula.

ipu-prefs: 1
task: box_stacking

params:
  # One fixed box unless -p says otherwise (with none the constraint would be empty).
  fixed_boxes: 1

constraints:
  - name: first_boxes_on_their_levels
    holds: all(b.level == b.id - 1 for b in box if 2 <= b.id <= fixed_boxes + 1)
    scope: end
