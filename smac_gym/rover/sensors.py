"""Proprioceptive sensors and their noise: IMU, suspension angle sensors, wheel encoders.

Every reading is the true value plus a per-episode bias plus white Gaussian
noise, then quantized to the sensor's resolution.  ``scale`` (the environment's
``sensor_noise``) multiplies every standard deviation; ``scale = 0`` gives exact
readings (no bias, no noise, no quantization).  Biases are drawn at reset and
every draw comes from the generator passed in (the environment's ``np_random``).

Defaults at ``scale = 1`` (one standard deviation):

=============================  ==========  ==========  ==============================
reading                        white       bias        resolution
=============================  ==========  ==========  ==============================
IMU roll, pitch (AHRS)         0.05°       0.2°        —
IMU angular rate               0.005 rad/s 0.002 rad/s —
IMU linear acceleration        0.05 m/s²   0.05 m/s²   —
suspension angles              0.05°       0.1°        12-bit absolute (0.088°)
wheel encoder angle            —           —           4096 counts per wheel turn
=============================  ==========  ==========  ==============================

The IMU's linear acceleration is the specific force (gravity included) in the
body frame, from the body's velocity change over the control period; its
angular rate is the body-frame rate at the end of the period.  Wheel speed is
the encoder count difference over the control period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import NDArray

from smac_gym.rover.checks import real
from smac_gym.rover.state import GRAVITY, RoverState

#: The range of a plausible pitch reading (an AHRS gives ±90°) and suspension angle
#: reading (rad): the estimators drop a reading beyond them as impossible.
MAX_PITCH = math.pi / 2
MAX_JOINT_ANGLE = math.pi
#: The largest noise σ a `NoiseModel` takes (rad, rad/s or m/s²), and the largest
#: ``sensor_noise`` scale: their product stays far inside float32's range.
MAX_NOISE_STD = 1e3
MAX_NOISE_SCALE = 1e3


@dataclass(frozen=True)
class NoiseModel:
    """Sensor noise at ``scale = 1``.  Angles in rad, rates in rad/s, accelerations in m/s²."""

    attitude_std: float = np.radians(0.05)
    attitude_bias_std: float = np.radians(0.2)
    gyro_std: float = 0.005
    gyro_bias_std: float = 0.002
    accel_std: float = 0.05
    accel_bias_std: float = 0.05
    joint_angle_std: float = np.radians(0.05)
    joint_angle_bias_std: float = np.radians(0.1)
    joint_angle_resolution: float = 2 * np.pi / 4096
    encoder_resolution: float = 2 * np.pi / 4096

    def __post_init__(self) -> None:
        # σ's ≥ 0, resolutions > 0: a NaN or a zero would give NaN readings; σ's up to
        # MAX_NOISE_STD and resolutions up to a turn: far larger ones overflow the float32
        # observation to inf, and mean nothing as a sensor
        for f in fields(self):
            resolution = f.name.endswith("resolution")
            object.__setattr__(self, f.name, real(
                f"NoiseModel.{f.name}", getattr(self, f.name), 0.0,
                2 * np.pi if resolution else MAX_NOISE_STD, low_open=resolution))


def roll_pitch(rotation: NDArray[np.float64]) -> tuple[float, float]:
    """Roll and pitch (rad) of a body-to-world rotation R = Rz(yaw) Ry(pitch) Rx(roll).

    Pitch is positive nose down (rotation about +y, with y to the left).
    """
    return math.atan2(rotation[2, 1], rotation[2, 2]), math.asin(
        min(1.0, max(-1.0, -rotation[2, 0]))
    )


def _quantize(value: NDArray[np.float64], resolution: float) -> NDArray[np.float64]:
    return np.rint(value / resolution) * resolution


class Sensors:
    """The rover's sensor suite: turns ground truth into noisy readings.

    Args:
        n_joints: number of suspension angle sensors.
        dt: control period, s (for the encoder speed and the accelerometer).
        scale: multiplies every noise figure of ``noise``; 0 = exact readings.
        noise: the noise model at scale 1.
        gravity: the gravitational acceleration the accelerometer feels at rest, m/s².
    """

    def __init__(
        self, n_joints: int, dt: float, scale: float = 1.0, noise: NoiseModel | None = None,
        gravity: float = GRAVITY,
    ) -> None:
        scale = real("sensor_noise", scale, 0.0, MAX_NOISE_SCALE, low_open=False)
        self.gravity = gravity
        self.n_joints = n_joints
        self.dt = dt
        self.scale = float(scale)
        self.noise = n = noise or NoiseModel()
        # One vector for the analog readings: roll, pitch | rate (3) | force (3) | joints.
        sizes = (2, 3, 3, n_joints)
        self._white_std = scale * np.repeat(
            [n.attitude_std, n.gyro_std, n.accel_std, n.joint_angle_std], sizes)
        self._bias_std = scale * np.repeat(
            [n.attitude_bias_std, n.gyro_bias_std, n.accel_bias_std, n.joint_angle_bias_std], sizes)
        self._bias = np.zeros(len(self._bias_std))
        self._previous_velocity = np.zeros(3)
        self._previous_counts = np.zeros(6)

    def reset(self, state: RoverState, rng: np.random.Generator) -> dict[str, NDArray]:
        """Draw this episode's biases and return the first readings."""
        self._bias = rng.standard_normal(len(self._bias_std)) * self._bias_std
        self._previous_velocity = state.base_linear_velocity.copy()
        self._previous_counts = self._encoder(state.wheel_angles)
        return self.read(state, rng)

    def _encoder(self, angles: NDArray[np.float64]) -> NDArray[np.float64]:
        return _quantize(angles, self.noise.encoder_resolution) if self.scale > 0 else angles.copy()

    def read(self, state: RoverState, rng: np.random.Generator) -> dict[str, NDArray]:
        """Readings at the end of a control period, by name (SI units)."""
        rotation = state.rotation
        acceleration = (state.base_linear_velocity - self._previous_velocity) / self.dt
        acceleration[2] += self.gravity
        analog = np.concatenate([
            roll_pitch(rotation),
            rotation.T @ state.base_angular_velocity,
            rotation.T @ acceleration,  # specific force, body frame
            state.suspension_angles,
        ])
        counts = self._encoder(state.wheel_angles)
        speeds = (counts - self._previous_counts) / self.dt
        self._previous_velocity = state.base_linear_velocity
        self._previous_counts = counts
        if self.scale > 0:
            analog += self._bias + rng.standard_normal(len(analog)) * self._white_std
            analog[8:] = _quantize(analog[8:], self.noise.joint_angle_resolution)
        return {
            "imu_roll": analog[0:1],
            "imu_pitch": analog[1:2],
            "imu_angular_velocity": analog[2:5],
            "imu_linear_acceleration": analog[5:8],
            "suspension_angles": analog[8:],
            "wheel_angle": counts,
            "wheel_speed": speeds,
        }
