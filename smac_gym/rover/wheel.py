"""A rigid wheel as the soil model sees it: rim radius and width, and optional grousers.

Grousers (lugs) are plates across the rim that stand ``grouser_height`` above it.
On soft soil they shear the soil at their tips, not at the rim: the soil caught
between two grousers turns with the wheel (Jia, Smith & Peng 2012, Robotica
30(3):491–503, "the shear phenomenon takes place along the grouser tips"; the
stresses measured under a grousered wheel, Higa, Nagaoka & Yoshida 2019,
J. Terramechanics 85:15–26, put almost all the traction at the grousers).
`smac_gym.rover.soil` takes this into the Wong–Reece integration as Ding et al.
2011's equivalent shearing radius (J. Terramechanics 48(1):27–45), r_s = r + λ·h:
the shear stress acts on the cylinder through the grouser tips, so it has the
shear displacement of a point at r_s and the lever arm r_s, and it shears soil
on soil (the internal friction angle φ, where a smooth rim shears at the lower
soil–rim angle δ, `Soil.rim_friction_angle`), while the normal stress stays the
rim's.  We set λ to the share of the contact arc in which a
grouser is engaged, min(1, N·θ_e / 2π) for N grousers and an arc of θ_e: a
wheel that always has a grouser in the soil shears at the tips (λ = 1), one
whose grousers pass the arc one at a time with gaps shears part of the time
at the rim.  The bulldozing of the soil by each grouser's face is left out
(it is small beside the shear for grousers a few millimetres high, and it
needs a soil-flow model the classical one does not have).

The slip ratio stays the rim's, s = (r·ω − v)/(r·ω), as everywhere in the
package: at s = 0 the tips already slide (their speed is r_s·ω), so a grousered
wheel makes some thrust there.  Data whose slip is taken at the tips converts
by 1 − s_rim = (1 − s_tip)·(r + h)/r.

The rigid ground (PyBullet's contact) sees the smooth cylinder of the URDF
whatever the grousers: they only change the soil's forces.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from smac_gym.rover.checks import real

#: The most grousers a wheel may have (a grouser every 2° of the rim).
MAX_GROUSERS = 180


@dataclass(frozen=True)
class Wheel:
    """A rigid wheel: rim radius and width, and optional grousers (SI units).

    Attributes:
        radius: rim radius r, m.
        width: rim width b, m.
        grouser_height: how far each grouser stands above the rim, h, m (0: smooth).
        grousers: how many grousers, evenly spaced around the rim (0: smooth).

    Raises:
        ValueError: a radius or width that is not positive, a grouser height
            that is negative or not below the radius, a grouser count outside
            [0, `MAX_GROUSERS`], or grousers of zero height (or a height with
            no grousers).
        TypeError: a value that is not a real number (an integer, for the count).
    """

    radius: float
    width: float
    grouser_height: float = 0.0
    grousers: int = 0

    def __post_init__(self) -> None:
        real("wheel radius (m)", self.radius, 0.0, 10.0)
        real("wheel width (m)", self.width, 0.0, 10.0)
        real("grouser_height (m)", self.grouser_height, 0.0, float(self.radius),
             low_open=False, high_open=True)
        if isinstance(self.grousers, bool) or not isinstance(self.grousers, numbers.Integral):
            raise TypeError(f"grousers must be an integer, got {self.grousers!r}")
        if not 0 <= self.grousers <= MAX_GROUSERS:
            raise ValueError(f"grousers must be in [0, {MAX_GROUSERS}], got {self.grousers}")
        if (self.grousers > 0) != (self.grouser_height > 0.0):
            raise ValueError(
                f"a grousered wheel needs both a grouser height and a count (got "
                f"grouser_height={self.grouser_height!r}, grousers={self.grousers!r}); "
                "a smooth wheel has neither")

    @property
    def smooth(self) -> bool:
        """Whether the wheel has no grousers."""
        return self.grousers == 0

    def engaged(self, entry_angle: ArrayLike) -> NDArray[np.float64]:
        """λ = min(1, N·θ_e / 2π): the share of contact arcs of ``entry_angle`` rad in which
        a grouser is engaged (0 for a smooth wheel)."""
        theta = np.asarray(entry_angle, dtype=np.float64)
        return np.minimum(self.grousers * theta * (0.5 / math.pi), 1.0)

    def shear_radius(self, entry_angle: ArrayLike) -> NDArray[np.float64]:
        """The equivalent shearing radius r + λ·h, m, for contact arcs of ``entry_angle`` rad."""
        return self.radius + self.engaged(entry_angle) * self.grouser_height
