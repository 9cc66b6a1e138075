ipu-prefs: 1
task: tiny_stack
constraints:
  - name: keep_low
    forall: box
    require: level < 2
