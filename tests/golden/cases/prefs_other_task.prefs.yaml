ipu-prefs: 1
task: box_stacking
params: {questions: 2}
