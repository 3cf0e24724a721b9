"""Training helpers for learned wheel-speed policies (stable-baselines3), for ``agents/train.py``.

- `load_hyperparams` reads ``agents/hyperparams/<algo>.yml``, a plain YAML
  mapping keyed by env id (no evaluated strings: activation functions are
  named, ``tanh`` or ``relu``);
- `make_vec_env` builds the training vector env: subprocess envs (one per
  core; collecting PPO's rollouts themselves, `smac_gym.rollouts`, or pinned
  to a CPU each, `smac_gym.vec_env`), each on a mix of courses drawn from its
  seeded ``np_random``, ``VecNormalize`` on the observations (and rewards),
  then ``VecFrameStack``;
- `CourseEvalCallback` evaluates the model being trained on fixed, seeded
  courses (the paper's obstacles) with the same `smac_gym.learned.LearnedPolicy`
  and `smac_gym.evaluation.run_episode` as the baseline evaluation, and logs
  return, slip per metre, energy per metre and success to TensorBoard and to
  ``evaluations.json``.

Requires the ``rl`` extra.
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from functools import partial
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
import yaml
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import (
    DummyVecEnv,
    SubprocVecEnv,
    VecEnv,
    VecFrameStack,
    VecNormalize,
)

import smac_gym  # noqa: F401  (registers the environments, also in subprocesses)
from smac_gym.evaluation import run_episode
from smac_gym.imitation import actor_layers
from smac_gym.learned import LearnedPolicy, ObservationNormalizer
from smac_gym.rollouts import RolloutVecEnv
from smac_gym.vec_env import PinnedSubprocVecEnv
from smac_gym.wrappers import ResidualSpeedAction, TrainingInfo

#: Activation functions a hyperparameter file may name.
ACTIVATIONS = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}
#: Keys of an env id's entry in a hyperparameter file; anything else is an error.
CONFIG_KEYS = {"n_timesteps", "n_envs", "frame_stack", "env_kwargs", "residual", "normalize",
               "policy", "policy_kwargs", "algo_kwargs", "eval", "checkpoint_freq", "imitation"}


def load_hyperparams(path: str | Path, env_id: str) -> dict[str, Any]:
    """The hyperparameters for ``env_id`` from a YAML file keyed by env id.

    Raises ValueError, naming the ids the file has, when ``env_id`` is not one
    of them, and on keys it does not know.
    """
    table = yaml.safe_load(Path(path).read_text())
    if env_id not in table:
        raise ValueError(f"{path} has no hyperparameters for {env_id!r}; it has: "
                         f"{', '.join(table)}")
    config = dict(table[env_id])
    unknown = set(config) - CONFIG_KEYS
    if unknown:
        raise ValueError(f"{path} [{env_id}]: unknown keys {sorted(unknown)}; valid: "
                         f"{sorted(CONFIG_KEYS)}")
    return config


def policy_kwargs(config: dict[str, Any]) -> dict[str, Any]:
    """The config's ``policy_kwargs`` with the activation function's name resolved."""
    kwargs = dict(config.get("policy_kwargs") or {})
    if "activation_fn" in kwargs:
        name = kwargs["activation_fn"]
        if name not in ACTIVATIONS:
            raise ValueError(f"unknown activation_fn {name!r}; valid: {', '.join(ACTIVATIONS)}")
        kwargs["activation_fn"] = ACTIVATIONS[name]
    return kwargs


def make_env(env_id: str, residual: dict[str, Any] | None = None, compact_info: bool = False,
             **kwargs: Any) -> gym.Env:
    """``gym.make`` (this module imports smac_gym, so subprocesses know the ids), wrapped.

    ``residual``: keyword arguments of `ResidualSpeedAction` (the agent corrects
    a base policy's speeds); ``compact_info``: `TrainingInfo` (training envs).
    """
    env = gym.make(env_id, **kwargs)
    if residual is not None:
        env = ResidualSpeedAction(env, **residual)
    return TrainingInfo(env) if compact_info else env


def course_kwargs(env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """A config's ``env_kwargs`` for ``gym.make``: a YAML list of terrains becomes the tuple
    the env draws one course from at each reset."""
    kwargs = dict(env_kwargs)
    if isinstance(kwargs.get("terrain"), list):
        kwargs["terrain"] = tuple(kwargs["terrain"])
    return kwargs


def _training_env(rank: int, seed: int, env_id: str, residual: dict[str, Any] | None,
                  kwargs: dict[str, Any]) -> gym.Env:
    """Env ``rank`` of the training vector env (runs in its subprocess)."""
    env = make_env(env_id, residual, compact_info=True, **kwargs)
    env.action_space.seed(seed + rank)  # as SB3's make_vec_env; the env is seeded at reset
    return Monitor(env)


def make_vec_env(
    env_id: str, n_envs: int, seed: int, env_kwargs: dict[str, Any],
    normalize: dict[str, Any] | None = None, frame_stack: int = 1,
    vec_normalize: str | Path | None = None, residual: dict[str, Any] | None = None,
    cpus: Sequence[int] | None = None, learner_cpu: int | None = None, spin: bool = True,
    rollouts: bool = False,
) -> VecEnv:
    """The training env: ``VecFrameStack(VecNormalize(SubprocVecEnv(Monitor(env) × n_envs)))``.

    Env ``k`` is seeded with ``seed + k`` (as SB3's ``make_vec_env`` does).
    With one env, no subprocess (``DummyVecEnv``).  ``vec_normalize``: a saved
    ``vecnormalize.pkl`` whose statistics to continue from (resuming).
    ``residual``: see `make_env`.  ``cpus``: subprocess env ``k`` is pinned to
    ``cpus[k % len(cpus)]``, and ``learner_cpu`` names the calling process's
    CPU: where a CPU is free, processes busy-wait rather than sleep (``spin``;
    see `smac_gym.vec_env.PinnedSubprocVecEnv`).  ``cpus`` None leaves the
    processes to the scheduler (SB3's ``SubprocVecEnv``).  ``rollouts``: the
    subprocess envs can also collect PPO's rollouts themselves
    (`smac_gym.rollouts.RolloutVecEnv`, for `smac_gym.rollouts.RolloutPPO`).
    """
    kwargs = course_kwargs(env_kwargs)
    if n_envs > 1:
        env_fns = [partial(_training_env, k, seed, env_id, residual, kwargs)
                   for k in range(n_envs)]
        places = [cpus[k % len(cpus)] for k in range(n_envs)] if cpus else None
        if rollouts:
            venv: VecEnv = RolloutVecEnv(env_fns, places or [None] * n_envs,
                                         learner_cpu if places else None, frame_stack, spin)
        elif places:
            venv = PinnedSubprocVecEnv(env_fns, places, learner_cpu, spin)
        else:
            venv = SubprocVecEnv(env_fns)
    else:
        venv = DummyVecEnv([partial(_training_env, 0, seed, env_id, residual, kwargs)])
    venv.seed(seed)
    if vec_normalize is not None:
        venv = VecNormalize.load(str(vec_normalize), venv)
        venv.training = True
    else:
        venv = VecNormalize(venv, **(normalize or {"norm_obs": True, "norm_reward": False}))
    return VecFrameStack(venv, frame_stack) if frame_stack > 1 else venv


class CriticWarmup(BaseCallback):
    """Hold the actor (and its σ) in PPO's updates made before ``steps`` env steps: critic only.

    An update runs after each rollout; it is held while fewer than ``steps``
    env steps have been collected (with 2 × 1024-step rollouts and ``steps``
    20 480, the first 9 updates).

    After imitation the actor is good and the critic knows nothing: PPO's first
    advantages are then mostly the critic's error, and updating the actor on
    them moves it away from what it imitated.  The actor's parameters get no
    gradient while held (``requires_grad`` off), so the optimiser leaves them
    alone.
    """

    def __init__(self, steps: int, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.steps = steps

    def _hold(self, held: bool) -> None:
        for parameter in [*actor_layers(self.model.policy), self.model.policy.log_std]:
            parameter.requires_grad_(not held)

    def _on_training_start(self) -> None:
        self._hold(self.num_timesteps < self.steps)

    def _on_rollout_end(self) -> None:
        # runs before the update of the rollout just collected
        self._hold(self.num_timesteps < self.steps)

    def _on_training_end(self) -> None:
        self._hold(False)

    def _on_step(self) -> bool:
        return True


class CourseEvalCallback(BaseCallback):
    """Evaluate the model on fixed courses every ``eval_freq`` env steps.

    Each evaluation plays ``episodes`` seeded episodes (seeds ``seed …``) per
    (terrain, friction) course, deterministic actions, default sensor noise,
    and records per course and averaged over the courses: ``return``,
    ``slip_per_meter``, ``energy_per_meter`` and ``success_rate``
    (TensorBoard ``eval/…`` and ``log_path`` as JSON, one entry per
    evaluation, with the env steps).  Evaluations also run at the start and
    at the end of training.

    Args:
        env_id: the environment id.
        courses: (terrain, friction) pairs.
        episodes: seeds per course.
        seed: first seed.
        eval_freq: env steps (all envs together) between evaluations.
        frame_stack: the observations the model sees at once.
        log_path: the JSON file; an existing one is continued (resuming).
        env_kwargs: other keyword arguments of the eval envs (not terrain or friction).
        residual: the residual action of the model (see `ResidualSpeedAction`), if any.
    """

    def __init__(self, env_id: str, courses: Sequence[Sequence[str]], episodes: int, seed: int,
                 eval_freq: int, frame_stack: int, log_path: str | Path,
                 env_kwargs: dict[str, Any] | None = None,
                 residual: dict[str, Any] | None = None, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.env_id = env_id
        self.courses = [(str(t), str(f)) for t, f in courses]
        self.episodes = episodes
        self.seed = seed
        self.eval_freq = eval_freq
        self.frame_stack = frame_stack
        self.log_path = Path(log_path)
        self.env_kwargs = {k: v for k, v in (env_kwargs or {}).items()
                           if k not in ("terrain", "friction")}
        self.residual = residual
        self.history: list[dict[str, Any]] = []
        self.envs: dict[tuple[str, str], gym.Env] = {}
        self._next = 0
        #: Wall time spent evaluating so far, s.
        self.seconds = 0.0

    def _init_callback(self) -> None:
        if self.log_path.is_file():
            self.history = json.loads(self.log_path.read_text())
        self.envs = {(t, f): make_env(self.env_id, terrain=t, friction=f, **self.env_kwargs)
                     for t, f in self.courses}
        self._next = self.num_timesteps

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self.evaluate()
            self._next = self.num_timesteps + self.eval_freq
        return True

    def _on_training_end(self) -> None:
        if not self.history or self.history[-1]["timesteps"] != self.num_timesteps:
            self.evaluate()
        for env in self.envs.values():
            env.close()

    def evaluate(self) -> dict[str, Any]:
        """One evaluation of the current model; returns (and records) its entry."""
        started = time.perf_counter()
        vec_normalize = self.model.get_vec_normalize_env()
        if vec_normalize is None:
            raise RuntimeError("CourseEvalCallback needs a VecNormalize training env")
        normalizer = ObservationNormalizer.from_vec_normalize(vec_normalize)
        entry: dict[str, Any] = {"timesteps": int(self.num_timesteps), "courses": {}}
        keys = {"return": "mean_reward", "slip_per_meter": "slip_per_meter",
                "energy_per_meter": "energy_per_meter", "success_rate": "success_rate"}
        for (terrain, friction), env in self.envs.items():
            policy = LearnedPolicy(env, self.model, normalizer, self.frame_stack, self.residual)
            results = [run_episode(env, policy, self.seed + k) for k in range(self.episodes)]
            course = {name: float(np.mean([r[key] for r in results]))
                      for name, key in keys.items()}
            entry["courses"][f"{terrain}/{friction}"] = course
            for name, value in course.items():
                self.logger.record(f"eval/{terrain}_{friction}/{name}", value)
        for name in keys:
            value = float(np.mean([c[name] for c in entry["courses"].values()]))
            entry[name] = value
            self.logger.record(f"eval/mean_{name}", value)
        self.history.append(entry)
        self.seconds += time.perf_counter() - started
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        self.log_path.write_text(json.dumps(self.history, indent=1))
        if self.verbose:
            print(f"eval at {self.num_timesteps} steps: return {entry['return']:.2f}, "
                  f"slip/m {entry['slip_per_meter']:.3f}, success {entry['success_rate']:.0%}")
        return entry
