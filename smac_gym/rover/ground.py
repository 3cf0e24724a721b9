"""Grounds: rigid surfaces with a friction coefficient, or soft soil.

===================== ============================================================
name                  ground
===================== ============================================================
``high``              rigid, μ = 0.9 (carpet, the paper's high-friction indoor tests)
``wood``              rigid, μ = 0.6 (the paper's wooden obstacles)
``sand``              soil: dry sand (Wong's Land Locomotion Lab sand)
``dry_sand``          the same soil by its own name
``lete_sand``         soil: LETE sand (Wong, Table 2.3)
``ding2011_simulant`` soil: the planetary soil simulant of Ding et al. 2011
``lunar_regolith``    soil: the lunar regolith of Project Chrono's SCM rover demos
``grc1``              soil: GRC-1, NASA Glenn's lunar terramechanics simulant
===================== ============================================================

A float is accepted as μ on rigid ground, a `smac_gym.rover.soil.Soil` as a
soil of your own (``Soil.load("soil.json")`` reads one fitted by
``python -m smac_gym.single_wheel --fit``).  On rigid ground the wheels touch the course through
PyBullet's contact; on soil they are carried by the terramechanics model of
`smac_gym.rover.soil` (Bekker–Wong pressure–sinkage, Janosi–Hanamoto shear),
except where the course is rigid (`Terrain.rigid_left`): obstacles lying on the
soil, whose contact has the friction of wood.

PyBullet multiplies the friction coefficients of the two bodies in contact; the
wheels have μ = 1, so the terrain's μ is the contact's.
"""

from __future__ import annotations

from dataclasses import dataclass

from smac_gym.rover.checks import real
from smac_gym.rover.soil import SOIL_PRESETS, Soil

#: Friction of rigid obstacles lying on soil (boards, rocks): wood's.
OBSTACLE_FRICTION = 0.6


@dataclass(frozen=True)
class Ground:
    """What the course is made of.

    Attributes:
        name: preset name, or "custom".
        friction: Coulomb friction coefficient μ of the rigid contacts.
        soil: the soil of a soft ground, or ``None`` for rigid ground.
    """

    name: str
    friction: float
    soil: Soil | None = None

    @classmethod
    def make(cls, spec: str | float | Soil | Ground) -> Ground:
        """A preset name of `GROUND_PRESETS`, a friction coefficient, a `Soil` or a `Ground`.

        Raises:
            ValueError: unknown name (listing the valid ones) or a μ outside (0, 10).
            TypeError: none of those (``True`` is not a μ).
        """
        if isinstance(spec, Ground):
            return spec
        if isinstance(spec, Soil):
            return cls(spec.name, OBSTACLE_FRICTION, spec)
        if isinstance(spec, str):
            if spec not in GROUND_PRESETS:
                raise ValueError(
                    f"unknown friction {spec!r}; valid: {', '.join(GROUND_PRESETS)}, a float μ "
                    "or a smac_gym.Soil"
                )
            return GROUND_PRESETS[spec]
        return cls("custom", real("friction (a preset name, μ or a Soil)", spec, 0.0, 10.0,
                                  high_open=True))


GROUND_PRESETS: dict[str, Ground] = {
    "high": Ground("high", 0.9),
    "wood": Ground("wood", 0.6),
    "sand": Ground("sand", OBSTACLE_FRICTION, SOIL_PRESETS["dry_sand"]),
    **{name: Ground(name, OBSTACLE_FRICTION, soil) for name, soil in SOIL_PRESETS.items()},
}
