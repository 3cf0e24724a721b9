"""Gymnasium wrappers around the rover env: SMAC's estimates in ``info``, residual actions."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from smac_gym.policies.classical import SMACPolicy
from smac_gym.policies.residual import POSITIONS, RESIDUAL_BASES, residual_command
from smac_gym.rover.geometry import SIDES, WHEEL_ORDER


class SMACInfo(gym.Wrapper):
    """Runs the SMAC estimator alongside any policy and adds its estimates to ``info``.

    ``info["smac"]`` holds, per side, the middle wheel's estimated x
    (``position``, m), the belief's spread (``position_std``, m), the estimated
    front wheel x (``front_position``, m), and ``command``: the wheel speeds
    SMAC would command (rad/s, in `WHEEL_ORDER`) — features for a learned
    policy, or a baseline for a residual one — and ``dropped``: the readings
    this tick's update dropped as impossible (`smac_gym.smac.estimator`).  Keyword arguments go to
    `SMACPolicy` (its `SMACParams`).
    """

    def __init__(self, env: gym.Env, **params: Any) -> None:
        super().__init__(env)
        self.smac = SMACPolicy(env, **params)

    def _report(self, info: dict[str, Any], observation: NDArray, start: bool) -> dict[str, Any]:
        self.smac.predict(observation, episode_start=np.array([start]))
        estimator = self.smac.estimator
        info["smac"] = {
            "position": {side: estimator.position(side) for side in SIDES},
            "position_std": {side: estimator.localizers[side].std for side in SIDES},
            "front_position": {side: estimator.front_position(side) for side in SIDES},
            "command": self.smac.last_command.copy(),
            "dropped": estimator.dropped,
        }
        return info

    def reset(self, **kwargs: Any) -> tuple[NDArray, dict[str, Any]]:
        observation, info = self.env.reset(**kwargs)
        return observation, self._report(info, observation, start=True)

    def step(self, action: NDArray) -> tuple[NDArray, float, bool, bool, dict[str, Any]]:
        observation, reward, terminated, truncated, info = self.env.step(action)
        return observation, reward, terminated, truncated, self._report(info, observation, False)


class ResidualSpeedAction(gym.Wrapper):
    """The agent's action corrects a base policy's wheel speeds.

    The env receives ``clip(base + scale · action, −1, 1)``, where ``base`` is
    the action of ``UniformSpeedPolicy`` (every wheel at the target speed) or
    ``SMACPolicy`` for the current observation.  A zero action reproduces the
    base policy, so a learner starts from it instead of from standing still.

    Args:
        env: the rover environment.
        base: ``"uniform"`` or ``"smac"``.
        scale: the largest correction, in fractions of ω_max (0.5 = 2 rad/s).
        deadband: residuals smaller than this leave the base speed unchanged
            (see `residual_command`).
        symmetric: the action is ``Box(-1, 1, (3,))``, one correction per wheel
            position (front, middle, rear) for both sides: on courses that are
            the same under both sides the rover then stays symmetric.
        zero_mean: each side's corrections sum to zero (see `residual_command`).
    """

    def __init__(self, env: gym.Env, base: str = "uniform", scale: float = 0.5,
                 deadband: float = 0.0, symmetric: bool = False,
                 zero_mean: bool = False) -> None:
        super().__init__(env)
        if base not in RESIDUAL_BASES:
            raise ValueError(f"unknown base policy {base!r}; valid: {', '.join(RESIDUAL_BASES)}")
        if not 0 < scale <= 2:
            raise ValueError("scale must be in (0, 2]")
        if not 0 <= deadband < 1:
            raise ValueError("deadband must be in [0, 1)")
        self.base = RESIDUAL_BASES[base](env)
        #: `residual_command`'s keyword arguments, as `LearnedPolicy` replays them.
        self.correction = {"scale": float(scale), "deadband": float(deadband),
                           "symmetric": bool(symmetric), "zero_mean": bool(zero_mean)}
        size = len(POSITIONS) if symmetric else len(WHEEL_ORDER)
        self.action_space = spaces.Box(-1.0, 1.0, (size,), np.float32)
        self._base_action = np.zeros(len(WHEEL_ORDER), dtype=np.float32)

    def reset(self, **kwargs: Any) -> tuple[NDArray, dict[str, Any]]:
        observation, info = self.env.reset(**kwargs)
        self._base_action = self.base.predict(observation, episode_start=np.array([True]))[0]
        return observation, info

    def step(self, action: NDArray) -> tuple[NDArray, float, bool, bool, dict[str, Any]]:
        command = residual_command(self._base_action, action, **self.correction)
        observation, reward, terminated, truncated, info = self.env.step(command)
        self._base_action = self.base.predict(observation)[0]
        return observation, reward, terminated, truncated, info
