"""Ground contact presets: friction and compliance of the terrain surface.

================ ===== ==========================================================
name             μ     contact
================ ===== ==========================================================
``high``         0.9   rigid (carpet, the paper's high-friction indoor tests)
``wood``         0.6   rigid (the paper's wooden obstacles)
``sand``         0.4   compliant: a spring-damper contact that lets a wheel sink
                       about 1 cm under its share of the rover's weight
================ ===== ==========================================================

``sand`` is a crude stand-in for loose soil, *not* a terramechanics model: no
Bekker pressure–sinkage law, no shear deformation, no bulldozing; the ground
springs back when the wheel leaves.  A float is accepted as μ on rigid ground.

PyBullet multiplies the friction coefficients of the two bodies in contact; the
wheels have μ = 1, so the terrain's μ is the contact's.
"""

from __future__ import annotations

from dataclasses import dataclass

from smac_gym.rover.checks import real


@dataclass(frozen=True)
class Ground:
    """Contact parameters of the terrain surface.

    Attributes:
        name: preset name, or "custom".
        friction: Coulomb friction coefficient μ.
        stiffness: contact stiffness, N/m, or ``None`` for rigid contact.
        damping: contact damping, N·s/m (with ``stiffness``).
    """

    name: str
    friction: float
    stiffness: float | None = None
    damping: float | None = None

    @classmethod
    def make(cls, spec: str | float | Ground) -> Ground:
        """A preset name of `GROUND_PRESETS`, a friction coefficient, or a `Ground`.

        Raises:
            ValueError: unknown name (listing the valid ones) or a μ outside (0, 10).
            TypeError: neither a name nor a real number (``True`` is not a μ).
        """
        if isinstance(spec, Ground):
            return spec
        if isinstance(spec, str):
            if spec not in GROUND_PRESETS:
                raise ValueError(
                    f"unknown friction {spec!r}; valid: {', '.join(GROUND_PRESETS)} or a float μ"
                )
            return GROUND_PRESETS[spec]
        return cls("custom", real("friction (a preset name or μ)", spec, 0.0, 10.0,
                                  high_open=True))


GROUND_PRESETS: dict[str, Ground] = {
    "high": Ground("high", 0.9),
    "wood": Ground("wood", 0.6),
    "sand": Ground("sand", 0.4, stiffness=2.5e3, damping=150.0),
}
