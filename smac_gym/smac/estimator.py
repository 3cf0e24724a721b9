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
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from numpy.typing import NDArray

from smac_gym.rover.geometry import SIDES, WHEEL_ORDER
from smac_gym.smac.kinematics import SuspensionKinematics, Vec2
from smac_gym.smac.localization import MarkovLocalizer, sensor_log_likelihood
from smac_gym.smac.terrain_profile import TerrainProfile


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
    estimate lags by p_slip / 2 of the distance driven (measured, localization
    RMSE on the hill, seeds 0–4: 4.0 cm at 0.1, 0.87 cm at 0.02, 0.52 cm at 0.01)."""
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
    """

    def __init__(
        self,
        kinematics: SuspensionKinematics,
        wheel_radius: float,
        obs_slices: dict[str, slice],
        suspension_names: list[str],
        params: SMACParams | None = None,
    ) -> None:
        self.kinematics = kinematics
        self.wheel_radius = wheel_radius
        self.params = params or SMACParams()
        self._pitch = obs_slices["imu_pitch"].start
        self._angles = [obs_slices[name].start for name in suspension_names]
        self._middle_encoder = [obs_slices["wheel_angle"].start + WHEEL_ORDER.index(f"middle_{s}")
                                for s in SIDES]
        self._previous_encoder = [0.0] * len(SIDES)
        self._carrier = [0.0] * len(SIDES)
        self.profiles: dict[str, TerrainProfile] = {}
        self.localizers: dict[str, MarkovLocalizer] = {}
        self.offsets: dict[str, tuple[Vec2, Vec2]] = {}
        self._zero_pitch = 0.0
        self._zero_angles = [0.0] * len(suspension_names)

    def _measure(self, observation: NDArray) -> tuple[dict[str, tuple[Vec2, Vec2]], list[float]]:
        """Δf, Δb per side, and the pitch of each middle wheel's carrier link (rad)."""
        pitch = float(observation[self._pitch]) - self._zero_pitch
        angles = [float(observation[i]) - zero for i, zero in zip(self._angles, self._zero_angles,
                                                                   strict=True)]
        carrier = [self.kinematics.carrier_pitch(pitch, angles, side, "middle") for side in SIDES]
        return self.kinematics.offsets(pitch, angles), carrier

    def reset(self, observation: NDArray, body_x: float, body_z: float) -> None:
        """Start an episode: calibrate on the flat start and lay the flat initial profile.

        Args:
            observation: the first observation of the episode.
            body_x, body_z: the body's start position in world coordinates, m.
        """
        p = self.params
        self._zero_pitch = float(observation[self._pitch])
        self._zero_angles = [float(observation[i]) for i in self._angles]
        self._previous_encoder = [float(observation[i]) for i in self._middle_encoder]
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
        self.offsets, self._carrier = self._measure(observation)
        self._smoothers = {side: LocalLineFit(p.smoothing) for side in SIDES}

    def update(self, observation: NDArray) -> None:
        """One tick of both sides: predict, update, extend the profile."""
        p = self.params
        self.offsets, carrier = self._measure(observation)
        for k, side in enumerate(SIDES):
            profile, localizer = self.profiles[side], self.localizers[side]
            # the arc rolled: the encoder's turn plus the turn of the bogie it is mounted on
            encoder = float(observation[self._middle_encoder[k]])
            rolled = (encoder - self._previous_encoder[k] + carrier[k] - self._carrier[k]) \
                * self.wheel_radius
            self._previous_encoder[k] = encoder
            self._carrier[k] = carrier[k]
            slope = profile.slope(localizer.map)
            localizer.predict(rolled / math.sqrt(1.0 + slope * slope))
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

    def position(self, side: str) -> float:
        """The middle wheel's estimated x̂ (the belief's maximum), m."""
        return self.localizers[side].map

    def front_position(self, side: str) -> float:
        """The front wheel's estimated x, m: x̂ + Δf_x."""
        return self.localizers[side].map + self.offsets[side][0][0]
