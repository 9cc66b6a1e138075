# A library the import cases take from (not a task: kept out of base/).
ipu-lib: 1
enums:
  color: [yellow, blue]
derived:
  "both(x: bool, y: bool)": x and y
