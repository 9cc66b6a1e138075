ipu-prefs: 1
task: tiny_stack
constraints:
  - name: null
    holds: all(b.level < 2 for b in box)
