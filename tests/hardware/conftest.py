"""The thesis' bodies in 0.05 m units: a 0.05 × 0.05 foundation at x = 0 and 0.10 × 0.05
boxes whose 0.01 kg coin sits at the centre of cell 0 (x = 0.025) or cell 1 (x = 0.075)."""

import pytest

from ipu.hardware import BodySpec, BoxWorld, Placement, SimArm, WorldSettings

FOUNDATION = BodySpec("F", 0.05, 0.05, 1.0, 0.0, 0.0, 0.0, fixed=True)


def box(name: str, cell: int, shell: float = 0.0) -> BodySpec:
    return BodySpec(name, 0.10, 0.05, shell, 0.01, 0.025 + 0.05 * cell, 0.025)


def world(*boxes: BodySpec, placements=(), settings: WorldSettings = WorldSettings()
          ) -> BoxWorld:
    """A world of the foundation at x = 0 plus `boxes` (in storage unless placed)."""
    return BoxWorld([FOUNDATION, *boxes], [Placement("F", 0, 0.0), *placements], settings)


class Kit:
    FOUNDATION = FOUNDATION
    box = staticmethod(box)
    world = staticmethod(world)

    @staticmethod
    def arm(*boxes: BodySpec, placements=(), settings: WorldSettings = WorldSettings()
            ) -> SimArm:
        return SimArm(world(*boxes, placements=placements, settings=settings))


@pytest.fixture
def kit():
    """Builders for the thesis' bodies: kit.box, kit.world, kit.arm, kit.FOUNDATION."""
    return Kit
