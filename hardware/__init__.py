"""ipu.hardware: the physical side of box stacking, simulated.

Rectangular bodies with a hidden point mass (the coin) that shifts their centre of gravity,
a tower on a fixed foundation, a storage area where fallen bodies are put back by hand, and
an arm that picks, puts and stores them (`Arm`, implemented on a deterministic pymunk world
by `SimArm`), plus pictures of it all (`draw`, `save`). Metres, kilograms, seconds.

It knows bodies, poses, a tower, storage and an arm, never tasks or POMDPs: it imports
nothing of ipu's other packages, only the standard library, numpy, pymunk and Pillow.
"""

from .arm import Arm, ArmResult, SimArm
from .bodies import BodyDrawing, BodySpec, Placement, Pose, Settled, WorldSettings
from .box_world import BoxWorld
from .errors import ArmError, Collision, NotFound, NotHeld, NotMovable, Unreachable
from .pictures import draw, save

__all__ = ["BodySpec", "Placement", "WorldSettings", "Pose", "BoxWorld", "Settled",
           "BodyDrawing", "Arm", "ArmResult", "ArmError", "Unreachable", "Collision",
           "NotFound", "NotMovable", "NotHeld", "SimArm", "draw", "save"]
