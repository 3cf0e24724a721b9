"""Learned wheel-speed policies: a trained model behind the baselines' ``predict``.

A trained model is a folder written by ``agents/train.py``::

    model.zip          the SB3 model (PPO or SAC)
    vecnormalize.pkl   the observation normalisation statistics (SB3 ``VecNormalize``)
    config.yml         the resolved configuration (algo, env id, env kwargs, frame_stack, ...)
    run.json           command line, versions, hardware, wall time, steps

`LearnedPolicy` drives one environment, like `smac_gym.policies.SMACPolicy`:
it normalises each observation with the training statistics, keeps the last
``frame_stack`` normalised observations exactly as SB3's ``VecFrameStack``
does (oldest first, zeros before the first), and asks the model for the
action.  This module needs numpy alone; loading a model folder
(`LearnedPolicy.load`, `load_config`) needs the ``rl`` extra and says how to
install it when it is missing.
"""

from __future__ import annotations

import pickle
from pathlib import Path
from types import ModuleType
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from smac_gym.policies.base import starts_episode
from smac_gym.policies.residual import RESIDUAL_BASES, residual_command
from smac_gym.rover.geometry import WHEEL_ORDER

#: SB3 algorithms a model folder may hold, by the name used in config.yml.
ALGOS = ("ppo", "sac")
#: What to run when the ``rl`` extra is missing.
RL_INSTALL = 'pip install torch==2.13.0 && pip install -e ".[rl]"'
#: The ``rl`` extra's modules that the model loading imports.
RL_MODULES = ("torch", "stable_baselines3", "yaml")


def rl_models() -> ModuleType:
    """`smac_gym.rl.models` (SB3, torch, PyYAML), or an ImportError that says how to install it."""
    try:
        from smac_gym.rl import models
    except ModuleNotFoundError as error:
        if error.name not in RL_MODULES:
            raise
        raise ModuleNotFoundError(f"learned policies need the rl extra ({error.name} is not "
                                  f"installed): {RL_INSTALL}", name=error.name) from error
    return models


def load_config(folder: str | Path) -> dict[str, Any]:
    """The resolved training configuration saved beside a model (``config.yml``)."""
    return rl_models().load_config(folder)


class ObservationNormalizer:
    """SB3 ``VecNormalize``'s observation transform, for one observation at a time.

    ``clip((obs − mean) / sqrt(var + ε), −clip, clip)``; ``mean`` and ``var``
    are the running statistics of the training observations.
    """

    def __init__(self, mean: NDArray, var: NDArray, clip: float, epsilon: float) -> None:
        self.mean = np.asarray(mean, dtype=np.float64)
        self.scale = 1.0 / np.sqrt(np.asarray(var, dtype=np.float64) + epsilon)
        self.clip = float(clip)

    @classmethod
    def identity(cls, dim: int) -> ObservationNormalizer:
        """A normaliser of ``dim``-long observations that changes nothing."""
        return cls(np.zeros(dim), np.ones(dim), np.inf, 0.0)

    @classmethod
    def from_vec_normalize(cls, vec_normalize: Any) -> ObservationNormalizer:
        """From a live (or unpickled) SB3 ``VecNormalize``; copies its current statistics."""
        if not vec_normalize.norm_obs:
            return cls.identity(vec_normalize.observation_space.shape[0])
        rms = vec_normalize.obs_rms
        return cls(rms.mean.copy(), rms.var.copy(), vec_normalize.clip_obs, vec_normalize.epsilon)

    @classmethod
    def load(cls, path: str | Path) -> ObservationNormalizer:
        """From a ``vecnormalize.pkl`` saved by SB3 (a pickle: load only files you trust)."""
        with open(path, "rb") as f:
            return cls.from_vec_normalize(pickle.load(f))

    def __call__(self, observation: NDArray) -> NDArray[np.float32]:
        normalized = np.clip((observation - self.mean) * self.scale, -self.clip, self.clip)
        return normalized.astype(np.float32)


class ObservationStack:
    """The last ``frame_stack`` observations side by side, oldest first, as SB3's ``VecFrameStack``.

    Zeros stand before an episode's first observation.
    """

    def __init__(self, dim: int, frame_stack: int) -> None:
        if frame_stack < 1:
            raise ValueError("frame_stack must be at least 1")
        self.dim = dim
        self.stack = np.zeros(dim * frame_stack, dtype=np.float32)

    def reset(self) -> None:
        """Forget the episode: zeros before the next observation."""
        self.stack[:] = 0.0

    def push(self, observation: NDArray) -> NDArray[np.float32]:
        """Add ``observation`` (already normalised); returns the stack itself (copy to keep)."""
        self.stack = np.roll(self.stack, -self.dim)
        self.stack[-self.dim:] = observation
        return self.stack


class LearnedPolicy:
    """A trained SB3 model as a wheel-speed policy for one environment.

    Args:
        env: the environment it drives (or a wrapper of it): its observation
            size, and the env a residual model's base policy reads.
        model: an SB3 model (``PPO``, ``SAC``) trained on normalised, stacked
            observations.
        normalizer: the training observation statistics.
        frame_stack: how many consecutive observations the model sees.
        residual: if the model was trained through `ResidualSpeedAction`, its
            keyword arguments (``base``, ``scale``, optional ``deadband``,
            ``symmetric`` and ``zero_mean``): the model's action then corrects the base policy's,
            exactly as in training.
    """

    def __init__(self, env: gym.Env, model: Any, normalizer: ObservationNormalizer,
                 frame_stack: int = 1, residual: dict[str, Any] | None = None) -> None:
        self.model = model
        self.normalizer = normalizer
        self.frame_stack = frame_stack
        self._dim = env.observation_space.shape[0]  # type: ignore[index]
        self._stack = ObservationStack(self._dim, frame_stack)
        expected = (self._dim * frame_stack,)
        if model.observation_space.shape != expected:
            raise ValueError(f"the model observes {model.observation_space.shape}, this env with "
                             f"frame_stack={frame_stack} gives {expected}")
        self._in_episode = False
        #: The base policy a residual model corrects (None: the model's action is the command).
        self.base = RESIDUAL_BASES[residual["base"]](env) if residual else None
        #: `residual_command`'s keyword arguments (scale, deadband, symmetric, zero_mean).
        self._correction = {k: v for k, v in (residual or {}).items() if k != "base"}
        #: The base policy's action at the last `predict` (zeros without a base).
        self.base_action = np.zeros(len(WHEEL_ORDER), dtype=np.float32)

    @classmethod
    def load(cls, env: gym.Env, folder: str | Path, device: str = "cpu") -> LearnedPolicy:
        """The model saved in ``folder`` by ``agents/train.py`` (see the module docstring)."""
        folder = Path(folder)
        models = rl_models()
        config = models.load_config(folder)
        model = models.load_model(folder, config["algo"], device)
        normalizer = ObservationNormalizer.load(folder / "vecnormalize.pkl")
        return cls(env, model, normalizer, int(config.get("frame_stack", 1)),
                   config.get("residual"))

    def predict(
        self,
        observation: NDArray[np.float32],
        state: Any = None,
        episode_start: NDArray[np.bool_] | bool | None = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        """The model's action for ``observation`` (deterministic by default).

        An episode begins on the first call and wherever ``episode_start`` is
        true: the frame stack is cleared (`smac_gym.policies.base`).
        """
        observation = np.asarray(observation)
        if observation.shape != (self._dim,):
            raise ValueError("this policy drives one environment: pass a 1-D observation")
        started = starts_episode(episode_start) or not self._in_episode
        if started:
            self._in_episode = True
            self._stack.reset()
        action, _ = self.model.predict(self._stack.push(self.normalizer(observation)),
                                       deterministic=deterministic)
        if self.base is None:
            return np.asarray(action, dtype=np.float32), state
        self.base_action, _ = self.base.predict(observation, episode_start=np.array([started]))
        return residual_command(self.base_action, action, **self._correction), state

    @property
    def model_input(self) -> NDArray[np.float32]:
        """What the model saw at the last `predict`: the normalised, stacked observations."""
        return self._stack.stack.copy()
