"""The true contact angle under each wheel: the slope of the ground where it touches.

On rigid ground, for a wheel PyBullet has in contact, the angle is the slope of
the wheel centre's path (`Terrain.wheel_centre_path`) under its centre: a
disc's contact normal points at its centre, square to that path.  (PyBullet's
own contact normals wobble by about 2° on flat ground as its cylinder rolls,
an artefact of its collision shape, so they are not used.)  On soil, the soil
surface's slope under the wheel, combined with any rigid contact's by their
normal forces.  A wheel that touches nothing has no contact angle (NaN).

Angles are positive rising towards +x, the course's direction.  Plain numpy:
the simulator hands in the wheels' centres and loads.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from smac_gym.rover.soil_track import SoilTracks
from smac_gym.rover.terrain import Terrain


class ContactTruth:
    """The true contact angles on one course.

    Args:
        terrain: the course.
        wheel_radius: m.
        wheel_side: per wheel in `WHEEL_ORDER`, 0 for the left side, 1 for the right.
    """

    def __init__(self, terrain: Terrain, wheel_radius: float, wheel_side: Sequence[int]) -> None:
        self._wheel_side = list(wheel_side)
        # per side, the slope angle (rad) of a wheel centre's path on its uniform grid
        # (first x, spacing, last index), as plain floats
        self._path_angles = []
        for side in ("left", "right"):
            x, z = terrain.wheel_centre_path(wheel_radius, side)
            self._path_angles.append(np.arctan(np.gradient(z, x)).tolist())
        self._grid = (float(x[0]), float(x[1] - x[0]), float(len(x) - 1))

    def angles(self, centre_x: Sequence[float], rigid_forces: NDArray[np.float64],
               soil: SoilTracks | None = None,
               soil_forces: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """(6,) rad, each wheel's contact angle (NaN: in the air).

        Args:
            centre_x: each wheel centre's x, m.
            rigid_forces: each wheel's normal force from PyBullet's contacts, N.
            soil: the soil tracks on a soil ground.
            soil_forces: with ``soil``, each wheel's soil normal force, N.
        """
        angles = np.full(len(centre_x), np.nan)
        start, spacing, last = self._grid
        for k, x in enumerate(centre_x):
            if rigid_forces[k] > 0.0:  # the path's angle, linearly interpolated on its grid
                u = min(max((x - start) / spacing, 0.0), last)
                i = min(int(u), int(last) - 1)
                row = self._path_angles[self._wheel_side[k]]
                angles[k] = row[i] + (u - i) * (row[i + 1] - row[i])
        if soil is not None and soil_forces is not None:
            # the soil's normal and the rigid one, weighted by their loads
            for k, load in enumerate(soil_forces):
                if load > 0.0:
                    surface = soil.surface_angle(k, centre_x[k])
                    rigid = 0.0 if np.isnan(angles[k]) else angles[k]
                    angles[k] = math.atan2(
                        load * math.sin(surface) + rigid_forces[k] * math.sin(rigid),
                        load * math.cos(surface) + rigid_forces[k] * math.cos(rigid))
        return angles
