# A user who sells pears: pears bruise easily, so the robot must never squeeze one
# (it may look at them or ask instead), and the user will answer two questions.
# The last step of docs/tutorial.md.
#
#   ipu check tasks/tutorial_fruit.yaml --prefs tasks/prefs/tutorial_fruit.yaml
#
# Parameters set here are defaults for this user; -p on the command line still wins.

ipu-prefs: 1
task: tutorial_fruit

params:
  questions: 2

constraints:
  # The form a preferences dialog generates (thesis §3.3.2): every fruit selected by
  # a static property (kind pear) satisfies a relation on a dynamic one, at all times.
  - name: never_squeeze_pears
    for: all
    type: fruit
    where: {kind: pear}
    require: squeezed == false
    scope: always
