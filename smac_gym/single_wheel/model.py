"""A wheel's steady state on flat soil: the soil model alone, no simulator."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from smac_gym.rover.checks import real
from smac_gym.rover.soil import Soil, equilibrium
from smac_gym.rover.wheel import Wheel


@dataclass(frozen=True)
class SteadyState:
    """A wheel's steady figures at each slip (arrays over the slips, SI units).

    Attributes:
        slip: slip ratio (-), as given.
        drawbar_pull: N, thrust minus the soil's resistance, along the travel.
        sinkage: m, the rim's lowest point below the undisturbed surface.
        torque: N·m, the driving torque the wheel needs (the soil's shear about the axle).
        normal_force: N, the soil's vertical support (the load, to the bisection's tolerance).
        entry_angle: rad, where the rim meets the soil surface ahead of the wheel.
    """

    slip: NDArray[np.float64]
    drawbar_pull: NDArray[np.float64]
    sinkage: NDArray[np.float64]
    torque: NDArray[np.float64]
    normal_force: NDArray[np.float64]
    entry_angle: NDArray[np.float64]


def steady_state(wheel: Wheel, soil: Soil, load: float, slip: ArrayLike) -> SteadyState:
    """The steady state of ``wheel`` under ``load`` N at each ``slip`` on flat fresh ``soil``.

    The Wong–Reece model of `smac_gym.rover.soil` (with the grousers of
    `smac_gym.rover.wheel`): the sinkage at which the soil carries the load, and
    the pull and torque there.  The same function serves the single-wheel rig's
    comparison, the soil calibration (`smac_gym.single_wheel.fit`) and users.

    Args:
        wheel: the wheel (`smac_gym.Wheel`).
        soil: the soil (`smac_gym.Soil`, e.g. ``SOIL_PRESETS["dry_sand"]``).
        load: vertical load, N (≥ 0).
        slip: slip ratio(s) in [−1, 1) (positive: driving).

    Raises:
        ValueError: a negative or non-finite load, a slip outside [−1, 1) or not finite.
        TypeError: a wheel that is not a `Wheel`.
    """
    if not isinstance(wheel, Wheel):
        raise TypeError(f"wheel must be a smac_gym.Wheel, got {wheel!r}")
    real("load (N)", load, 0.0, low_open=False)
    s = np.atleast_1d(np.asarray(slip, dtype=np.float64))
    if not np.all(np.isfinite(s)) or np.any(s < -1.0) or np.any(s >= 1.0):
        raise ValueError(f"slip must lie in [-1, 1), got {slip!r}")
    sinkage, forces = equilibrium(soil, wheel.radius, wheel.width, load, s,
                                  grouser_height=wheel.grouser_height, grousers=wheel.grousers)
    return SteadyState(s, forces.drawbar_pull, sinkage, forces.resistive_torque,
                       forces.normal_force, forces.contact_angle)
