# The constraint of thesis §5.4.1 (experiment E8): the tower is finished when the trial
# ends, that is within the task's max_actions actions (a trial cut off by the horizon
# ends with boxes still in storage). Constrained PGI puts keeping it first.
#
#   ipu plan tasks/box_stacking.yaml -p boxes=6 -p max_actions=10 --prefs tasks/prefs/finish_in_time.yaml --solver cpgi

ipu-prefs: 1
task: box_stacking

constraints:
  - name: finished_in_time
    holds: all(b.level >= 0 for b in box)
    scope: end
