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

Optional sensors (the paper's outlook; `smac_gym.rover.ground_sensors`), each an
option of `SMACEstimator`:

- ``ground_speed``: where the middle wheel slips, the predict step's displacement
  comes from the ground-speed sensor on the body rather than from the wheel's
  encoder.  The sensor reads the body's velocity along its own x axis
  e = (cos θ, −sin θ), scaled by h₀/h, which its height predicted from the map
  undoes; the middle wheel centre is the body point plus r (the kinematics'
  offset, whose change Δr over the tick the suspension angles give), and it moves
  along the profile, so Δx·(1, s)·e = v·Δt + e·Δr, i.e.
  Δx = (v·Δt + e·Δr) / (cos θ − s·sin θ) with s the profile's slope under the
  estimate.  Where the encoder's and the sensor's distances over the last
  `SMACParams.slip_window` ticks agree within `SMACParams.slip_tolerance`, the
  wheel does not slip and the encoder's (finer) displacement is used; beyond it,
  the sensor's, whose motion kernel has no slip plateau (a measured displacement
  does not overstate the motion; `MarkovLocalizer.predict`'s ``measured``).  A
  tick the sensor did not track (quality 0, a dropout), an impossible reading or
  a dropped attitude falls back on the encoder, as without the sensor.
- ``sinkage``: the wheels' sensed sinkage k (depth below the undisturbed surface)
  turns every wheel-centre height into the height of the centre of a wheel resting
  on the surface, so the profile maps the undisturbed surface (the path a wheel
  centre would follow with no sinkage) rather than the front wheels' rut: the
  profile point is T(x̂) − k_m + Δf_z + k_f, and the rear wheel's predicted height
  mismatch uses Δb_z + k_r − k_m (a following wheel deeper in the rut no longer
  reads as a dip in the terrain).  The readings are averaged over
  `SMACParams.sinkage_smoothing` ticks, restarted by a jump (a wheel onto or off
  a rigid board); an impossible reading (non-finite, or beyond `MAX_SINKAGE`)
  keeps that side's average.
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
#: The deepest plausible sinkage reading, m (beyond the wheels' radius no wheel turns).
MAX_SINKAGE = 0.3
#: The optional sensors the estimator can use (`smac_gym.rover.ground_sensors` names).
ESTIMATOR_SENSORS = ("ground_speed", "sinkage")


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
    slip_window: int = 10
    """With the ``ground_speed`` sensor: ticks over which the encoder's distance is
    compared with the sensor's."""
    slip_tolerance: float = 0.05
    """With the ``ground_speed`` sensor: where the two distances over `slip_window`
    differ by at most this fraction, the wheel is not slipping and the encoder's
    displacement (the finer one) is used; beyond it, the sensor's (0: always the
    sensor's)."""
    sinkage_smoothing: int = 9
    """Ticks of sinkage readings averaged (with the ``sinkage`` sensor; 1: none).  The
    readings' noise enters every profile point, and the controller reads slopes over
    5 mm cells, where 1 mm of noise is a slope of 0.2."""
    sinkage_std: float = 0.001
    """The sinkage sensor's noise, m, plus ``sinkage_relative_std`` of the depth (the
    env's `GroundSensorNoise` defaults: what the sensor's datasheet would say)."""
    sinkage_relative_std: float = 0.1
    """The sinkage sensor's noise as a fraction of the depth."""
    sinkage_jump: float = 3.0
    """A reading this many noise σ's from its wheel's average restarts that wheel's
    average: a wheel stepping onto a rigid board or off it changes its sinkage at once,
    and an average over the ticks before would lag it."""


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
        sensors: optional sensors to use, from `ESTIMATOR_SENSORS` (the env must
            have been made with them: ``gym.make(..., extra_sensors=...)``).
        dt: the control period, s (needed with ``ground_speed``).
    """

    def __init__(
        self,
        kinematics: SuspensionKinematics,
        wheel_radius: float,
        obs_slices: dict[str, slice],
        suspension_names: list[str],
        params: SMACParams | None = None,
        max_roll: float | None = None,
        sensors: tuple[str, ...] = (),
        dt: float | None = None,
    ) -> None:
        unknown = [name for name in sensors if name not in ESTIMATOR_SENSORS]
        if unknown:
            raise ValueError(f"unknown estimator sensors {unknown}; valid: "
                             f"{', '.join(ESTIMATOR_SENSORS)}")
        missing = [name for name in sensors if name not in obs_slices]
        if missing:
            raise ValueError(f"the observation has no {', '.join(missing)} readings: make the "
                             f"env with gym.make(..., extra_sensors={tuple(sensors)!r})")
        if "ground_speed" in sensors and not (dt is not None and dt > 0):
            raise ValueError("the ground_speed sensor needs the control period dt > 0")
        self.sensors = tuple(name for name in ESTIMATOR_SENSORS if name in sensors)
        self.dt = dt
        self._ground_speed = (obs_slices["ground_speed"].start,
                              obs_slices["ground_speed_quality"].start
                              ) if "ground_speed" in sensors else None
        self._sinkage_readings: list[list[deque[float]]] = []  # per side, per wheel
        self._distances: list[deque[tuple[float, float]]] = []
        self._sensor_height0 = 1.0
        self._had_attitude = False
        self._sinkage_index = [[obs_slices["sinkage"].start + WHEEL_ORDER.index(f"{p}_{s}")
                                for p in ("front", "middle", "rear")] for s in SIDES
                               ] if "sinkage" in sensors else None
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
        self._middle = [(0.0, 0.0)] * len(SIDES)  # middle wheel centre from the body, m
        #: Each side's sensed (front, middle, rear) sinkage, m (zeros without the sensor).
        self.sinkage = [(0.0, 0.0, 0.0)] * len(SIDES)
        #: What the last `update` (or `reset`) dropped: ``"attitude"`` (pitch or a
        #: suspension angle) and/or ``"encoder_left"``, ``"encoder_right"``; with the
        #: optional sensors, ``"ground_speed_left"``/``"_right"`` (a tick not tracked or
        #: not plausible: the encoder stood in) and ``"sinkage"``; empty if nothing.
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

    def _calibrated(self, pitch: float, angles: list[float]) -> tuple[float, list[float]]:
        """Pitch and suspension angles as read, less their readings on the flat start, rad."""
        return pitch - self._zero_pitch, [a - zero for a, zero in zip(angles, self._zero_angles,
                                                                      strict=True)]

    def _measure(self, pitch: float, angles: list[float]
                 ) -> tuple[dict[str, tuple[Vec2, Vec2]], list[float]]:
        """Δf, Δb per side, and the pitch of each middle wheel's carrier link (rad), from
        calibrated readings."""
        carrier = [self.kinematics.carrier_pitch(pitch, angles, side, "middle") for side in SIDES]
        return self.kinematics.offsets(pitch, angles), carrier

    def _middle_from_body(self, pitch: float, angles: list[float]) -> list[Vec2]:
        """Each middle wheel centre relative to the body origin, world-aligned (x, z), m,
        from calibrated readings."""
        return [self.kinematics.wheel_centre(pitch, angles, side, "middle") for side in SIDES]

    def _ground_speed_reading(self, observation: NDArray, pitch: float) -> float | None:
        """The body's speed along its x axis from the ground-speed sensor this tick, m/s,
        its h₀/h scale undone; None where the sensor did not track or read something
        impossible (the encoder's displacement stands in)."""
        assert self._ground_speed is not None and self.dt is not None
        speed_index, quality_index = self._ground_speed
        speed = float(observation[speed_index])
        if not float(observation[quality_index]) >= 0.5 or not (
                abs(speed) * self.dt <= self.max_roll):
            return None  # NaN fails the comparisons too
        return speed * self._sensor_height(pitch) / self._sensor_height0

    def _ground_distance(self, speed: float, k: int, slope: float, pitch: float,
                         middle_before: Vec2) -> float | None:
        """Side ``k``'s middle-wheel Δx this tick from the body's speed along its x axis
        (m/s), m: Δx·(1, s)·e = v·Δt + e·Δr; None on a path too steep for the body."""
        assert self.dt is not None
        ex, ez = math.cos(pitch), -math.sin(pitch)
        (mx, mz), (bx, bz) = self._middle[k], middle_before
        along = ex + slope * ez  # (1, s)·e = cos θ − s·sin θ
        if along < 0.5:  # a path steeper than the body by 60°: no sound reading of it
            return None
        return (speed * self.dt + ex * (mx - bx) + ez * (mz - bz)) / along

    def _sensor_height(self, pitch: float) -> float:
        """The ground-speed sensor's height above the ground, from the map, m: the body
        origin (the left middle wheel less its offset) above the left profile under it
        less a wheel radius, along the body's down axis (at least 1 cm); the sensor looks
        at the left track.  It reads the ground's motion scaled by h₀/h; this undoes it."""
        x_middle = self.position("left")
        profile = self.profiles["left"]
        mx, mz = self._middle[0]
        body_z = profile.height(x_middle) - self.sinkage[0][1] - mz
        ground = profile.height(x_middle - mx) - self.wheel_radius
        return max((body_z - ground) / max(math.cos(pitch), 0.1), 0.01)

    def _slipping(self, k: int, rolled: float, measured: float) -> bool:
        """Whether side ``k``'s encoder distance differs from the ground sensor's over the
        last `SMACParams.slip_window` tracked ticks by more than the tolerance (a slipping
        wheel overstates it; a frozen encoder understates it)."""
        window = self._distances[k]
        window.append((rolled, measured))
        encoder = sum(w[0] for w in window)
        ground = sum(w[1] for w in window)
        return not abs(encoder - ground) <= self.params.slip_tolerance * abs(encoder)

    def _read_sinkage(self, observation: NDArray) -> bool:
        """Average in the sinkage readings where all of a side's are plausible, wheel by
        wheel; False if any side's were dropped (that side keeps its averages)."""
        assert self._sinkage_index is not None
        p = self.params
        good = True
        for k, indices in enumerate(self._sinkage_index):
            depths = [float(observation[i]) for i in indices]
            if not all(abs(d) <= MAX_SINKAGE for d in depths):  # NaN fails it too
                good = False
                continue
            averages = []
            for depth, mean, readings in zip(depths, self.sinkage[k], self._sinkage_readings[k],
                                             strict=True):
                sigma = p.sinkage_std + p.sinkage_relative_std * abs(mean)
                if abs(depth - mean) > p.sinkage_jump * sigma:
                    readings.clear()
                readings.append(depth)
                averages.append(sum(readings) / len(readings))
            self.sinkage[k] = (averages[0], averages[1], averages[2])
        return good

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
        calibrated = self._calibrated(*(attitude or (0.0, zeros)))
        self.offsets, self._carrier = self._measure(*calibrated)
        if self._ground_speed is not None:
            self._middle = self._middle_from_body(*calibrated)
            self._distances = [deque(maxlen=max(1, p.slip_window)) for _ in SIDES]
        self.sinkage = [(0.0, 0.0, 0.0)] * len(SIDES)
        if self._sinkage_index is not None:
            self._sinkage_readings = [[deque(maxlen=max(1, p.sinkage_smoothing))
                                       for _ in range(3)] for _ in SIDES]
            if not self._read_sinkage(observation):
                self.dropped += ("sinkage",)
            for k, side in enumerate(SIDES):  # the map is the surface: raise it by the sinkage
                profile = self.profiles[side]
                self.profiles[side] = TerrainProfile(profile.x0, profile.z + self.sinkage[k][1],
                                                     p.cell)
        if self._ground_speed is not None:  # the height its scale is calibrated at
            self._sensor_height0 = self._sensor_height(0.0)
        self._had_attitude = attitude is not None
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
        attitude = self._attitude(observation)
        dropped: tuple[str, ...] = () if attitude else ("attitude",)
        calibrated = self._calibrated(*attitude) if attitude else None
        if calibrated:
            self.offsets, carrier = self._measure(*calibrated)
        else:  # the suspension as last seen: the tick is a motion prediction only
            carrier = self._carrier
        middle_before = self._middle
        if self._sinkage_index is not None and not self._read_sinkage(observation):
            dropped += ("sinkage",)
        speed = None
        if self._ground_speed is not None and calibrated:
            self._middle = self._middle_from_body(*calibrated)
            pitch = calibrated[0]
            # Δr spans one tick only after a tick whose attitude was read
            speed = self._ground_speed_reading(observation, pitch) if self._had_attitude else None
        for k, side in enumerate(SIDES):
            rolled = self._roll(k, float(observation[self._middle_encoder[k]]), carrier[k],
                                self._carrier[k])
            if rolled is None:  # the motion model's guess: as the last good tick
                dropped += (f"encoder_{side}",)
                rolled = self._rolled[k]
                self._guessed[k] += rolled
            else:
                self._rolled[k] = rolled
            slope = self.profiles[side].slope(self.position(side))
            rolled_dx = rolled / math.sqrt(1.0 + slope * slope)
            measured = None if speed is None else self._ground_distance(
                speed, k, slope, pitch, middle_before[k])
            if measured is None:
                if self._ground_speed is not None:
                    dropped += (f"ground_speed_{side}",)
                self._predict(side, rolled_dx, measured=False)
            elif self._slipping(k, rolled_dx, measured):
                self._predict(side, measured, measured=True)
            else:
                self._predict(side, rolled_dx, measured=False)
            if not attitude:
                continue
            front, rear = self.offsets[side]
            if self._sinkage_index is not None:  # heights of wheels resting on the surface
                sunk_front, sunk_middle, sunk_rear = self.sinkage[k]
                front = (front[0], front[1] + sunk_front - sunk_middle)
                rear = (rear[0], rear[1] + sunk_rear - sunk_middle)
            self._correct(side, front, rear)
        self._carrier = carrier
        self._had_attitude = attitude is not None
        self.dropped = dropped

    def _predict(self, side: str, distance: float, measured: bool) -> None:
        """The motion update of ``side`` for a middle-wheel Δx of ``distance``, m
        (``measured``: by the ground-speed sensor, not rolled by the encoder)."""
        self.localizers[side].predict(distance, measured=measured)

    def _correct(self, side: str, front: Vec2, rear: Vec2) -> None:
        """The measurement update of ``side`` with Δf and Δb (m), then the profile's new point."""
        p = self.params
        profile, localizer = self.profiles[side], self.localizers[side]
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

    def position(self, side: str) -> float:
        """The middle wheel's estimated x̂ (the belief's maximum), m."""
        return self.localizers[side].map

    def belief(self, side: str) -> tuple[NDArray, NDArray]:
        """The localization belief of ``side``: (cell x in m, probabilities)."""
        localizer = self.localizers[side]
        return localizer.grid, localizer.belief.copy()

    def front_position(self, side: str) -> float:
        """The front wheel's estimated x, m: x̂ + Δf_x."""
        return self.position(side) + self.offsets[side][0][0]
