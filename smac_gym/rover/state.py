"""What the simulator reports: the rover's state at an instant and what one step produced.

Plain data, no PyBullet: the sensors, the env and the policies read these types
without loading the physics engine.  `smac_gym.rover.sim.RoverSim` fills them.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import NDArray

from smac_gym.rover.checks import real
from smac_gym.rover.geometry import SIDES, WHEEL_ORDER, side_wheels
from smac_gym.rover.terrain import Terrain

#: Gravitational acceleration on Earth, m/s² (the default; `GRAVITIES` has the others).
GRAVITY = 9.81
#: Surface gravity by name, m/s²: ``gym.make(..., gravity=...)`` takes a name or a number.
#: Mars 3.71 and the Moon 1.62 (NASA planetary fact sheets, rounded as usually quoted).
GRAVITIES = {"earth": GRAVITY, "mars": 3.71, "moon": 1.62}
#: The strongest gravity a number may give, m/s² (Jupiter's is 24.8).
MAX_GRAVITY = 100.0


def gravity_of(spec: str | float) -> float:
    """The gravitational acceleration (m/s², > 0) a name of `GRAVITIES` or a number gives.

    Raises:
        ValueError: an unknown name (the valid ones are listed), or a number that is
            not in (0, `MAX_GRAVITY`].
        TypeError: neither a name nor a real number.
    """
    if isinstance(spec, str):
        if spec not in GRAVITIES:
            raise ValueError(f"unknown gravity {spec!r}; valid: {', '.join(GRAVITIES)} or a "
                             "number in m/s²")
        return GRAVITIES[spec]
    return real("gravity (m/s²)", spec, 0.0, MAX_GRAVITY)


@dataclass(frozen=True)
class SoilReadings:
    """The soil's ground truth of one step, per wheel in `WHEEL_ORDER` (zeros on rigid ground).

    The field names are the env's ``info`` keys.
    """

    sinkage: NDArray[np.float64]
    """(6,) m, at the end of the step."""
    drawbar_pull: NDArray[np.float64]
    """(6,) N, mean over the step's physics steps."""
    soil_normal_force: NDArray[np.float64]
    """(6,) N, mean over the step's physics steps."""
    soil_resistive_torque: NDArray[np.float64]
    """(6,) N·m, mean over the step's physics steps."""

    @classmethod
    def zeros(cls, wheels: int) -> SoilReadings:
        """No soil: every reading zero."""
        return cls(*(np.zeros(wheels) for _ in fields(cls)))

    def as_info(self) -> dict[str, NDArray[np.float64]]:
        """The readings as ``info`` entries (copies)."""
        return {f.name: getattr(self, f.name).copy() for f in fields(self)}


#: The soil ground truth each step reports, per wheel (the ``info`` keys).
SOIL_READINGS = tuple(f.name for f in fields(SoilReadings))


@dataclass(frozen=True)
class StepResult:
    """Everything one `RoverSim.run` produced, per wheel in `WHEEL_ORDER`."""

    wheel_torque: NDArray[np.float64]
    """(6,) N·m, mean motor torque over the physics steps."""
    wheel_power: NDArray[np.float64]
    """(6,) W, mean mechanical power τ·ω over the physics steps."""
    energy: float
    """J, motor energy Σ_wheels |τ̄·ω̄|·t of the mean torque and speed over the
    run's duration t (no regeneration)."""
    soil: SoilReadings
    """The soil's readings (zeros on rigid ground)."""


@dataclass
class RoverState:
    """Ground truth read from the simulator at one instant (SI units, world frame)."""

    base_position: NDArray[np.float64]
    """(3,) m."""
    base_orientation: NDArray[np.float64]
    """(4,) quaternion x, y, z, w."""
    rotation: NDArray[np.float64]
    """(3, 3) body-to-world rotation matrix of the orientation."""
    base_linear_velocity: NDArray[np.float64]
    """(3,) m/s."""
    base_angular_velocity: NDArray[np.float64]
    """(3,) rad/s, world frame."""
    suspension_angles: NDArray[np.float64]
    """Passive joint angles, rad, in `RoverGeometry.suspension_joints` order."""
    wheel_angles: NDArray[np.float64]
    """(6,) rad, unwrapped, in `WHEEL_ORDER`."""
    wheel_speeds: NDArray[np.float64]
    """(6,) rad/s."""
    wheel_centres: NDArray[np.float64]
    """(6, 3) m."""
    carrier_pitch: NDArray[np.float64]
    """(6,) rad: pitch (positive nose down) of the link each wheel turns on (bogie,
    rocker or body).  A wheel's rotation relative to the ground is its joint
    angle plus this."""
    contact_forces: NDArray[np.float64]
    """(6,) N, summed normal force of each wheel's contacts with the ground (on
    soil, the soil's normal force, mean over the last step, plus any rigid
    contact)."""
    contact_angles: NDArray[np.float64]
    """(6,) rad: each wheel's contact angle, the slope of the ground under it
    (positive rising towards +x, the course's direction), NaN for a wheel that
    touches nothing (`smac_gym.rover.contact_truth`)."""


@dataclass(frozen=True)
class GroundTruth:
    """What only the simulator knows, at the env's latest observation (SI units, world frame).

    Per-wheel arrays in `WHEEL_ORDER`.  Oracles and the evaluation read it
    (`RoverEnv.ground_truth`); a policy under test must not.
    """

    wheel_centres: NDArray[np.float64]
    """(6, 3) m."""
    contact_angles: NDArray[np.float64]
    """(6,) rad, the slope of the ground under each wheel, NaN for a wheel in the air
    (`RoverState.contact_angles`)."""
    contact_forces: NDArray[np.float64]
    """(6,) N, each wheel's normal force from the ground (`RoverState.contact_forces`)."""
    pitch: float
    """rad, the body's pitch, positive nose down."""
    suspension_angles: NDArray[np.float64]
    """rad, the passive joints' angles in `RoverGeometry.suspension_joints` order."""
    terrain: Terrain
    """The course (its profiles and wheel-centre paths)."""

    @property
    def terrain_height(self) -> NDArray[np.float64]:
        """(6,) m, the course's surface height under each wheel centre, on its side (derived
        from `wheel_centres` and `terrain`, computed when asked)."""
        height = np.zeros(len(WHEEL_ORDER))
        for side in SIDES:
            wheels = side_wheels(side)
            height[wheels] = self.terrain.height(self.wheel_centres[wheels, 0], side)
        return height
