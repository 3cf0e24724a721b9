"""Gymnasium wrappers."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from smac_gym.geometry import SIDES
from smac_gym.policies import SMACPolicy


class SMACInfo(gym.Wrapper):
    """Runs the SMAC estimator alongside any policy and adds its estimates to ``info``.

    ``info["smac"]`` holds, per side, the middle wheel's estimated x
    (``position``, m), the belief's spread (``position_std``, m), the estimated
    front wheel x (``front_position``, m), and ``command``: the wheel speeds
    SMAC would command (rad/s, in `WHEEL_ORDER`) — features for a learned
    policy, or a baseline for a residual one.  Keyword arguments go to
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
        }
        return info

    def reset(self, **kwargs: Any) -> tuple[NDArray, dict[str, Any]]:
        observation, info = self.env.reset(**kwargs)
        return observation, self._report(info, observation, start=True)

    def step(self, action: NDArray) -> tuple[NDArray, float, bool, bool, dict[str, Any]]:
        observation, reward, terminated, truncated, info = self.env.step(action)
        return observation, reward, terminated, truncated, self._report(info, observation, False)
