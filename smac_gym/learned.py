"""Learned wheel-speed policies (stable-baselines3 models) behind the baselines' ``predict``.

A trained model is a folder written by ``agents/train.py``::

    model.zip          the SB3 model (PPO or SAC)
    vecnormalize.pkl   the observation normalisation statistics (SB3 ``VecNormalize``)
    config.yml         the resolved configuration (algo, env id, env kwargs, frame_stack, ...)
    run.json           command line, versions, hardware, wall time, steps

`LearnedPolicy` drives one environment, like `smac_gym.policies.SMACPolicy`:
it normalises each observation with the training statistics, keeps the last
``frame_stack`` normalised observations exactly as SB3's ``VecFrameStack``
does (oldest first, zeros before the first), and asks the model for the
action.  Requires the ``rl`` extra (stable-baselines3, torch, PyYAML).
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from smac_gym.geometry import WHEEL_ORDER
from smac_gym.wrappers import RESIDUAL_BASES, residual_command

#: SB3 algorithms a model folder may hold, by the name used in config.yml.
ALGOS = ("ppo", "sac")


def algorithm(name: str) -> Any:
    """The SB3 class of an algorithm named in `ALGOS` (imported on demand: the ``rl`` extra)."""
    from stable_baselines3 import PPO, SAC

    if name not in ALGOS:
        raise ValueError(f"unknown algorithm {name!r}; valid: {', '.join(ALGOS)}")
    return {"ppo": PPO, "sac": SAC}[name]


def load_config(folder: str | Path) -> dict[str, Any]:
    """The resolved training configuration saved beside a model (``config.yml``)."""
    import yaml

    path = Path(folder) / "config.yml"
    if not path.is_file():
        raise FileNotFoundError(f"no trained model in {folder}: {path.name} is missing "
                                "(train one with agents/train.py)")
    return yaml.safe_load(path.read_text())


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
        env: the environment it drives (or a wrapper of it); used to tell when a
            new episode starts.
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
        self.rover = env.unwrapped
        self.model = model
        self.normalizer = normalizer
        self.frame_stack = frame_stack
        self._dim = env.observation_space.shape[0]  # type: ignore[index]
        self._stack = ObservationStack(self._dim, frame_stack)
        expected = (self._dim * frame_stack,)
        if model.observation_space.shape != expected:
            raise ValueError(f"the model observes {model.observation_space.shape}, this env with "
                             f"frame_stack={frame_stack} gives {expected}")
        self._episode: object = None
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
        config = load_config(folder)
        model = algorithm(config["algo"]).load(folder / "model.zip", device=device)
        normalizer = ObservationNormalizer.load(folder / "vecnormalize.pkl")
        return cls(env, model, normalizer, int(config.get("frame_stack", 1)),
                   config.get("residual"))

    def predict(
        self,
        observation: NDArray[np.float32],
        state: Any = None,
        episode_start: NDArray[np.bool_] | None = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], Any]:
        """The model's action for ``observation`` (deterministic by default)."""
        observation = np.asarray(observation)
        if observation.shape != (self._dim,):
            raise ValueError("this policy drives one environment: pass a 1-D observation")
        started = bool(np.any(episode_start)) if episode_start is not None else False
        if started or self._episode is not self.rover.start_pose:  # type: ignore[attr-defined]
            self._episode = self.rover.start_pose  # type: ignore[attr-defined]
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
