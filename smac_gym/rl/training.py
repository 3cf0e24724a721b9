"""Training helpers for learned wheel-speed policies (stable-baselines3), for ``agents/train.py``.

- `load_hyperparams` reads a training recipe, ``agents/hyperparams/<algo>.yml``
  (a format of this project, described there; no evaluated strings:
  activation functions are named, ``tanh`` or ``relu``);
- `make_vec_env` builds the training vector env: subprocess envs (for PPO,
  collecting their rollouts themselves, `smac_gym.rl.rollouts`), each on a mix
  of courses drawn from its seeded ``np_random``, ``VecNormalize`` on the
  observations (and rewards), then ``VecFrameStack``;
- `CourseEvalCallback` evaluates the model being trained on fixed, seeded
  courses (the paper's obstacles) with the same `smac_gym.policies.learned.LearnedPolicy`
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
from numpy.typing import NDArray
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
from smac_gym.evaluation.episode import run_episode
from smac_gym.policies.learned import LearnedPolicy, ObservationNormalizer
from smac_gym.rl.imitation import actor_layers
from smac_gym.rl.rollouts import RolloutVecEnv
from smac_gym.wrappers import ResidualSpeedAction


class TrainingInfo(gym.Wrapper):
    """Keeps only the ``info`` entries a learner uses: ``is_success`` and the reward terms.

    Subprocess vector envs pickle ``info`` through a pipe at every step; the
    ground-truth arrays cost more to send than the learner's forward pass.
    """

    KEEP = ("is_success", "reward_terms")

    def step(self, action: NDArray) -> tuple[NDArray, float, bool, bool, dict[str, Any]]:
        observation, reward, terminated, truncated, info = self.env.step(action)
        return observation, reward, terminated, truncated, {k: info[k] for k in self.KEEP}


#: Activation functions a hyperparameter file may name.
ACTIVATIONS = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}
#: A recipe's own keys: its algorithm and the env ids it is for.
RECIPE_KEYS = {"algo", "env_ids"}
#: The hyperparameter keys of a recipe; anything else is an error.
CONFIG_KEYS = {"n_timesteps", "n_envs", "frame_stack", "env_kwargs", "residual", "normalize",
               "policy", "policy_kwargs", "algo_kwargs", "eval", "checkpoint_freq", "imitation"}


def load_hyperparams(path: str | Path, env_id: str, algo: str | None = None) -> dict[str, Any]:
    """A training recipe's hyperparameters, checked for ``env_id`` (and ``algo``, if given).

    A recipe is one YAML mapping: ``algo``, ``env_ids`` (the env ids it is
    for) and the hyperparameters (`CONFIG_KEYS`).  Raises ValueError, naming
    what the file has, when ``env_id`` or ``algo`` is not its own, and on keys
    it does not know.
    """
    recipe = yaml.safe_load(Path(path).read_text())
    if not isinstance(recipe, dict) or not RECIPE_KEYS <= set(recipe):
        raise ValueError(f"{path} is not a smac_gym training recipe (a mapping with "
                         f"{', '.join(sorted(RECIPE_KEYS))} and the hyperparameters)")
    if env_id not in recipe["env_ids"]:
        raise ValueError(f"{path} is not a recipe for {env_id!r}; it is for: "
                         f"{', '.join(recipe['env_ids'])}")
    if algo is not None and recipe["algo"] != algo:
        raise ValueError(f"{path} is a {recipe['algo']} recipe, not {algo}")
    config = {k: v for k, v in recipe.items() if k not in RECIPE_KEYS}
    unknown = set(config) - CONFIG_KEYS
    if unknown:
        raise ValueError(f"{path}: unknown keys {sorted(unknown)}; valid: "
                         f"{sorted(RECIPE_KEYS | CONFIG_KEYS)}")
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
    rollouts: bool = False,
) -> VecEnv:
    """The training env: ``VecFrameStack(VecNormalize(SubprocVecEnv(Monitor(env) × n_envs)))``.

    Env ``k`` is seeded with ``seed + k`` (as SB3's ``make_vec_env`` does).
    ``rollouts``: the subprocess envs collect PPO's rollouts themselves
    (`smac_gym.rl.rollouts.RolloutVecEnv`, for `smac_gym.rl.rollouts.RolloutPPO`;
    a subprocess even for one env).  Otherwise SB3's ``SubprocVecEnv``, or with
    one env no subprocess (``DummyVecEnv``).  ``vec_normalize``: a saved
    ``vecnormalize.pkl`` whose statistics to continue from (resuming).
    ``residual``: see `make_env`.
    """
    kwargs = course_kwargs(env_kwargs)
    env_fns = [partial(_training_env, k, seed, env_id, residual, kwargs) for k in range(n_envs)]
    if rollouts:
        venv: VecEnv = RolloutVecEnv(env_fns, frame_stack)
    elif n_envs > 1:
        venv = SubprocVecEnv(env_fns)
    else:
        venv = DummyVecEnv(env_fns)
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
