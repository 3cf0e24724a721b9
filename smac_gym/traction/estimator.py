"""Wheel–ground contact angles from proprioception, after Iagnemma & Dubowsky.

A wheel rolling without slip on rigid ground moves its centre along the ground's
tangent at the contact point, at its rim speed: v_i = r·ω_i·(cos γ_i, sin γ_i),
where γ_i is the contact angle (the slope of the ground under the wheel,
positive rising ahead) and ω_i the wheel's turn rate relative to the ground
(motor rate plus the pitch rate of the link it turns on).  The suspension ties
the wheels of a side together: each centre's velocity is the body origin's plus
the rate of change of its position relative to the body,

    v_i = v_B + d/dt p_i(β, q),

with p_i the suspension's forward kinematics (`smac_gym.rover.kinematics`, from
the URDF), β the body pitch and q the suspension angles.  Iagnemma & Dubowsky
(2000, "Vehicle wheel-ground contact angle estimation", and *Mobile Robots in
Rough Terrain*, Springer 2004, ch. 3) solve these rigid-link velocity
constraints for the contact angles.  Here, per side, they are solved in the
least-squares form: the body velocity v_B (two unknowns) is the point whose
distance from each −ṗ_i is the wheel's rim speed, |v_B + ṗ_i| = r·ω_i (three
equations, Gauss–Newton), and each γ_i is then the direction of v_B + ṗ_i.
Where the three circles nearly coincide (the suspension does not move: level
ground or a uniform slope) the problem is singular; a small pull towards a
prior decides it: the last estimate, relaxing towards the body's own axis at
the wheels' mean speed, which is what a rigid rover does on such ground (a
regularized Gauss–Newton step, in place of the original's Kalman filter).  A
tick whose wheel speeds no rigid motion fits (a wheel slips: `SLIP_GATE`)
takes the prior for the body velocity, the suspension's rates still used.  At
rest nothing is observable and the last estimate is held: the method's known
blind spot.

numpy only, no PyBullet, no env; the update (`_update`) is compiled by numba where
it is installed (`smac_gym.rover.jit`), plain Python otherwise, to the same bit.
The same code serves both rovers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from smac_gym.rover.geometry import SIDES, WHEEL_ORDER, RoverGeometry, side_wheels
from smac_gym.rover.jit import Compiled
from smac_gym.rover.kinematics import (
    PlanarKinematics,
    _chain_pitch,
    centre_3d,
    centre_rates,
    rotate,
)

#: Below this mean rim speed of a side's wheels (m/s) the side is at rest: its
#: contact angles are not observable and the last estimate is held.
REST_SPEED = 0.01
#: Weight of the pull towards the prior body velocity (relative to the wheels'
#: equations): small, so it matters only where they are singular.
PRIOR_WEIGHT = 1e-3
#: Per update, the prior moves this share of the way from the last estimate towards
#: the body's axis: where the wheels say nothing, the estimate relaxes to it in a
#: few seconds at 20 Hz.
AXIS_PULL = 0.05
#: A wheel whose speed misses the fitted rigid motion by more than this share of the
#: side's mean speed slips: the tick's wheel speeds are not used (the prior stands in).
SLIP_GATE = 0.3
#: Gauss–Newton iterations per update.
ITERATIONS = 8


class ContactAngleEstimator:
    """Contact angles of the six wheels from pitch, suspension angles, their rates and encoders.

    Args:
        geometry: the rover (its URDF).
    """

    def __init__(self, geometry: RoverGeometry) -> None:
        self.geometry = geometry
        self.kinematics = PlanarKinematics(geometry)
        self.radius = geometry.wheel_radius
        self._joints = (len(geometry.suspension_joints),)  # the angles' shape
        # both sides' `RatePlan`s stacked (the node trees padded to one length with nodes
        # no wheel ends at), and each side's wheels in `WHEEL_ORDER`: arrays, for `_update`
        plans = [self.kinematics.rate_plans[side] for side in SIDES]
        count = max(len(plan.nodes) for plan in plans)
        spare = (-1.0, 0.0, 0.0, -1.0, 0.0)  # a node on the body, no joint: unused
        self._nodes = np.stack([np.vstack([plan.nodes] + [spare] * (count - len(plan.nodes)))
                                for plan in plans])
        self._ends = np.stack([plan.ends for plan in plans])
        self._chains = np.stack([plan.chains for plan in plans])
        self._wheels = np.array([side_wheels(side) for side in SIDES])
        self.reset()

    def reset(self) -> None:
        """Forget the estimate: level ground, the body at rest."""
        self.contact_angles = np.zeros(len(WHEEL_ORDER))
        """(6,) rad, in `WHEEL_ORDER`: the latest estimate."""
        # per side (`SIDES`), the last body velocity (vx, vz), m/s; NaN: none yet
        self._velocity = np.full((len(SIDES), 2), np.nan)

    def update(self, pitch: float, pitch_rate: float, angles: Sequence[float],
               angle_rates: Sequence[float], motor_speeds: Sequence[float]) -> NDArray[np.float64]:
        """One estimate from one control tick's readings; returns `contact_angles`.

        Args:
            pitch: body pitch, rad (positive nose down).
            pitch_rate: its rate, rad/s.
            angles: suspension angles, rad, in ``geometry.suspension_joints`` order.
            angle_rates: their rates, rad/s.
            motor_speeds: (6,) wheel motor speeds (encoders), rad/s, in `WHEEL_ORDER`.

        Raises:
            ValueError: an input of the wrong length (the compiled code does not check
                its indices).
        """
        angles = np.asarray(angles, dtype=np.float64)
        angle_rates = np.asarray(angle_rates, dtype=np.float64)
        motors = np.asarray(motor_speeds, dtype=np.float64)
        joints = self._joints
        if angles.shape != joints or angle_rates.shape != joints or motors.shape != (6,):
            raise ValueError(f"expected {joints[0]} suspension angles, {joints[0]} rates and 6 "
                             f"motor speeds, got shapes {angles.shape}, {angle_rates.shape} "
                             f"and {motors.shape}")
        _update(self._nodes, self._ends, self._chains, self._wheels, self.radius, float(pitch),
                float(pitch_rate), angles, angle_rates, motors, self._velocity,
                self.contact_angles)
        return self.contact_angles


def _update(nodes: NDArray[np.float64], ends: NDArray[np.int64], chains: NDArray[np.float64],
            wheels: NDArray[np.int64], radius: float, pitch: float, pitch_rate: float,
            angles: NDArray[np.float64], angle_rates: NDArray[np.float64],
            motors: NDArray[np.float64], velocity: NDArray[np.float64],
            contact_angles: NDArray[np.float64]) -> None:
    """`ContactAngleEstimator.update`: ``contact_angles`` (rad) and each side's body
    ``velocity`` (m/s; NaN: none yet) in place.

    Compiled where numba is installed (the update runs every tick; in Python the
    interpreter's overheads are several times the arithmetic).  One call per tick,
    arrays only: the call itself, made after a physics step has emptied the CPU's
    caches, costs as much as the work.  ``_update.py_func`` is the same code run as
    Python.
    """
    rates = np.empty((3, 3))
    for side in range(len(wheels)):
        centre_rates(nodes[side], ends[side], chains[side], pitch, pitch_rate, angles,
                     angle_rates, rates)
        _update_side(rates, wheels[side], radius, pitch, motors, velocity[side], contact_angles)


def _update_side(rates: NDArray[np.float64], wheels: NDArray[np.int64], radius: float,
                 pitch: float, motors: NDArray[np.float64], velocity: NDArray[np.float64],
                 contact_angles: NDArray[np.float64]) -> None:
    """One side of `_update`, given its wheels' `centre_rates`."""
    # the rim speed relative to the ground: motor plus carrier (a pitch-down turn of
    # the carrier rolls the wheel forward, as the motor's positive turn does)
    rim0 = radius * (motors[wheels[0]] + rates[0, 2])
    rim1 = radius * (motors[wheels[1]] + rates[1, 2])
    rim2 = radius * (motors[wheels[2]] + rates[2, 2])
    speed = (rim0 + rim1 + rim2) / 3.0
    if abs(speed) < REST_SPEED:
        return  # at rest: nothing observable, the last estimate stands
    # the prior: the last estimate, drawn a little towards the body's axis at the
    # wheels' mean speed (what a rigid rover does on ground the suspension does not
    # feel: level or a uniform slope)
    axis_x, axis_z = speed * math.cos(pitch), -speed * math.sin(pitch)
    if math.isnan(velocity[0]):
        prior_x, prior_z = axis_x, axis_z
    else:
        prior_x = velocity[0] + AXIS_PULL * (axis_x - velocity[0])
        prior_z = velocity[1] + AXIS_PULL * (axis_z - velocity[1])
    # where the wheels slip (no rigid motion fits them), the prior: the estimate
    # relaxes towards the body's axis instead of holding a value slip may have spoilt
    fits, vx, vz = _solve(rates, rim0, rim1, rim2, prior_x, prior_z)
    if not fits:
        vx, vz = prior_x, prior_z
    if vx * axis_x + vz * axis_z <= 0.0:
        # the body moving against its wheels: the mirror solution of the singular
        # case, a trap the weak prior cannot pull it out of; restart from the axis
        vx, vz = axis_x, axis_z
    velocity[0], velocity[1] = vx, vz
    direction = -1.0 if speed < 0.0 else 1.0  # reversing: the tangents point backwards
    for wheel in range(3):
        along, up = direction * (vx + rates[wheel, 0]), direction * (vz + rates[wheel, 1])
        if along > 0.0:  # a centre moving against its wheels' travel: not a ground angle
            contact_angles[wheels[wheel]] = math.atan2(up, along)


def _length(x: float, z: float) -> float:
    """|(x, z)|; written out, not `math.hypot`, so that compiled and Python runs agree to
    the bit (numba's hypot and CPython's round differently)."""
    return math.sqrt(x * x + z * z)


def _solve(rates: NDArray[np.float64], rim0: float, rim1: float, rim2: float,
           prior_x: float, prior_z: float) -> tuple[bool, float, float]:
    """The body velocity v with |v + ṗ_i| closest to |rim_i|, pulled towards the prior.

    ``rates`` are the three wheels' `centre_rates` (ṗ_i's x and z, then the
    carrier's rate, unused here).  Returns ``(fits, vx, vz)``.

    Gauss–Newton on the 2×2 normal equations, its steps no longer than the
    fastest wheel's speed.  ``fits`` is false where no-slip rolling does not
    explain the wheels (slip breaks the model's premise): a wheel's residual
    beyond `SLIP_GATE` of the side's mean speed; a solution beyond three times
    the fastest wheel's speed is dropped for the prior.
    """
    p0x, p0z, p1x, p1z, p2x, p2z = (rates[0, 0], rates[0, 1], rates[1, 0], rates[1, 1],
                                    rates[2, 0], rates[2, 1])
    s0, s1, s2 = abs(rim0), abs(rim1), abs(rim2)
    vx, vz = prior_x, prior_z
    weight = PRIOR_WEIGHT
    reach = max(max(s0, s1, s2), REST_SPEED)
    tolerance = 1e-9 * reach
    for _ in range(ITERATIONS):
        # normal equations (JᵀJ + w·I) step = −(Jᵀr + w·(v − prior)), J's rows the
        # unit vectors along v + ṗ_i, r the residuals |v + ṗ_i| − |rim_i|
        ox, oz = vx + p0x, vz + p0z
        length = _length(ox, oz) or 1e-9
        j0x, j0z, r0 = ox / length, oz / length, length - s0
        ox, oz = vx + p1x, vz + p1z
        length = _length(ox, oz) or 1e-9
        j1x, j1z, r1 = ox / length, oz / length, length - s1
        ox, oz = vx + p2x, vz + p2z
        length = _length(ox, oz) or 1e-9
        j2x, j2z, r2 = ox / length, oz / length, length - s2
        a11 = weight + j0x * j0x + j1x * j1x + j2x * j2x
        a12 = weight + j0x * j0z + j1x * j1z + j2x * j2z
        a22 = weight + j0z * j0z + j1z * j1z + j2z * j2z
        b1 = -weight * (vx - prior_x) - j0x * r0 - j1x * r1 - j2x * r2
        b2 = -weight * (vz - prior_z) - j0z * r0 - j1z * r1 - j2z * r2
        det = a11 * a22 - a12 * a12
        dx = (a22 * b1 - a12 * b2) / det
        dz = (a11 * b2 - a12 * b1) / det
        step = _length(dx, dz)
        if step > reach:  # a trust region: no step longer than the wheels' speed
            dx, dz = dx * reach / step, dz * reach / step
        vx, vz = vx + dx, vz + dz
        if abs(dx) + abs(dz) < tolerance:
            break
    if not _length(vx, vz) <= 3.0 * reach:  # lost (or NaN): keep the prior
        return True, prior_x, prior_z
    gate = SLIP_GATE * abs(rim0 + rim1 + rim2) / 3.0
    slips = (abs(_length(vx + p0x, vz + p0z) - s0) > gate
             or abs(_length(vx + p1x, vz + p1z) - s1) > gate
             or abs(_length(vx + p2x, vz + p2z) - s2) > gate)
    return not slips, vx, vz


#: The update, compiled with everything it calls (`smac_gym.rover.jit`).
_update = Compiled(_update, calls=(centre_rates, centre_3d, _chain_pitch, rotate, _update_side,
                                   _length, _solve))
