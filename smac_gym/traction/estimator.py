"""Wheel–ground contact angles from proprioception, after Iagnemma & Dubowsky.

A wheel rolling without slip on rigid ground moves its centre along the ground's
tangent at the contact point, at its rim speed: v_i = r·ω_i·(cos γ_i, sin γ_i),
where γ_i is the contact angle (the slope of the ground under the wheel,
positive rising ahead) and ω_i the wheel's turn rate relative to the ground
(motor rate plus the pitch rate of the link it turns on).  The suspension ties
the wheels together: each centre's velocity is the body origin's plus the rate
of change of its position relative to the body,

    v_i = v_B + d/dt p_i(β, q),

with p_i the suspension's forward kinematics (`smac_gym.rover.kinematics`, from
the URDF), β the body pitch and q the suspension angles.  Iagnemma & Dubowsky
(2000, "Vehicle wheel-ground contact angle estimation", and *Mobile Robots in
Rough Terrain*, Springer 2004, ch. 3) solve these rigid-link velocity
constraints for the contact angles with an extended Kalman filter.  Here the
filter's state is the body velocity v_B (x and z, world-aligned, m/s), one for
the whole rover: the six wheels measure it, |v_B + ṗ_i| = |r·ω_i|, each with
the noise `WHEEL_SPEED_STD`; each γ_i is then the direction of v_B + ṗ_i.
The update is iterated (Gauss–Newton on the 2×2 normal equations
(JᵀJ/σ² + Λ) δ = −(Jᵀr/σ² + Λ·(v − prior)), Λ the information of the prior
and of the axis, below): an iterated extended Kalman filter.

Where the suspension does not move (level ground, a uniform slope) the six
equations say how fast the body moves, not in which direction.  Two things
decide it there, as their weights say: the last estimate, carried forward with
the process noise of the body's acceleration (`ACCELERATION_STD`), and the
body's own axis, which a rover's velocity follows to within a few degrees
(`AXIS_SLOPE_STD`).  Without them the direction follows sensor noise, and a
wrong direction confirms itself: the controller spins a side's wheels faster
for the steeper slope it believes, and the encoders then report those speeds
(docs/traction.md gives the measurement).

A wheel whose speed misses the fitted motion by more than `SLIP_GATE` of the
mean speed slips: it is left out and the rest refitted; a tick no rigid motion
fits, or whose solve is lost, is not used (the prior stands).  At rest nothing
is observable and the last estimate is held: the method's known blind spot.
Readings that cannot be true are dropped before they reach the filter
(`ContactAngleEstimator.update`): a non-finite value, a pitch beyond ±90°, a
suspension angle beyond ±180°, a rate beyond `MAX_RATE`, a motor speed beyond
the estimator's ``max_motor_speed``.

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
from smac_gym.rover.sensors import MAX_JOINT_ANGLE, MAX_PITCH

#: Below this mean rim speed of the wheels (m/s) the rover is at rest: its contact
#: angles are not observable and the last estimate is held.
REST_SPEED = 0.01
#: A wheel's rim speed as a measurement of its centre's speed: its standard deviation,
#: m/s.  The encoders' quantization and the suspension rates, differenced from angle
#: sensors between ticks, carry about this much at the default sensor noise.
WHEEL_SPEED_STD = 0.01
#: The body's velocity points along its axis to within this slope (rise over run),
#: as a standard deviation: on the suite's obstacles the two differ by 3.7° RMS
#: (at most 10°), taken twice (about 7.5°) because the difference is not white.
AXIS_SLOPE_STD = 0.13
#: The body's acceleration between ticks, m/s², as a standard deviation: the filter's
#: process noise, which lets the last estimate age.
ACCELERATION_STD = 0.5
#: The first estimate: the body's axis at the wheels' mean speed, to within this, m/s.
START_STD = 0.05
#: A wheel whose speed misses the fitted motion by more than this share of the mean
#: speed slips: it is left out of the tick's fit.
SLIP_GATE = 0.3
#: Gauss–Newton iterations per fit, at most.
ITERATIONS = 8
#: Pitch and suspension rates beyond this are glitches, rad/s: half a radian in a
#: 20 Hz tick, over five times the fastest either rover turns on the sharp step and
#: the random courses (1.8 rad/s at the default noise).
MAX_RATE = 10.0
#: A motor speed reading beyond this is impossible whatever the motor, rad/s (about
#: 10 000 rpm at the wheel): the estimator's limit where none is given.
MAX_MOTOR_SPEED = 1e3
#: `_update`'s outcome, bits: the wheels were fitted; the attitude, the suspension
#: readings were dropped (the tick with them); a motor speed was (its wheel left out).
FITTED, ATTITUDE, SUSPENSION, MOTOR = 1, 2, 4, 8
#: The body velocity filter's state: vx, vz (m/s), then its information matrix (the
#: inverse covariance, s²/m²) as i11, i12, i22.  NaN: no estimate yet.
STATE_SIZE = 5


class ContactAngleEstimator:
    """Contact angles of the six wheels from pitch, suspension angles, their rates and encoders.

    Args:
        geometry: the rover (its URDF).
        dt: the time between updates, s (the control period): the filter's process noise
            grows with it.
        max_motor_speed: rad/s; a motor speed reading beyond it is a glitch and that wheel
            is left out of the tick.  None: `MAX_MOTOR_SPEED`.
    """

    def __init__(self, geometry: RoverGeometry, dt: float,
                 max_motor_speed: float | None = None) -> None:
        if not dt > 0.0 or not math.isfinite(dt):
            raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
        self.geometry = geometry
        self.kinematics = PlanarKinematics(geometry)
        self.radius = geometry.wheel_radius
        self.dt = dt
        self.max_motor_speed = (MAX_MOTOR_SPEED if max_motor_speed is None
                                else float(max_motor_speed))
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
        self._state = np.full(STATE_SIZE, np.nan)
        #: What the last update did not use: any of "attitude", "suspension" (the tick
        #: was dropped, the estimate held) and "motor" (a wheel left out).
        self.dropped: tuple[str, ...] = ()
        #: Whether the last update fitted the wheels (false: at rest, dropped, slipping
        #: beyond what a fit explains, or a lost solve; the estimate then follows the prior).
        self.fitted = False

    @property
    def body_velocity(self) -> NDArray[np.float64]:
        """(2,) m/s, world-aligned x and z: the filter's body velocity (NaN before the first)."""
        return self._state[:2].copy()

    def update(self, pitch: float, pitch_rate: float, angles: Sequence[float],
               angle_rates: Sequence[float], motor_speeds: Sequence[float]) -> NDArray[np.float64]:
        """One estimate from one control tick's readings; returns `contact_angles`.

        Readings that cannot be true never reach the filter: a non-finite or
        out-of-range pitch, pitch rate, suspension angle or rate drops the tick (the
        estimate is held), a non-finite or too fast motor speed leaves its wheel out
        (`dropped` says which).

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
        outcome = _update(self._nodes, self._ends, self._chains, self._wheels, self.radius,
                          self.dt, self.max_motor_speed, float(pitch), float(pitch_rate),
                          angles, angle_rates, motors, self._state, self.contact_angles)
        self.fitted = bool(outcome & FITTED)
        self.dropped = _DROPPED[outcome >> 1]
        return self.contact_angles


#: `dropped` for each combination of the outcome's bits past `FITTED`.
_DROPPED = tuple(tuple(name for bit, name in ((ATTITUDE, "attitude"), (SUSPENSION, "suspension"),
                                              (MOTOR, "motor")) if (code << 1) & bit)
                 for code in range(8))


def _update(nodes: NDArray[np.float64], ends: NDArray[np.int64], chains: NDArray[np.float64],
            wheels: NDArray[np.int64], radius: float, dt: float, max_motor_speed: float,
            pitch: float, pitch_rate: float, angles: NDArray[np.float64],
            angle_rates: NDArray[np.float64], motors: NDArray[np.float64],
            state: NDArray[np.float64], contact_angles: NDArray[np.float64]) -> int:
    """`ContactAngleEstimator.update`: ``contact_angles`` (rad) and the filter's
    ``state`` (`STATE_SIZE`) in place; returns the outcome's bits (`FITTED`, and
    which readings were dropped).

    Compiled where numba is installed (the update runs every tick; in Python the
    interpreter's overheads are several times the arithmetic).  One call per tick,
    arrays only, the readings checked here too: the call itself, made after a physics
    step has emptied the CPU's caches, costs as much as the work.  ``_update.py_func``
    is the same code run as Python.
    """
    # readings that cannot be true (NaN fails every comparison)
    outcome = 0
    if not (abs(pitch) <= MAX_PITCH and abs(pitch_rate) <= MAX_RATE):
        outcome |= ATTITUDE
    for k in range(len(angles)):
        if not (abs(angles[k]) <= MAX_JOINT_ANGLE and abs(angle_rates[k]) <= MAX_RATE):
            outcome |= SUSPENSION
    if outcome:
        return outcome  # the tick is dropped: the last estimate stands
    use = np.empty(6, dtype=np.bool_)
    for w in range(6):
        use[w] = abs(motors[w]) <= max_motor_speed
        if not use[w]:
            outcome |= MOTOR
    # per wheel (`WHEEL_ORDER`): its centre's rate relative to the body (x, z) and its
    # carrier's pitch rate
    rates = np.empty((6, 3))
    side_rates = np.empty((3, 3))
    for side in range(len(wheels)):
        centre_rates(nodes[side], ends[side], chains[side], pitch, pitch_rate, angles,
                     angle_rates, side_rates)
        for k in range(3):
            for c in range(3):
                rates[wheels[side, k], c] = side_rates[k, c]
    # the rim speed relative to the ground: motor plus carrier (a pitch-down turn of the
    # carrier rolls the wheel forward, as the motor's positive turn does)
    rims = np.zeros(6)
    total, count = 0.0, 0
    for w in range(6):
        if use[w]:
            rims[w] = radius * (motors[w] + rates[w, 2])
            total += rims[w]
            count += 1
    if count < 2:
        return outcome  # too few wheels to say anything: the last estimate stands
    speed = total / count
    if abs(speed) < REST_SPEED:
        return outcome  # at rest: nothing observable, the last estimate stands
    # the body's axis, and the normal to it: the velocity points along the axis to
    # within AXIS_SLOPE_STD, the weight of that pseudo-measurement
    axis_x, axis_z = math.cos(pitch), -math.sin(pitch)
    normal_x, normal_z = -axis_z, axis_x
    axis_weight = 1.0 / (AXIS_SLOPE_STD * speed) ** 2
    # the prior: the last estimate, its covariance grown by the process noise (or, the
    # first time, the axis at the wheels' mean speed)
    start = 1.0 / START_STD ** 2
    if math.isnan(state[0]):
        prior_x, prior_z, i11, i12, i22 = speed * axis_x, speed * axis_z, start, 0.0, start
    else:
        prior_x, prior_z = state[0], state[1]
        i11, i12, i22 = _aged(state[2], state[3], state[4], (ACCELERATION_STD * dt) ** 2)
    solution = np.empty(STATE_SIZE)
    fits = _solve(rates, rims, use, prior_x, prior_z, i11, i12, i22, normal_x, normal_z,
                  axis_weight, solution)
    if fits and (solution[0] * axis_x + solution[1] * axis_z) * speed <= 0.0:
        # the body moving against its wheels' travel: the mirror solution of the
        # singular case, a trap the prior cannot pull it out of; restart from the axis
        solution[0], solution[1] = speed * axis_x, speed * axis_z
        solution[2], solution[3], solution[4] = start, 0.0, start
    if not fits:  # no measurement: the prior, aged
        solution[0], solution[1], solution[2], solution[3], solution[4] = (
            prior_x, prior_z, i11, i12, i22)
    for k in range(STATE_SIZE):
        state[k] = solution[k]
    vx, vz = state[0], state[1]
    direction = -1.0 if speed < 0.0 else 1.0  # reversing: the tangents point backwards
    for w in range(6):
        along, up = direction * (vx + rates[w, 0]), direction * (vz + rates[w, 1])
        if along > 0.0:  # a centre moving against its wheels' travel: not a ground angle
            contact_angles[w] = math.atan2(up, along)
    return outcome | FITTED if fits else outcome


def _aged(i11: float, i12: float, i22: float, q: float) -> tuple[float, float, float]:
    """The information matrix of a covariance grown by ``q`` (m²/s²) on both axes:
    (I⁻¹ + q·E)⁻¹, E the 2×2 identity, for an information I = [[i11, i12], [i12, i22]]
    (positive definite, so both inverses exist)."""
    det = i11 * i22 - i12 * i12
    p11, p12, p22 = i22 / det + q, -i12 / det, i11 / det + q
    det = p11 * p22 - p12 * p12
    return p22 / det, -p12 / det, p11 / det


def _length(x: float, z: float) -> float:
    """|(x, z)|; written out, not `math.hypot`, so that compiled and Python runs agree to
    the bit (numba's hypot and CPython's round differently)."""
    return math.sqrt(x * x + z * z)


def _fit(rates: NDArray[np.float64], rims: NDArray[np.float64], use: NDArray[np.bool_],
         prior_x: float, prior_z: float, i11: float, i12: float, i22: float,
         normal_x: float, normal_z: float, axis_weight: float,
         solution: NDArray[np.float64]) -> bool:
    """Gauss–Newton from the prior for the body velocity v that minimizes

        Σ_used (|v + ṗ_i| − |rim_i|)² / σ² + (n·v)²·axis_weight + (v − prior)ᵀ I (v − prior),

    σ being `WHEEL_SPEED_STD`, n the normal to the body's axis, I the prior's
    information.  Writes v and the information at the solution (the normal matrix,
    the posterior's inverse covariance) into ``solution``; returns false where the
    solve is lost (not finite).  The matrix is positive definite (I is), so every
    step is defined; no step is longer than the fastest wheel's speed.
    """
    wheel_weight = 1.0 / WHEEL_SPEED_STD ** 2
    reach = REST_SPEED
    for w in range(6):
        if use[w]:
            reach = max(reach, abs(rims[w]))
    tolerance = 1e-6 * reach  # a micrometre per second at walking speed
    vx, vz = prior_x, prior_z
    a11 = a12 = a22 = 0.0
    for _ in range(ITERATIONS):
        # (JᵀJ/σ² + n nᵀ·axis_weight + I) δ = −(Jᵀr/σ² + n (n·v)·axis_weight + I (v − prior))
        lateral = (normal_x * vx + normal_z * vz) * axis_weight
        a11 = i11 + axis_weight * normal_x * normal_x
        a12 = i12 + axis_weight * normal_x * normal_z
        a22 = i22 + axis_weight * normal_z * normal_z
        b1 = -(i11 * (vx - prior_x) + i12 * (vz - prior_z)) - normal_x * lateral
        b2 = -(i12 * (vx - prior_x) + i22 * (vz - prior_z)) - normal_z * lateral
        for w in range(6):
            if not use[w]:
                continue
            ox, oz = vx + rates[w, 0], vz + rates[w, 1]
            length = _length(ox, oz)
            if not length > 1e-12:  # a centre at rest has no direction
                continue
            jx, jz, residual = ox / length, oz / length, length - abs(rims[w])
            a11 += wheel_weight * jx * jx
            a12 += wheel_weight * jx * jz
            a22 += wheel_weight * jz * jz
            b1 -= wheel_weight * jx * residual
            b2 -= wheel_weight * jz * residual
        det = a11 * a22 - a12 * a12
        if not det > 0.0:  # lost (NaN or overflow)
            return False
        dx = (a22 * b1 - a12 * b2) / det
        dz = (a11 * b2 - a12 * b1) / det
        step = _length(dx, dz)
        if step > reach:  # a trust region: no step longer than the wheels' speed
            dx, dz = dx * reach / step, dz * reach / step
        vx, vz = vx + dx, vz + dz
        if abs(dx) + abs(dz) < tolerance:
            break
    if not _length(vx, vz) <= 3.0 * reach:  # lost (or NaN)
        return False
    solution[0], solution[1], solution[2], solution[3], solution[4] = vx, vz, a11, a12, a22
    return True


def _solve(rates: NDArray[np.float64], rims: NDArray[np.float64], use: NDArray[np.bool_],
           prior_x: float, prior_z: float, i11: float, i12: float, i22: float,
           normal_x: float, normal_z: float, axis_weight: float,
           solution: NDArray[np.float64]) -> bool:
    """`_fit`, then the slip test: wheels whose speed misses the fit by more than
    `SLIP_GATE` of the mean speed are left out (``use`` is updated) and the rest
    refitted once.  Returns whether the tick is fitted: false where the solve is
    lost, fewer than two wheels are left, or the refit still misses a wheel (no
    rigid motion explains the wheels; slip breaks the model's premise).
    """
    total, count = 0.0, 0
    for w in range(6):
        if use[w]:
            total += abs(rims[w])
            count += 1
    gate = SLIP_GATE * total / count
    for attempt in range(2):  # the fit, and the refit without the slipping wheels
        if not _fit(rates, rims, use, prior_x, prior_z, i11, i12, i22, normal_x, normal_z,
                    axis_weight, solution):
            return False
        vx, vz = solution[0], solution[1]
        slipping = 0
        for w in range(6):
            if use[w] and abs(_length(vx + rates[w, 0], vz + rates[w, 1]) - abs(rims[w])) > gate:
                use[w] = False
                slipping += 1
        if slipping == 0:
            return True
        if attempt == 1 or count - slipping < 2:
            return False
    return False


#: The update, compiled with everything it calls (`smac_gym.rover.jit`).
_update = Compiled(_update, calls=(centre_rates, centre_3d, _chain_pitch, rotate, _aged, _length,
                                   _fit, _solve))
