"""Gymnasium wrappers."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from smac_gym.geometry import SIDES, WHEEL_ORDER
from smac_gym.policies import SMACPolicy, UniformSpeedPolicy

#: Base policies a residual action can correct.
RESIDUAL_BASES = {"uniform": UniformSpeedPolicy, "smac": SMACPolicy}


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


#: Wheel positions along one side; a symmetric correction has one value per position.
POSITIONS: tuple[str, ...] = tuple(w.removesuffix("_left") for w in WHEEL_ORDER
                                   if w.endswith("_left"))
#: For each wheel in `WHEEL_ORDER`, the index of its position in `POSITIONS`.
_POSITION_OF_WHEEL = [POSITIONS.index(w.rsplit("_", 1)[0]) for w in WHEEL_ORDER]
#: The wheels of each side, as indices into `WHEEL_ORDER`.
_WHEELS_OF_SIDE = [[k for k, w in enumerate(WHEEL_ORDER) if w.endswith(f"_{side}")]
                   for side in SIDES]


def residual_command(base: NDArray, residual: NDArray, scale: float,
                     deadband: float = 0.0, symmetric: bool = False,
                     zero_mean: bool = False) -> NDArray[np.float32]:
    """``clip(base + scale · c, −1, 1)``: a base policy's action corrected.

    Both in the env's action units (fractions of ω_max); ``residual`` in [−1, 1],
    one value per wheel in `WHEEL_ORDER`, or with ``symmetric`` one per position
    in `POSITIONS` (front, middle, rear), applied to the left and the right wheel
    alike.  ``c`` is the residual through a dead-band, rescaled to keep the
    range: ``sign(r) · max(|r| − deadband, 0) / (1 − deadband)``.  The wheel
    servos are stiff: corrections of a few hundredths of a rad/s, as an
    untrained network outputs, make the wheels fight (measured: +25 % energy on
    the step for a freshly initialised policy), and the dead-band keeps them at
    the base speed.

    ``zero_mean``: each side's corrections have their mean subtracted, so the
    mean wheel speed of a side stays the base policy's (up to the clip): the
    correction shares speed out among a side's wheels, as SMAC's terrain ratios
    do, and can neither slow a side down nor steer the rover.  Tried against
    the step's stalled climbs (one front wheel 5 control steps behind the
    other), it does not prevent them (README, "PPO from scratch, and why the step defeated it").
    """
    residual = np.asarray(residual, dtype=np.float32)
    size = len(POSITIONS) if symmetric else len(WHEEL_ORDER)
    if residual.shape != (size,):
        raise ValueError(f"residual action must have shape ({size},), got {residual.shape}")
    if not np.isfinite(residual).all():
        raise ValueError(f"residual action contains NaN or infinite values: {residual}")
    residual = np.clip(residual, -1.0, 1.0)
    if deadband > 0:
        residual = np.sign(residual) * np.maximum(np.abs(residual) - deadband, 0) / (1 - deadband)
    if symmetric:
        residual = residual[_POSITION_OF_WHEEL]
    if zero_mean:
        residual = residual.copy()
        for wheels in _WHEELS_OF_SIDE:
            residual[wheels] -= residual[wheels].mean()
    return np.clip(base + scale * residual, -1.0, 1.0).astype(np.float32)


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


class TrainingInfo(gym.Wrapper):
    """Keeps only the ``info`` entries a learner uses: ``is_success`` and the reward terms.

    Subprocess vector envs pickle ``info`` through a pipe at every step; the
    ground-truth arrays cost more to send than the learner's forward pass.
    """

    KEEP = ("is_success", "reward_terms")

    def step(self, action: NDArray) -> tuple[NDArray, float, bool, bool, dict[str, Any]]:
        observation, reward, terminated, truncated, info = self.env.step(action)
        return observation, reward, terminated, truncated, {k: info[k] for k in self.KEEP}
