"""The soil's forces on the rover's wheels, applied at every physics step.

PyBullet knows nothing of soil: before each ``stepSimulation``, `apply_soil_forces`
reads the wheel links' poses and velocities, asks `smac_gym.rover.soil_track`
for the soil's forces on them, and applies those as external forces (PyBullet
clears external forces after every step).  `SoilAverages` turns the physics
steps of one env step into its `SoilReadings`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from smac_gym.rover.console import quiet
from smac_gym.rover.soil_track import SoilContact, SoilTracks
from smac_gym.rover.state import SoilReadings

with quiet(2):
    import pybullet


def apply_soil_forces(link_states: Callable[..., Any], apply_force: Callable[..., Any],
                      body: int, wheel_links: list[int], soil: SoilTracks) -> SoilContact:
    """The soil's forces on ``body``'s wheel links, from their state now, applied for one step.

    ``link_states`` and ``apply_force`` are a client's ``getLinkStates`` and
    ``applyExternalForce``, bound once by the caller (a `BulletClient` builds a
    new wrapper at every attribute access, and this runs at every physics step).
    The wheels' spin axes are their links' +y axes.
    """
    links = link_states(body, wheel_links, computeLinkVelocity=1, computeForwardKinematics=1)
    # (link frame position, its orientation, linear and angular velocity)
    contact = soil.contact([(link[4], link[5], link[6], link[7]) for link in links])
    for link, force, point, load in zip(wheel_links, contact.force, contact.point,
                                        contact.normal_force, strict=True):
        if load > 0.0:
            apply_force(body, link, force, point, pybullet.WORLD_FRAME)
    return contact


class SoilAverages:
    """The soil contacts of a run of physics steps, summed into that run's `SoilReadings`."""

    def __init__(self, wheels: int) -> None:
        self._pull = [0.0] * wheels
        self._load = [0.0] * wheels
        self._resisting = [0.0] * wheels
        self._last: SoilContact | None = None
        self._steps = 0

    def add(self, contact: SoilContact) -> None:
        """One physics step's contact."""
        self._pull = [a + b for a, b in zip(self._pull, contact.drawbar_pull, strict=True)]
        self._load = [a + b for a, b in zip(self._load, contact.normal_force, strict=True)]
        self._resisting = [a + b for a, b in zip(self._resisting, contact.resistive_torque,
                                                 strict=True)]
        self._last = contact
        self._steps += 1

    def readings(self) -> SoilReadings:
        """Sinkage at the last step; pull, normal force and resistive torque averaged."""
        if self._last is None:
            raise ValueError("no physics step was added")
        steps = self._steps
        return SoilReadings(np.array(self._last.sinkage), np.array(self._pull) / steps,
                            np.array(self._load) / steps, np.array(self._resisting) / steps)
