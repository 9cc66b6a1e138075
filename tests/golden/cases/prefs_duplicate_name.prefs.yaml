ipu-prefs: 1
task: tiny_stack
constraints:
  - name: keep_low
    holds: all(b.level < 2 for b in box)
  - name: keep_low
    holds: all(b.level < 3 for b in box)
