# A careful user (thesis §4.2.2, §4.2.3, §5.3): boxes may fall only from level 1, the
# user will answer up to five questions about coins, and yellow boxes, being fragile,
# must always stay below level 2 (the example constraint of thesis §4.2.4). This is the
# E7 setting with questions; E6 is the same with -p questions=0.
#
#   ipu plan tasks/box_stacking.yaml -p boxes=5 --prefs tasks/prefs/careful_user.yaml
#
# Parameters set here are defaults for this user; -p on the command line still wins.

ipu-prefs: 1
task: box_stacking

params:
  # A box falling from level 2 or higher breaks, and the trial ends without reward.
  height_limit: 1
  # The user answers at most five questions per trial; the planner asks only when a
  # question is worth the time step it costs.
  questions: 5

constraints:
  # Vacuous unless some boxes are yellow (-p yellow_boxes=N).
  - name: yellow_boxes_stay_low
    for: all
    type: box
    where: {color: yellow}
    require: level < 2
    scope: always
