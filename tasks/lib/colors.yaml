# Colours that tasks and their preference files share, so that "no yellow box on level 1"
# and "no red book on the top shelf" speak of the same yellow and red.
ipu-lib: 1
doc: Colours of the objects in the household tasks.

enums:
  color: [yellow, blue, red, green]
