"""Classical wheel-speed policies with stable-baselines3's ``predict`` interface.

Every policy here implements
``predict(observation, state=None, episode_start=None, deterministic=False)
-> (action, state)``, so one evaluation loop serves classical and learned
policies alike.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from smac_gym.geometry import WHEEL_ORDER


class UniformSpeedPolicy:
    """Every wheel at ``target_speed / r``: the baseline that ignores the terrain.

    Args:
        env: the environment (or a wrapper of it); its ``target_speed``, wheel
            radius and ω_max set the command.
        speed: forward speed, m/s; defaults to the environment's target speed.
    """

    def __init__(self, env: gym.Env, speed: float | None = None) -> None:
        rover = env.unwrapped
        speed = rover.target_speed if speed is None else speed  # type: ignore[attr-defined]
        omega = speed / rover.geometry.wheel_radius  # type: ignore[attr-defined]
        command = omega / rover.max_wheel_speed  # type: ignore[attr-defined]
        if not 0.0 < command <= 1.0:
            raise ValueError(f"speed {speed} m/s is outside the wheels' range")
        self.action = np.full(len(WHEEL_ORDER), command, dtype=np.float32)

    def predict(
        self,
        observation: NDArray[np.float32],
        state: Any = None,
        episode_start: NDArray[np.bool_] | None = None,
        deterministic: bool = False,
    ) -> tuple[NDArray[np.float32], Any]:
        """The uniform command; batched (2-D) observations give one row per env."""
        observation = np.asarray(observation)
        if observation.ndim == 2:
            return np.tile(self.action, (observation.shape[0], 1)), state
        return self.action.copy(), state
