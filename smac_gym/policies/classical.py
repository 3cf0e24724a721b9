"""The classical wheel-speed policies: uniform speed, SMAC and the oracle.

Each implements `smac_gym.policies.base.Policy` (SB3's ``predict``; an episode
begins on the first call and wherever ``episode_start`` is true).
"""

from __future__ import annotations

from collections.abc import Sequence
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
from smac_gym.rover.geometry import SIDES, WHEEL_ORDER, side_wheels
from smac_gym.rover.kinematics import PlanarKinematics
from smac_gym.smac.controller import WheelSpeedController
from smac_gym.smac.estimator import SMACEstimator, SMACParams
from smac_gym.smac.joint import JointEstimator
from smac_gym.smac.terrain_profile import TerrainProfile

#: An encoder step beyond this many times what the wheel can roll in a tick is a bad reading.
MAX_ROLL_FACTOR = 3.0
#: SMAC's estimators by name.
ESTIMATORS: dict[str, type[SMACEstimator]] = {"grid": SMACEstimator, "joint": JointEstimator}


class UniformSpeedPolicy:
    """Every wheel at ``target_speed / r``: the baseline that ignores the terrain.

    Args:
        env: the environment (or a wrapper of it); its ``target_speed``, wheel
            radius and ω_max set the command.
        speed: forward speed, m/s; defaults to the environment's target speed.
    """

    def __init__(self, env: gym.Env, speed: float | None = None) -> None:
        rover = rover_env(env)
        speed = rover.target_speed if speed is None else speed
        omega = speed / rover.geometry.wheel_radius
        command = omega / rover.max_wheel_speed
        if not 0.0 < command <= 1.0:
            raise ValueError(f"speed {speed} m/s is outside the wheels' range")
        self.action = np.full(len(WHEEL_ORDER), command, dtype=np.float32)

    def predict(
        self,
        observation: NDArray[np.float32],
        state: Any = None,
        episode_start: NDArray[np.bool_] | bool | None = None,
        deterministic: bool = False,
    ) -> tuple[NDArray[np.float32], Any]:
        """The uniform command; batched (2-D) observations give one row per env."""
        observation = np.asarray(observation)
        if observation.ndim == 2:
            return np.tile(self.action, (observation.shape[0], 1)), state
        return self.action.copy(), state


class _SpeedControllerPolicy(HoldsEnv):
    """Shared part of SMAC and the oracle: the per-side controller turned into an action."""

    def __init__(self, env: gym.Env, speed: float | None, deadband: float = 0.0) -> None:
        self.env = env
        self.deadband = deadband
        self.rover = rover = rover_env(env)
        self.speed = rover.target_speed if speed is None else speed
        self.kinematics = PlanarKinematics(rover.geometry)
        self.controller = WheelSpeedController(
            self.kinematics.links, rover.geometry.wheel_radius,
            rover.max_wheel_speed)
        self._in_episode = False
        self._observation_shape = rover.observation_space.shape
        self.last_command = np.zeros(len(WHEEL_ORDER))
        # where the controller's (front, middle, rear) of each side go in WHEEL_ORDER
        self._wheel_index = {side: side_wheels(side) for side in SIDES}

    def _action(self, profiles: dict[str, TerrainProfile], fronts: dict[str, float]) -> NDArray:
        omega = np.zeros(len(WHEEL_ORDER))
        for side in SIDES:
            omega[self._wheel_index[side]] = self.controller.wheel_speeds(
                profiles[side], fronts[side], side, self.speed, self.rover.dt)
        if self.deadband > 0:  # deviations from the nominal speed shrink by the dead-band
            nominal = self.speed / self.rover.geometry.wheel_radius
            deviation = omega - nominal
            omega = nominal + np.sign(deviation) * np.maximum(np.abs(deviation) - self.deadband, 0)
        self.last_command = omega
        return (omega / self.rover.max_wheel_speed).astype(np.float32)

    def _new_episode(self, episode_start: NDArray[np.bool_] | bool | None) -> bool:
        """Whether this call begins an episode: as told, or because none is in progress."""
        return starts_episode(episode_start) or not self._in_episode

    def _single(self, observation: NDArray) -> NDArray:
        return single_observation(observation, self._observation_shape)


class SMACPolicy(_SpeedControllerPolicy):
    """SMAC: profile the terrain and localize from proprioception, then set each wheel's speed.

    It reads only the observation, plus the start pose of each episode (which
    anchors its map in world coordinates): pass ``episode_start=True`` with the
    first observation after each reset (`smac_gym.policies.base`).  It refuses an
    env wrapped in an observation-changing wrapper and observations of another
    shape (`smac_gym.policies.base.check_raw_observation` lists the wrappers
    that are fine).  Keyword arguments are the
    `SMACParams` fields (grid step, window, σ's, slip probability).

    Args:
        env: the environment (or a wrapper of it).
        speed: desired front-wheel speed along the path, m/s (default: the
            environment's target speed).
        deadband: rad/s; each wheel's deviation from the nominal speed shrinks by
            this much (ours, not the paper's).  Sensor noise reaches the commands
            through the profile's slopes as deviations of a few hundredths of a
            rad/s, and the wheel servos fight over them, wasting energy
            (``docs/smac.md`` gives the measurement).
        sensors: optional sensors SMAC also reads (the paper's outlook), from
            ``("ground_speed", "sinkage")``: the motion model's displacement from the
            ground-speed sensor, the profile corrected by the sensed sinkage
            (`smac_gym.smac.estimator`).  The env must have them:
            ``gym.make(..., extra_sensors=sensors)``.
        estimator: ``"grid"``, SMAC's Markov filter on the profile built from its
            estimate (`SMACEstimator`), or ``"joint"``, a particle filter over the
            middle wheel's path and the profile together (`JointEstimator`, the
            paper's third hypothesis).
    """

    def __init__(self, env: gym.Env, speed: float | None = None, deadband: float = 0.05,
                 sensors: Sequence[str] = (), estimator: str = "grid", **params: float) -> None:
        if estimator not in ESTIMATORS:
            raise ValueError(f"unknown estimator {estimator!r}; valid: {', '.join(ESTIMATORS)}")
        check_raw_observation(env, "SMACPolicy")
        super().__init__(env, speed, deadband)
        self.params = SMACParams(**params)
        radius = self.rover.geometry.wheel_radius
        self.estimator = ESTIMATORS[estimator](
            self.kinematics, radius, self.rover.obs_slices,
            self.rover.suspension_names, self.params,
            # an encoder step longer than this is impossible: 3x the fastest roll per tick
            max_roll=MAX_ROLL_FACTOR * self.rover.max_wheel_speed * self.rover.dt * radius,
            sensors=tuple(sensors), dt=self.rover.dt)

    def reset(self, observation: NDArray) -> None:
        """Start a new episode from its first observation (the env's start pose anchors it)."""
        self._in_episode = True
        self.controller.reset()
        x, _, z = self.rover.start_pose["position"]
        self.estimator.reset(self._single(observation), float(x), float(z))

    def predict(
        self,
        observation: NDArray[np.float32],
        state: Any = None,
        episode_start: NDArray[np.bool_] | bool | None = None,
        deterministic: bool = False,
    ) -> tuple[NDArray[np.float32], Any]:
        """Update the estimate with ``observation`` and return the wheel-speed action."""
        if self._new_episode(episode_start):
            self.reset(observation)
        else:
            self.estimator.update(self._single(observation))
        return self.act(), state

    def act(self) -> NDArray[np.float32]:
        """The controller's action for the current estimate (no estimator update)."""
        fronts = {side: self.estimator.front_position(side) for side in SIDES}
        return self._action(self.estimator.profiles, fronts)

    def estimated_profile(self, side: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The profiled wheel-centre path of ``side`` in world coordinates: (x, z), m."""
        profile = self.estimator.profiles[side]
        return profile.x, profile.z

    def position_estimate(self, side: str) -> float:
        """The middle wheel's estimated x on ``side``, m."""
        return self.estimator.position(side)

    def belief(self, side: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The localization belief of ``side``: (grid x in m, probabilities)."""
        return self.estimator.belief(side)

    def estimates(self) -> Estimates:
        """The wheel centres, profiles and beliefs of the current estimate (`Estimating`)."""
        centres = np.empty((len(WHEEL_ORDER), 2))
        for k, side in enumerate(SIDES):
            x = self.estimator.position(side)
            # the profile is the wheel-centre path, over the surface where sinkage is sensed
            z = self.estimator.profiles[side].height(x) - self.estimator.sinkage[k][1]
            (fx, fz), (bx, bz) = self.estimator.offsets[side]
            centres[side_wheels(side)] = [[x + fx, z + fz], [x, z], [x + bx, z + bz]]
        profiles = {side: self.estimated_profile(side) for side in SIDES}
        return Estimates(wheel_centres=centres,
                         profiles={side: (x.copy(), z.copy()) for side, (x, z) in profiles.items()},
                         beliefs={side: self.belief(side) for side in SIDES})


class OracleSpeedPolicy(_SpeedControllerPolicy):
    """The SMAC controller fed the truth: the terrain's true wheel-centre paths and the
    true front wheel positions (`RoverEnv.ground_truth`).  The upper bound of what terrain
    knowledge can buy with this controller.

    Args:
        env: the environment (or a wrapper of it).
        speed: desired front-wheel speed along the path, m/s.
    """

    def __init__(self, env: gym.Env, speed: float | None = None) -> None:
        super().__init__(env, speed)
        self._terrain: object = None
        self.paths: dict[str, TerrainProfile] = {}
        self._front = [WHEEL_ORDER.index(f"front_{side}") for side in SIDES]

    def predict(
        self,
        observation: NDArray[np.float32],
        state: Any = None,
        episode_start: NDArray[np.bool_] | bool | None = None,
        deterministic: bool = False,
    ) -> tuple[NDArray[np.float32], Any]:
        """The controller's action from the true paths and wheel positions."""
        terrain = self.rover.terrain
        if terrain is not self._terrain:
            radius = self.rover.geometry.wheel_radius
            self.paths = {side: TerrainProfile.from_samples(*terrain.wheel_centre_path(radius,
                                                                                        side))
                          for side in SIDES}
            self._terrain = terrain
        if self._new_episode(episode_start):
            self._in_episode = True
            self.controller.reset()
        centres = self.rover.ground_truth().wheel_centres
        fronts = {side: float(centres[k, 0]) for side, k in zip(SIDES, self._front, strict=True)}
        return self._action(self.paths, fronts), state
