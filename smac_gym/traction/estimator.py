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
from math import atan2, cos, isnan, sin, sqrt
from typing import Any

import numpy as np
from numpy.typing import NDArray

from smac_gym.rover.geometry import SIDES, WHEEL_ORDER, RoverGeometry, side_wheels
from smac_gym.rover.jit import HAVE_NUMBA, Compiled
from smac_gym.rover.kinematics import PlanarKinematics, _chain_rate, _rolled_rate, centre_rates
from smac_gym.rover.sensors import MAX_JOINT_ANGLE, MAX_PITCH

#: Below this mean rim speed of the wheels (m/s) the rover is at rest: its contact
#: angles are not observable and the last estimate is held.  A fifth of the nominal
#: 0.15 m/s: the last ticks of a stop, slower than that, read noise (a wheel's speed
#: error is its share of a slower mean), and the estimate they leave is the one held.
REST_SPEED = 0.03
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
#: The first estimate: the body's axis at the wheels' median speed (a glitch on one
#: wheel does not seed the filter), to within this, m/s.
START_STD = 0.05
#: A wheel whose speed misses the fitted motion by more than this share of the mean
#: speed slips: it is left out of the tick's fit.
SLIP_GATE = 0.3
#: Gauss–Newton iterations per fit, at most.
ITERATIONS = 8
#: A fit has converged when its step's |δx| + |δz| is under this share of the fastest
#: wheel's speed (or `REST_SPEED`): 15 µm/s at the nominal 0.15 m/s, a few thousandths
#: of the fit's own uncertainty (`WHEEL_SPEED_STD` over six wheels, 4 mm/s).
TOLERANCE = 1e-4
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
        compiled: run the update compiled by numba (true; numba must be installed) or as
            Python (false).  None: compiled where numba is installed.  Both give the
            same estimates to the bit.

    Raises:
        ValueError: ``dt`` is not a positive number, or ``compiled`` is asked for without
            numba.
    """

    def __init__(self, geometry: RoverGeometry, dt: float,
                 max_motor_speed: float | None = None, compiled: bool | None = None) -> None:
        if not dt > 0.0 or not math.isfinite(dt):
            raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
        if compiled and not HAVE_NUMBA:
            raise ValueError("compiled=True needs numba (pip install -e \".[fast]\")")
        self.geometry = geometry
        self.kinematics = PlanarKinematics(geometry)
        self.radius = geometry.wheel_radius
        self.dt = dt
        self.max_motor_speed = (MAX_MOTOR_SPEED if max_motor_speed is None
                                else float(max_motor_speed))
        #: Whether the update runs numba's machine code (else Python, on plain lists).
        self.compiled = HAVE_NUMBA if compiled is None else bool(compiled)
        self._joints = (len(geometry.suspension_joints),)  # the angles' shape
        # both sides' `RatePlan`s stacked (the node trees padded to one length with nodes
        # no wheel ends at): arrays for the compiled update, the same as nested lists for
        # Python (`_update`, which takes `WHEEL_ORDER` to be the left side's wheels, then
        # the right's)
        assert [side_wheels(side) for side in SIDES] == [[0, 1, 2], [3, 4, 5]]
        plans = [self.kinematics.rate_plans[side] for side in SIDES]
        count = max(len(plan.nodes) for plan in plans)
        spare = [0.0, 0.0, 0.0], [-1, -1]  # a node on the body, no joint: unused
        self._plan: tuple[Any, Any, Any, Any, Any] = (
            np.stack([np.vstack([plan.nodes] + [spare[0]] * (count - len(plan.nodes)))
                      for plan in plans]),
            np.stack([np.vstack([plan.tree] + [spare[1]] * (count - len(plan.tree)))
                      for plan in plans]),
            np.stack([plan.ends for plan in plans]),
            np.stack([plan.chains for plan in plans]),
            np.stack([plan.rolled for plan in plans]))
        if not self.compiled:
            self._plan = tuple(part.tolist() for part in self._plan)  # type: ignore[assignment]
        self._run = _update if self.compiled else _update.py_func
        self.reset()

    def reset(self) -> None:
        """Forget the estimate: level ground, the body at rest."""
        self.contact_angles = np.zeros(len(WHEEL_ORDER))
        """(6,) rad, in `WHEEL_ORDER`: the latest estimate."""
        self._state: Any = np.full(STATE_SIZE, np.nan)
        if not self.compiled:  # Python's update reads and writes lists
            self._state = self._state.tolist()
            self._estimate = self.contact_angles.tolist()
        #: What the last update did not use: any of "attitude", "suspension" (the tick
        #: was dropped, the estimate held) and "motor" (a wheel left out).
        self.dropped: tuple[str, ...] = ()
        #: Whether the last update fitted the wheels (false: at rest, dropped, slipping
        #: beyond what a fit explains, or a lost solve; the estimate then follows the prior).
        self.fitted = False

    @property
    def body_velocity(self) -> NDArray[np.float64]:
        """(2,) m/s, world-aligned x and z: the filter's body velocity (NaN before the first)."""
        return np.array(self._state[:2], dtype=np.float64)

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
        if self.compiled:
            outcome = self._run(*self._plan, self.radius, self.dt, self.max_motor_speed,
                                float(pitch), float(pitch_rate), angles, angle_rates, motors,
                                self._state, self.contact_angles)
        else:  # Python: plain lists, which it indexes several times faster than arrays
            outcome = self._run(*self._plan, self.radius, self.dt, self.max_motor_speed,
                                float(pitch), float(pitch_rate), angles.tolist(),
                                angle_rates.tolist(), motors.tolist(), self._state,
                                self._estimate)
            self.contact_angles[:] = self._estimate
        self.fitted = bool(outcome & FITTED)
        self.dropped = _DROPPED[outcome >> 1]
        return self.contact_angles


#: `dropped` for each combination of the outcome's bits past `FITTED`.
_DROPPED = tuple(tuple(name for bit, name in ((ATTITUDE, "attitude"), (SUSPENSION, "suspension"),
                                              (MOTOR, "motor")) if (code << 1) & bit)
                 for code in range(8))


def _update(nodes: Any, tree: Any, ends: Any, chains: Any, rolled: Any, radius: float, dt: float,
            max_motor_speed: float, pitch: float, pitch_rate: float, angles: Any,
            angle_rates: Any, motors: Any, state: Any, contact_angles: Any) -> int:
    """`ContactAngleEstimator.update`: ``contact_angles`` (rad) and the filter's
    ``state`` (`STATE_SIZE`) in place; returns the outcome's bits (`FITTED`, and
    which readings were dropped).

    Compiled where numba is installed (the update runs every tick; in Python the
    interpreter's overheads are several times the arithmetic): one call per tick,
    arrays only, the readings checked here too, since the call itself, made after a
    physics step has emptied the CPU's caches, costs as much as the work.  As
    Python (``_update.py_func``) it takes plain lists instead, which the interpreter
    indexes several times faster than arrays: the code only indexes, unpacks and
    does scalar arithmetic, so one text serves both, to the bit.
    """
    # readings that cannot be true (NaN fails every comparison)
    outcome = 0
    if not (abs(pitch) <= MAX_PITCH and abs(pitch_rate) <= MAX_RATE):
        outcome |= ATTITUDE
    for angle, rate in zip(angles, angle_rates):  # noqa: B905 (numba's zip has no strict)
        if not (abs(angle) <= MAX_JOINT_ANGLE and abs(rate) <= MAX_RATE):
            outcome |= SUSPENSION
    if outcome:
        return outcome  # the tick is dropped: the last estimate stands
    # per wheel (`WHEEL_ORDER`: the left side's, then the right's): its centre's rate
    # relative to the body (x, z) and its carrier's pitch rate
    rates = centre_rates(nodes[0], tree[0], ends[0], chains[0], rolled[0], pitch, pitch_rate,
                         angles, angle_rates)
    rates.extend(centre_rates(nodes[1], tree[1], ends[1], chains[1], rolled[1], pitch,
                              pitch_rate, angles, angle_rates))
    # the used wheels' rim speeds relative to the ground: motor plus carrier (a pitch-down
    # turn of the carrier rolls the wheel forward, as the motor's positive turn does)
    used = [(0.0, 0.0, 0.0)] * 0  # per used wheel: its centre's rate (x, z), |rim speed|
    rims = [0.0] * 0
    total = 0.0
    for w in range(6):
        if abs(motors[w]) <= max_motor_speed:
            rate_x, rate_z, carrier = rates[w]
            rim = radius * (motors[w] + carrier)
            used.append((rate_x, rate_z, abs(rim)))
            rims.append(rim)
            total += rim
        else:
            outcome |= MOTOR
    if len(used) < 2:
        return outcome  # too few wheels to say anything: the last estimate stands
    speed = total / len(used)
    if abs(speed) < REST_SPEED:
        return outcome  # at rest: nothing observable, the last estimate stands
    # the body's axis, and the normal to it: the velocity points along the axis to
    # within AXIS_SLOPE_STD, the weight of that pseudo-measurement
    axis_x, axis_z = cos(pitch), -sin(pitch)
    normal_x, normal_z = -axis_z, axis_x
    spread = AXIS_SLOPE_STD * speed
    axis_weight = 1.0 / (spread * spread)  # squares as products: `_fit`'s docstring says why
    # the prior: the last estimate, its covariance grown by the process noise (or, the
    # first time, the axis at the wheels' median speed)
    start = 1.0 / (START_STD * START_STD)
    if isnan(state[0]):
        first = _start_speed(rims, speed)
        prior_x, prior_z, i11, i12, i22 = first * axis_x, first * axis_z, start, 0.0, start
    else:
        prior_x, prior_z = state[0], state[1]
        drift = ACCELERATION_STD * dt  # m/s the velocity may change in a tick, 1 sigma
        i11, i12, i22 = _aged(state[2], state[3], state[4], drift * drift)
    fits, vx, vz, a11, a12, a22 = _solve(used, prior_x, prior_z, i11, i12, i22, normal_x,
                                         normal_z, axis_weight)
    if fits and (vx * axis_x + vz * axis_z) * speed <= 0.0:
        # the body moving against its wheels' travel: the mirror solution of the
        # singular case, a trap the prior cannot pull it out of; restart from the axis
        first = _start_speed(rims, speed)
        vx, vz, a11, a12, a22 = first * axis_x, first * axis_z, start, 0.0, start
    if not fits:  # no measurement: the prior, aged
        vx, vz, a11, a12, a22 = prior_x, prior_z, i11, i12, i22
    state[0], state[1], state[2], state[3], state[4] = vx, vz, a11, a12, a22
    direction = -1.0 if speed < 0.0 else 1.0  # reversing: the tangents point backwards
    for w in range(6):
        rate_x, rate_z, _ = rates[w]
        along, up = direction * (vx + rate_x), direction * (vz + rate_z)
        if along > 0.0:  # a centre moving against its wheels' travel: not a ground angle
            contact_angles[w] = atan2(up, along)
    return outcome | FITTED if fits else outcome


def _start_speed(rims: Any, mean: float) -> float:
    """The speed a fresh estimate starts from, m/s: the median of the wheels' rim speeds
    (a non-empty list), which one glitched wheel cannot move far; the ``mean`` where the
    two disagree in direction (the restart must point along the wheels' travel)."""
    ordered = sorted(rims)
    middle = len(ordered) // 2
    if len(ordered) % 2:
        median = ordered[middle]
    else:
        median = 0.5 * (ordered[middle - 1] + ordered[middle])
    return median if median * mean > 0.0 else mean


def _aged(i11: float, i12: float, i22: float, q: float) -> tuple[float, float, float]:
    """The information matrix of a covariance grown by ``q`` (m²/s²) on both axes:
    (I⁻¹ + q·E)⁻¹, E the 2×2 identity, for an information I = [[i11, i12], [i12, i22]]
    (positive definite, so both inverses exist)."""
    det = i11 * i22 - i12 * i12
    p11, p12, p22 = i22 / det + q, -i12 / det, i11 / det + q
    det = p11 * p22 - p12 * p12
    return p22 / det, -p12 / det, p11 / det


def _fit(used: Any, prior_x: float, prior_z: float, i11: float, i12: float, i22: float,
         normal_x: float, normal_z: float, axis_weight: float
         ) -> tuple[bool, float, float, float, float, float]:
    """Gauss–Newton from the prior for the body velocity v that minimizes

        Σ_used (|v + ṗ_i| − |rim_i|)² / σ² + (n·v)²·axis_weight + (v − prior)ᵀ I (v − prior),

    σ being `WHEEL_SPEED_STD`, n the normal to the body's axis, I the prior's
    information; ``used`` holds (ṗ_x, ṗ_z, |rim|) per wheel.  Returns whether it
    converged to a finite answer (false where the solve is lost), v, and the
    information at the solution (the normal matrix, the posterior's inverse
    covariance).  The matrix is positive definite (I is), so every step is defined;
    no step is longer than the fastest wheel's speed.

    Lengths are sqrt(x² + z²) written out, not `math.hypot`, and squares are products,
    not ``** 2``, so that compiled and Python runs agree to the bit: numba's hypot and
    CPython's round differently, and CPython's ``x ** 2`` (the C library's pow) differs
    from x·x, numba's, in about one value in a thousand.
    """
    wheel_weight = 1.0 / (WHEEL_SPEED_STD * WHEEL_SPEED_STD)
    reach = REST_SPEED  # m/s, the fastest wheel's speed: the trust region, the tolerance's scale
    for _, _, target in used:
        if target > reach:
            reach = target
    tolerance = TOLERANCE * reach
    vx, vz = prior_x, prior_z
    # the prior's and the axis's information, the same at every step
    base11 = i11 + axis_weight * normal_x * normal_x
    base12 = i12 + axis_weight * normal_x * normal_z
    base22 = i22 + axis_weight * normal_z * normal_z
    a11, a12, a22 = base11, base12, base22
    for _ in range(ITERATIONS):
        # (JᵀJ/σ² + n nᵀ·axis_weight + I) δ = −(Jᵀr/σ² + n (n·v)·axis_weight + I (v − prior))
        lateral = (normal_x * vx + normal_z * vz) * axis_weight
        a11, a12, a22 = base11, base12, base22
        b1 = -(i11 * (vx - prior_x) + i12 * (vz - prior_z)) - normal_x * lateral
        b2 = -(i12 * (vx - prior_x) + i22 * (vz - prior_z)) - normal_z * lateral
        for rate_x, rate_z, target in used:
            ox, oz = vx + rate_x, vz + rate_z
            length = sqrt(ox * ox + oz * oz)
            if not length > 1e-12:  # a centre at rest has no direction
                continue
            jx, jz, residual = ox / length, oz / length, length - target
            weighted_x, weighted_z = wheel_weight * jx, wheel_weight * jz
            a11 += weighted_x * jx
            a12 += weighted_x * jz
            a22 += weighted_z * jz
            b1 -= weighted_x * residual
            b2 -= weighted_z * residual
        det = a11 * a22 - a12 * a12
        if not det > 0.0:  # lost (NaN or overflow)
            return False, vx, vz, a11, a12, a22
        dx = (a22 * b1 - a12 * b2) / det
        dz = (a11 * b2 - a12 * b1) / det
        step = sqrt(dx * dx + dz * dz)
        if step > reach:  # a trust region: no step longer than the wheels' speed
            dx, dz = dx * reach / step, dz * reach / step
        vx, vz = vx + dx, vz + dz
        if abs(dx) + abs(dz) < tolerance:
            break
    if not sqrt(vx * vx + vz * vz) <= 3.0 * reach:  # lost (or NaN)
        return False, vx, vz, a11, a12, a22
    return True, vx, vz, a11, a12, a22


def _solve(used: Any, prior_x: float, prior_z: float, i11: float, i12: float, i22: float,
           normal_x: float, normal_z: float, axis_weight: float
           ) -> tuple[bool, float, float, float, float, float]:
    """`_fit`, then the slip test: wheels whose speed misses the fit by more than
    `SLIP_GATE` of the mean speed are left out and the rest refitted once.  Returns
    `_fit`'s answer, its first item whether the tick is fitted: false where the solve
    is lost, fewer than two wheels are left, or the refit still misses a wheel (no
    rigid motion explains the wheels; slip breaks the model's premise).
    """
    total = 0.0
    for _, _, target in used:
        total += target
    count = len(used)
    gate = SLIP_GATE * total / count
    for attempt in range(2):  # the fit, and the refit without the slipping wheels
        fit = _fit(used, prior_x, prior_z, i11, i12, i22, normal_x, normal_z, axis_weight)
        fits, vx, vz = fit[0], fit[1], fit[2]
        if not fits:
            return fit
        holding = [(0.0, 0.0, 0.0)] * 0
        for rate_x, rate_z, target in used:
            ox, oz = vx + rate_x, vz + rate_z
            if not abs(sqrt(ox * ox + oz * oz) - target) > gate:
                holding.append((rate_x, rate_z, target))
        slipping = len(used) - len(holding)
        if slipping == 0:
            return fit
        if attempt == 1 or count - slipping < 2:
            return False, vx, vz, fit[3], fit[4], fit[5]
        used = holding
    return False, 0.0, 0.0, 0.0, 0.0, 0.0


#: The update, compiled with everything it calls (`smac_gym.rover.jit`).
_update = Compiled(_update, calls=(centre_rates, _chain_rate, _rolled_rate, _start_speed,
                                   _aged, _fit, _solve))
