"""The SMAC estimator: terrain profiling and Markov localization, per side, from the observation.

Each control tick, for each side (the sides are independent, paper assumption 1):

1. kinematics: IMU pitch and suspension angles give Δf and Δb;
2. predict: the middle wheel's encoder (plus the turn of its bogie, which the
   encoder does not see) gives the rolled arc length, turned into Δx with the
   profile slope under the estimate; the belief is convolved with
   the slip-mixture motion kernel;
3. update: the rear (and, where known, front) wheel heights predicted from the
   profile weigh every cell;
4. profile: with the middle wheel at the belief's maximum x̂ on the profile, the
   front wheel centre (x̂ + Δf_x, T(x̂) + Δf_z) extends the profile.

Calibration (ours, from assumption 4): at reset the rover stands on flat
ground, so the first reading of pitch and of every suspension angle is taken as
its zero; this removes the sensors' per-episode biases.  The start pose (body
x, z) anchors the map in world coordinates; nothing else comes from outside the
observation.

Bad readings (ours).  A reading that cannot be true is dropped, never used:
a non-finite value; a pitch beyond ±90° or a suspension angle beyond ±180°
(outside the sensors' range); a middle-wheel encoder step longer than the
wheel can roll in the ticks since its last good reading (`SMACEstimator`'s
``max_roll``).  A tick whose attitude or suspension readings are dropped is
a motion prediction only: no measurement update, no new profile point; a
dropped encoder reading is replaced by the displacement of the last good tick,
and the next good reading corrects what was assumed.  `SMACEstimator.dropped`
says what the last update dropped.  A dropped tick costs less than a normal one.
After `RESYNC_TICKS` implausible encoder readings in a row the encoder is
re-anchored on the current reading (its zero moved).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from numpy.typing import NDArray

from smac_gym.rover.geometry import SIDES, WHEEL_ORDER
from smac_gym.rover.kinematics import SuspensionKinematics, Vec2
from smac_gym.rover.sensors import MAX_JOINT_ANGLE, MAX_PITCH
from smac_gym.smac.localization import MarkovLocalizer, sensor_log_likelihood
from smac_gym.smac.terrain_profile import TerrainProfile

#: Implausible encoder readings in a row after which the encoder is re-anchored.
RESYNC_TICKS = 5


@dataclass(frozen=True)
class SMACParams:
    """Estimator parameters (lengths in m)."""

    cell: float = 0.005
    """Grid spacing of the belief and of the profile (one grid for both)."""
    window: float = 1.0
    """Width of the belief window (about 1.3 rover lengths)."""
    sigma_motion: float = 0.001
    """No-slip displacement noise per tick, plus ``sigma_motion_rel`` × displacement."""
    sigma_motion_rel: float = 0.05
    """Relative no-slip displacement noise."""
    p_slip: float = 0.01
    """Probability that a tick slips (the plateau's weight).  Its mean is half the
    commanded distance, so where nothing corrects the belief (flat ground) the
    estimate lags by p_slip / 2 of the distance driven (``docs/smac.md`` gives the
    calibration)."""
    slip_edge: float = 0.002
    """Sigmoid edge width of the slip plateau."""
    front_term: bool = False
    """Use the front-wheel factor of the sensor model (paper eq. 8) where T is known.
    Off by default: the front wheel is always at the profile's known end, so the
    cells ahead of the estimate escape the factor that the cells behind it pay,
    which drags the estimate forward (exact synthetic measurements over the hill:
    localization RMSE 1.06 cm with it, 0.14 cm without)."""
    sigma_front: float = 0.004
    """Height mismatch tolerated for the front wheel (with ``front_term``)."""
    sigma_rear: float = 0.004
    """Height mismatch tolerated for the rear wheel."""
    smoothing: int = 9
    """Front-wheel points in the local line fit that smooths the profile (1: none)."""


class LocalLineFit:
    """Smooths the profiled points: each new point is replaced by the least-squares
    line through the last ``n`` points, evaluated at its x.  A line follows ramps
    without lag, so only the measurement noise is averaged out (ours, not the
    paper's: the profile feeds slopes to the controller, which amplify noise).
    """

    def __init__(self, n: int) -> None:
        self.points: deque[tuple[float, float]] = deque(maxlen=max(1, n))

    def add(self, x: float, z: float) -> tuple[float, float]:
        """Add a measured point; returns it with its height smoothed."""
        self.points.append((x, z))
        count = len(self.points)
        if count < 3:
            return x, z
        mean_x = sum(p[0] for p in self.points) / count
        mean_z = sum(p[1] for p in self.points) / count
        sxx = sum((p[0] - mean_x) ** 2 for p in self.points)
        if sxx < 1e-12:  # the front wheel is standing still: average
            return x, mean_z
        sxz = sum((p[0] - mean_x) * (p[1] - mean_z) for p in self.points)
        return x, mean_z + sxz / sxx * (x - mean_x)


class SMACEstimator:
    """Both sides' profiles and middle-wheel beliefs, updated from observations.

    Args:
        kinematics: the suspension's measurement transform (`PlanarKinematics`).
        wheel_radius: m.
        obs_slices: the environment's observation layout.
        suspension_names: observation names of the suspension angles, in the
            kinematics' joint order.
        params: estimator parameters.
        max_roll: the longest arc a middle wheel can roll in one tick, m (a
            longer encoder step is dropped as impossible); None: no limit.
    """

    def __init__(
        self,
        kinematics: SuspensionKinematics,
        wheel_radius: float,
        obs_slices: dict[str, slice],
        suspension_names: list[str],
        params: SMACParams | None = None,
        max_roll: float | None = None,
    ) -> None:
        self.kinematics = kinematics
        self.max_roll = math.inf if max_roll is None else float(max_roll)
        self.wheel_radius = wheel_radius
        self.params = params or SMACParams()
        self._pitch = obs_slices["imu_pitch"].start
        self._angles = [obs_slices[name].start for name in suspension_names]
        self._middle_encoder = [obs_slices["wheel_angle"].start + WHEEL_ORDER.index(f"middle_{s}")
                                for s in SIDES]
        self._previous_encoder: list[float | None] = [None] * len(SIDES)
        self._rolled = [0.0] * len(SIDES)  # the last good tick's arc, m
        self._guessed = [0.0] * len(SIDES)  # arcs assumed since the last good reading, m
        self._stale = [0] * len(SIDES)  # ticks since the last good encoder reading
        self._carrier = [0.0] * len(SIDES)
        #: What the last `update` (or `reset`) dropped: ``"attitude"`` (pitch or a
        #: suspension angle) and/or ``"encoder_left"``, ``"encoder_right"``; empty if nothing.
        self.dropped: tuple[str, ...] = ()
        self.profiles: dict[str, TerrainProfile] = {}
        self.localizers: dict[str, MarkovLocalizer] = {}
        self.offsets: dict[str, tuple[Vec2, Vec2]] = {}
        self._zero_pitch = 0.0
        self._zero_angles = [0.0] * len(suspension_names)

    def _attitude(self, observation: NDArray) -> tuple[float, list[float]] | None:
        """Pitch and suspension angles as read, rad, or None if a reading cannot be true."""
        pitch = float(observation[self._pitch])
        angles = [float(observation[i]) for i in self._angles]
        if not abs(pitch) <= MAX_PITCH or not all(abs(a) <= MAX_JOINT_ANGLE for a in angles):
            return None  # NaN fails the comparison too
        return pitch, angles

    def _measure(self, pitch: float, angles: list[float]
                 ) -> tuple[dict[str, tuple[Vec2, Vec2]], list[float]]:
        """Δf, Δb per side, and the pitch of each middle wheel's carrier link (rad)."""
        pitch -= self._zero_pitch
        angles = [a - zero for a, zero in zip(angles, self._zero_angles, strict=True)]
        carrier = [self.kinematics.carrier_pitch(pitch, angles, side, "middle") for side in SIDES]
        return self.kinematics.offsets(pitch, angles), carrier

    def reset(self, observation: NDArray, body_x: float, body_z: float) -> None:
        """Start an episode: calibrate on the flat start and lay the flat initial profile.

        Args:
            observation: the first observation of the episode.
            body_x, body_z: the body's start position in world coordinates, m.
        """
        p = self.params
        attitude = self._attitude(observation)
        # a bad first reading leaves the sensors uncalibrated (zero offsets) rather than NaN
        self._zero_pitch, self._zero_angles = attitude or (0.0, [0.0] * len(self._angles))
        encoders = [float(observation[i]) for i in self._middle_encoder]
        self._previous_encoder = [e if math.isfinite(e) else None for e in encoders]
        self._rolled = [0.0] * len(SIDES)
        self._guessed = [0.0] * len(SIDES)
        self._stale = [0] * len(SIDES)
        self.dropped = (() if attitude else ("attitude",)) + tuple(
            f"encoder_{side}" for side, e in zip(SIDES, self._previous_encoder, strict=True)
            if e is None)
        zeros = [0.0] * len(self._angles)
        for side in SIDES:
            mx, mz = self.kinematics.wheel_centre(0.0, zeros, side, "middle")
            fx, _ = self.kinematics.wheel_centre(0.0, zeros, side, "front")
            bx, _ = self.kinematics.wheel_centre(0.0, zeros, side, "rear")
            x_middle, z_middle = body_x + mx, body_z + mz
            # flat from well behind the rover: the belief window never reaches past its start
            profile = TerrainProfile.flat(body_x + bx - p.window, body_x + fx, z_middle, p.cell)
            self.profiles[side] = profile
            self.localizers[side] = MarkovLocalizer(
                x_middle, cell=p.cell, window=p.window, sigma_motion=p.sigma_motion,
                sigma_motion_rel=p.sigma_motion_rel, p_slip=p.p_slip, slip_edge=p.slip_edge,
                grid_origin=profile.x0)
        self.offsets, self._carrier = self._measure(*(attitude or (0.0, zeros)))
        self._smoothers = {side: LocalLineFit(p.smoothing) for side in SIDES}

    def _roll(self, k: int, encoder: float, carrier: float, carrier_before: float
              ) -> float | None:
        """The arc side ``k``'s middle wheel rolled this tick, m, or None (a dropped reading).

        The encoder's turn plus the turn of the bogie it is mounted on, less the
        arcs assumed for the ticks whose readings were dropped since the last
        good one (the encoder counted those ticks too).
        """
        previous = self._previous_encoder[k]
        self._stale[k] += 1
        if not math.isfinite(encoder):
            return None
        if previous is None:  # nothing to difference against yet: anchor here
            self._previous_encoder[k], self._stale[k] = encoder, 0
            return None
        rolled = (encoder - previous + carrier - carrier_before) * self.wheel_radius
        if abs(rolled) > self.max_roll * self._stale[k]:
            if self._stale[k] >= RESYNC_TICKS:  # the encoder's zero moved: follow it
                self._previous_encoder[k], self._stale[k] = encoder, 0
            return None
        self._previous_encoder[k], self._stale[k] = encoder, 0
        if self._guessed[k]:
            rolled, self._guessed[k] = rolled - self._guessed[k], 0.0
        return rolled

    def update(self, observation: NDArray) -> None:
        """One tick of both sides: predict, update, extend the profile (bad readings dropped)."""
        p = self.params
        attitude = self._attitude(observation)
        dropped = () if attitude else ("attitude",)
        if attitude:
            self.offsets, carrier = self._measure(*attitude)
        else:  # the suspension as last seen: the tick is a motion prediction only
            carrier = self._carrier
        for k, side in enumerate(SIDES):
            profile, localizer = self.profiles[side], self.localizers[side]
            rolled = self._roll(k, float(observation[self._middle_encoder[k]]), carrier[k],
                                self._carrier[k])
            if rolled is None:  # the motion model's guess: as the last good tick
                dropped += (f"encoder_{side}",)
                rolled = self._rolled[k]
                self._guessed[k] += rolled
            else:
                self._rolled[k] = rolled
            slope = profile.slope(localizer.map)
            localizer.predict(rolled / math.sqrt(1.0 + slope * slope))
            if not attitude:
                continue
            front, rear = self.offsets[side]
            first = int(round((localizer.origin - profile.x0) / profile.step))
            n = localizer.n
            front_term = None
            if p.front_term:
                known = int(math.floor((profile.end - front[0] - localizer.origin) / p.cell)) + 1
                front_term = (profile.heights_on_grid(first, n, front[0]), front, p.sigma_front,
                              known)
            localizer.update(sensor_log_likelihood(
                profile.heights_on_grid(first, n, 0.0), profile.heights_on_grid(first, n, rear[0]),
                rear, p.sigma_rear, front_term))
            x = localizer.map
            profile.add(*self._smoothers[side].add(x + front[0], profile.height(x) + front[1]))
        self._carrier = carrier
        self.dropped = dropped

    def position(self, side: str) -> float:
        """The middle wheel's estimated x̂ (the belief's maximum), m."""
        return self.localizers[side].map

    def front_position(self, side: str) -> float:
        """The front wheel's estimated x, m: x̂ + Δf_x."""
        return self.localizers[side].map + self.offsets[side][0][0]
