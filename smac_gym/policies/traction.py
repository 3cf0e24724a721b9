"""Contact-angle traction control as a policy: no map, no localization.

`ContactAnglePolicy` reads, each control tick, the IMU pitch and pitch rate,
the suspension angles (their rates by differences between ticks) and the wheel
encoders' speeds; `smac_gym.traction.estimator` turns them into each wheel's
contact angle, filtered (`SMOOTHING`, `TREND_GAIN`, `TREND_GATE`), and
`smac_gym.traction.controller` into wheel speeds that let the wheels of each side
move as the rigid suspension allows at the nominal speed.  Readings that cannot be
true (the estimator's rules) never reach the estimate: the estimator holds its last
one, which the filter takes in as that tick's, the controller uses the last good
pitch and suspension angles, and the next good angles are differenced over the ticks
since the last.  `ContactAngleOraclePolicy` runs the
same controller on the env's true contact angles (`RoverEnv.ground_truth`),
pitch and suspension angles: the approach's upper bound.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from smac_gym.policies.base import (
    Estimates,
    HoldsEnv,
    check_raw_observation,
    rover_env,
    single_observation,
    starts_episode,
)
from smac_gym.policies.classical import MAX_ROLL_FACTOR
from smac_gym.rover.geometry import SIDES, WHEEL_ORDER, side_wheels
from smac_gym.rover.kinematics import PlanarKinematics
from smac_gym.rover.sensors import MAX_JOINT_ANGLE, MAX_PITCH
from smac_gym.traction.controller import side_wheel_speeds
from smac_gym.traction.estimator import ContactAngleEstimator
from smac_gym.traction.filter import AlphaBetaFilter

#: The controller's contact angles are each wheel's estimate through an alpha-beta
#: filter (`smac_gym.traction.filter`): a level that moves this share of the way to the
#: estimate each tick (sensor noise reaches the estimate through the differenced
#: suspension angles, and unfiltered it made the wheels fight) ...
SMOOTHING = 0.5
#: ... and a trend, rad per tick, that takes this share of each tick's innovation, so
#: that the level does not lag a slope that changes steadily; the controller uses the
#: level a tick ahead (level + trend), the angle over the tick its commands act on.
TREND_GAIN = 0.1
#: An innovation beyond this, rad (about 6°), is a jump (an edge met, not a slope
#: changing): the trend restarts from zero (the level still takes its share of the
#: innovation, from the prediction).
TREND_GATE = 0.1
#: Ticks in a row whose suspension readings are dropped after which the current angles
#: are taken as the reference for the next rates (a sensor re-zeroed, not a glitch).
RESYNC_TICKS = 5


class _ContactAngleControl(HoldsEnv):
    """Shared part of the estimated and the true contact-angle policies: the controller.

    Args:
        env: the environment (or a wrapper that leaves observations alone).
        speed: nominal forward speed, m/s (default: the environment's target speed).
        deadband: rad/s; each wheel's deviation from the nominal speed shrinks by this much.
    """

    def __init__(self, env: gym.Env, speed: float | None = None, deadband: float = 0.05) -> None:
        check_raw_observation(env, type(self).__name__)
        self.rover = rover = rover_env(env)
        self.speed = rover.target_speed if speed is None else speed
        self.deadband = deadband
        self.kinematics = PlanarKinematics(rover.geometry)
        self._shape = rover.observation_space.shape
        self._index = {side: side_wheels(side) for side in SIDES}
        #: (6,) rad, in `WHEEL_ORDER`: the contact angles the controller used last.
        self.contact_angles = np.zeros(len(WHEEL_ORDER))
        self.last_command = np.zeros(len(WHEEL_ORDER))

    def _action(self, pitch: float, angles: NDArray[np.float64]) -> NDArray[np.float32]:
        """The action that moves each side's wheels as the suspension allows over
        `contact_angles`, at body ``pitch`` (rad) and suspension ``angles`` (rad)."""
        radius = self.rover.geometry.wheel_radius
        omega = np.zeros(len(WHEEL_ORDER))
        for side in SIDES:
            index = self._index[side]
            rims, carriers = side_wheel_speeds(self.kinematics, pitch, angles,
                                               self.contact_angles[index], side, self.speed)
            omega[index] = np.array(rims) / radius - np.array(carriers)
        nominal = self.speed / radius
        deviation = omega - nominal
        omega = nominal + np.sign(deviation) * np.maximum(np.abs(deviation) - self.deadband, 0.0)
        limit = self.rover.max_wheel_speed
        self.last_command = np.clip(omega, -limit, limit)
        return (self.last_command / limit).astype(np.float32)


class ContactAnglePolicy(_ContactAngleControl):
    """Iagnemma & Dubowsky's contact-angle traction control, from the observation alone.

    Args:
        env: the environment (or a wrapper that leaves observations alone).
        speed: nominal forward speed, m/s (default: the environment's target speed).
        deadband: rad/s; each wheel's deviation from the nominal speed shrinks by
            this much, as `SMACPolicy`'s (sensor noise reaches the commands).
    """

    def __init__(self, env: gym.Env, speed: float | None = None, deadband: float = 0.05) -> None:
        super().__init__(env, speed, deadband)
        rover = self.rover
        self.estimator = ContactAngleEstimator(
            rover.geometry, rover.dt,
            # a motor speed beyond this is impossible: 3x the motor's limit, as SMAC's
            max_motor_speed=MAX_ROLL_FACTOR * rover.max_wheel_speed)
        slices = rover.obs_slices
        self._pitch, self._gyro = slices["imu_pitch"], slices["imu_angular_velocity"]
        self._angles = [slices[name] for name in rover.suspension_names]
        self._speeds = slices["wheel_speed"]
        self._started = False
        self._last_angles: NDArray[np.float64] | None = None
        self._last_pitch = 0.0
        self._ticks = 1  # since the last good suspension angles
        self._dropped = 0  # ticks in a row whose suspension readings were dropped
        #: The estimate's filter: the controller's `contact_angles` are its output.
        self.filter = AlphaBetaFilter(len(WHEEL_ORDER), SMOOTHING, TREND_GAIN, TREND_GATE)

    def predict(
        self,
        observation: NDArray[np.float32],
        state: Any = None,
        episode_start: NDArray[np.bool_] | bool | None = None,
        deterministic: bool = False,
    ) -> tuple[NDArray[np.float32], Any]:
        """Estimate the contact angles from ``observation`` and return the wheel-speed action."""
        observation = single_observation(observation, self._shape).astype(np.float64)
        angles = np.array([float(observation[s][0]) for s in self._angles])
        pitch = float(observation[self._pitch][0])
        pitch_rate = float(observation[self._gyro][1])  # body y: positive pitches the nose down
        if starts_episode(episode_start) or not self._started:
            self.reset()
            self._started = True
        if self._last_angles is None:  # nothing to difference yet: still
            rates = np.zeros_like(angles)
        else:
            rates = (angles - self._last_angles) / (self.rover.dt * self._ticks)
        estimate = self.estimator.update(pitch, pitch_rate, angles, rates,
                                         observation[self._speeds])
        dropped = self.estimator.dropped
        if "suspension" in dropped:
            self._ticks += 1
            self._dropped += 1
            if self._dropped >= RESYNC_TICKS and bool(np.all(np.abs(angles) <= MAX_JOINT_ANGLE)):
                self._last_angles, self._ticks, self._dropped = angles, 1, 0
            elif self._last_angles is not None:
                angles = self._last_angles  # the controller's: the last good ones
            else:
                angles = np.zeros_like(angles)  # none yet: the flat-ground pose
        else:
            self._last_angles, self._ticks, self._dropped = angles, 1, 0
        if "attitude" in dropped and not abs(pitch) <= MAX_PITCH:
            pitch = self._last_pitch
        self._last_pitch = pitch
        self.contact_angles[:] = self.filter.update(estimate)
        return self._action(pitch, angles), state

    def estimates(self) -> Estimates:
        """The contact angles the controller used last (`Estimating`)."""
        return Estimates(contact_angles=self.contact_angles.copy())

    def reset(self) -> None:
        """Forget the estimate (level ground), as at power-up; the next call starts afresh."""
        self.estimator.reset()
        self.contact_angles[:] = 0.0
        self.filter.reset()
        self._started = False
        self._last_angles = None
        self._last_pitch, self._ticks, self._dropped = 0.0, 1, 0


class ContactAngleOraclePolicy(_ContactAngleControl):
    """The contact-angle controller fed the truth: the simulator's contact angles
    (`RoverEnv.ground_truth`: which wheels touch from its contact points, the angle
    from the ground under them), body pitch and suspension angles.  A wheel in the air keeps
    its last angle.  The upper bound of what contact angles buy with this controller.

    Args:
        env: the environment (or a wrapper of it).
        speed: nominal forward speed, m/s (default: the environment's target speed).
        deadband: rad/s, as `ContactAnglePolicy`'s.
    """

    def predict(
        self,
        observation: NDArray[np.float32],
        state: Any = None,
        episode_start: NDArray[np.bool_] | bool | None = None,
        deterministic: bool = False,
    ) -> tuple[NDArray[np.float32], Any]:
        """The controller's action from the true contact angles and suspension state."""
        single_observation(observation, self._shape)
        if starts_episode(episode_start):
            self.contact_angles[:] = 0.0
        truth = self.rover.ground_truth()
        touching = np.isfinite(truth.contact_angles)
        self.contact_angles[touching] = truth.contact_angles[touching]
        return self._action(truth.pitch, truth.suspension_angles), state
