"""PPO's rollouts collected inside the env processes, each running the policy itself.

SB3's PPO steps its vector env in lockstep: at every step the learner
computes every env's action, sends them, and waits for the slowest env.  With
the learner and the envs sharing few cores, each vector step then costs the
learner's work plus an env step, one after the other.  Here instead
(``docs/performance.md`` has the measurements):

- `RolloutCollector` wraps each training env (in its subprocess): given the
  policy and the observation statistics it steps its env ``n_steps`` times on
  its own with the policy's sampled actions (the normalised, frame-stacked
  observations and the automatic resets of SB3's ``VecNormalize``,
  ``VecFrameStack`` and ``SubprocVecEnv``), and returns what SB3's
  ``collect_rollouts`` records.  The vector env calls it through SB3's public
  ``env_method``, every env at once;
- `RolloutPPO` is SB3's PPO with ``collect_rollouts`` filling the
  ``RolloutBuffer`` from those rollouts.  The learner replays each step's
  ``VecNormalize`` bookkeeping (observation and return statistics, the
  normalised reward), the timeout bootstrap, the callbacks' ``on_step`` and
  the episode-info buffer, in step order, so that PPO's update, SB3's own,
  sees what SB3's loop would have given it.

What differs from SB3's loop: the actions are sampled in the env processes
(their torch RNG seeded per rollout from the learner's), and with running
observation statistics (no imitation), an env normalises a whole rollout's
observations with the statistics as they stood at its start; the learner
updates them with every step afterwards.  The callbacks run after the
rollout (the policy does not change within one, so an evaluation there sees
the same model).

SB3 names used that are not public API are listed in `SB3_PRIVATE_METHODS`
and `SB3_PRIVATE_ATTRIBUTES`; ``tests/rl/test_sb3_compat.py`` fails, naming
them, when an SB3 release changes them (``pyproject.toml`` pins the minor
version they were read from).
"""

from __future__ import annotations

import pickle
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from numpy.typing import NDArray
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.utils import obs_as_tensor
from stable_baselines3.common.vec_env import SubprocVecEnv, VecEnv, VecNormalize

from smac_gym.policies.learned import ObservationNormalizer

#: SB3's non-public methods `RolloutPPO` calls, as (class, name, parameters).
SB3_PRIVATE_METHODS: tuple[tuple[type, str, tuple[str, ...]], ...] = (
    (PPO, "_update_info_buffer", ("self", "infos", "dones")),  # behind rollout/ep_rew_mean
    (VecNormalize, "_update_reward", ("self", "reward")),  # the discounted return's statistics
)
#: SB3's non-public attributes of a model that `RolloutPPO` sets after a rollout (``learn`` reads
#: them).
SB3_PRIVATE_ATTRIBUTES: tuple[str, ...] = ("_last_obs", "_last_episode_starts")


@dataclass
class EnvRollout:
    """One env's rollout of ``n`` steps, as SB3's ``collect_rollouts`` records it.

    ``observations[t]`` is what the policy saw before step ``t`` (normalised,
    stacked); ``rewards`` are the env's own (not normalised); ``raw_observations[t]``
    the env's observation after step ``t`` (the next episode's first after a
    reset), for the observation statistics.
    """

    observations: NDArray[np.float32]       # (n, stacked dim)
    actions: NDArray[np.float32]            # (n, action dim), sampled, not clipped
    values: NDArray[np.float32]             # (n,)
    log_probs: NDArray[np.float32]          # (n,)
    rewards: NDArray[np.float64]            # (n,)
    dones: NDArray[np.bool_]                # (n,)
    episode_starts: NDArray[np.bool_]       # (n,): whether step t began an episode
    terminal_values: NDArray[np.float32]    # (n,): V(terminal observation) where truncated
    raw_observations: NDArray[np.float32]   # (n, observation dim)
    last_observation: NDArray[np.float32]   # (stacked dim,): what the policy sees next
    infos: list[dict[str, Any]] = field(default_factory=list)  # (n,)


class RolloutCollector(gym.Wrapper):
    """Wraps an env (in its process) so that it can collect a policy's rollouts itself.

    It follows the episodes it sees (resets and steps from outside, SB3's
    vector env among them), so that a rollout goes on from the env's current
    episode.

    Args:
        env: the training env.
        frame_stack: observations the policy sees at once (as ``VecFrameStack``).
        rank: this env's index in its vector env (it picks its seed from the
            rollout's list by it).
    """

    def __init__(self, env: gym.Env, frame_stack: int, rank: int = 0) -> None:
        super().__init__(env)
        box = env.action_space
        if not isinstance(box, spaces.Box):
            raise TypeError("rollouts in the env processes need a Box action space")
        self.frame_stack = frame_stack
        self.rank = rank
        self.low, self.high = box.low, box.high
        #: This episode's last ``frame_stack`` observations, oldest first (not normalised).
        self.frames: list[NDArray] = []
        #: Whether the next step begins an episode.
        self.episode_start = True

    def reset(self, **kwargs: Any) -> tuple[NDArray, dict[str, Any]]:
        observation, info = self.env.reset(**kwargs)
        self.start(observation)
        return observation, info

    def step(self, action: NDArray) -> tuple[NDArray, float, bool, bool, dict[str, Any]]:
        observation, reward, terminated, truncated, info = self.env.step(action)
        self.push(observation)  # an episode that ended is reset next, from outside
        return observation, reward, terminated, truncated, info

    def start(self, observation: NDArray) -> None:
        """A new episode begins with ``observation``."""
        self.frames = [observation]
        self.episode_start = True

    def push(self, observation: NDArray) -> None:
        """The episode goes on to ``observation``."""
        self.frames = [*self.frames, observation][-self.frame_stack:]
        self.episode_start = False

    def stacked(self, normalize: ObservationNormalizer,
                frames: Sequence[NDArray] | None = None) -> NDArray[np.float32]:
        """The policy's input: the last frames normalised, oldest first, zeros before the first."""
        frames = list(self.frames if frames is None else frames)[-self.frame_stack:]
        padding = [np.zeros(len(frames[-1]), np.float32)] * (self.frame_stack - len(frames))
        return np.concatenate([*padding, *(normalize(frame) for frame in frames)])

    def collect_rollout(self, n_steps: int, policy: ActorCriticPolicy | bytes,
                        normalizer: ObservationNormalizer, seeds: Sequence[int]) -> EnvRollout:
        """Step the env ``n_steps`` times with the policy's sampled actions (or pickled policy).

        The policy's sampling is seeded with ``seeds[rank]``.  As SB3's
        ``SubprocVecEnv``, an episode that ends is reset at once (its last
        observation kept in ``info["terminal_observation"]``, stacked and
        normalised as ``VecFrameStack`` and ``VecNormalize`` give it) and
        ``info["TimeLimit.truncated"]`` says whether it was cut off by the time
        limit; for those, the value of the terminal observation is recorded.
        """
        if not self.frames:
            raise RuntimeError("reset the env before its first rollout")
        if isinstance(policy, bytes):
            policy = pickle.loads(policy)
        torch.manual_seed(int(seeds[self.rank]))
        policy.set_training_mode(False)
        obs = self.stacked(normalizer)
        n_actions = self.low.shape[0]
        record = EnvRollout(
            observations=np.zeros((n_steps, len(obs)), np.float32),
            actions=np.zeros((n_steps, n_actions), np.float32),
            values=np.zeros(n_steps, np.float32), log_probs=np.zeros(n_steps, np.float32),
            rewards=np.zeros(n_steps), dones=np.zeros(n_steps, bool),
            episode_starts=np.zeros(n_steps, bool), terminal_values=np.zeros(n_steps, np.float32),
            raw_observations=np.zeros((n_steps, len(self.frames[-1])), np.float32),
            last_observation=obs)
        for t in range(n_steps):
            with torch.no_grad():
                action, value, log_prob = policy(torch.as_tensor(obs[None]))
            action = action.numpy()[0]
            observation, reward, terminated, truncated, info = self.env.step(
                np.clip(action, self.low, self.high))
            done = terminated or truncated
            info["TimeLimit.truncated"] = truncated and not terminated
            record.observations[t], record.actions[t] = obs, action
            record.values[t], record.log_probs[t] = float(value), float(log_prob)
            record.rewards[t], record.dones[t] = reward, done
            record.episode_starts[t] = self.episode_start
            if done:
                terminal = self.stacked(normalizer, [*self.frames, observation])
                info["terminal_observation"] = terminal
                if info["TimeLimit.truncated"]:
                    with torch.no_grad():
                        record.terminal_values[t] = float(
                            policy.predict_values(torch.as_tensor(terminal[None])))
                observation, _ = self.env.reset()
                self.start(observation)
            else:
                self.push(observation)
            record.raw_observations[t] = observation
            record.infos.append(info)
            obs = self.stacked(normalizer)
        record.last_observation = obs
        return record


class RolloutVecEnv(SubprocVecEnv):
    """SB3's ``SubprocVecEnv`` whose envs collect a policy's rollouts themselves.

    Each env is wrapped in a `RolloutCollector` in its process; otherwise an
    SB3 ``SubprocVecEnv`` (``step``, ``reset``, ...).

    Args:
        env_fns: one env constructor per subprocess.
        frame_stack: observations the policy sees at once (the ``VecFrameStack``
            around this vector env, if any, must stack as many).
    """

    def __init__(self, env_fns: Sequence[Callable[[], gym.Env]], frame_stack: int = 1) -> None:
        super().__init__([_Collecting(env_fn, frame_stack, rank)
                          for rank, env_fn in enumerate(env_fns)])

    def collect(self, n_steps: int, policy: ActorCriticPolicy, normalizer: ObservationNormalizer,
                seeds: Sequence[int]) -> list[EnvRollout]:
        """Each env's rollout of ``n_steps`` steps with ``policy``, all envs at once."""
        # pickled here: through the pipe, torch would move the parameters into shared memory
        return self.env_method("collect_rollout", n_steps, pickle.dumps(policy), normalizer,
                               [int(seed) for seed in seeds])


@dataclass
class _Collecting:
    """A picklable env constructor: ``env_fn``'s env in a `RolloutCollector`."""

    env_fn: Callable[[], gym.Env]
    frame_stack: int
    rank: int

    def __call__(self) -> RolloutCollector:
        # runs in the env's own process: one CPU for it, no per-step argument checks
        torch.set_num_threads(1)
        torch.distributions.Distribution.set_default_validate_args(False)
        return RolloutCollector(self.env_fn(), self.frame_stack, self.rank)


class RolloutPPO(PPO):
    """SB3's PPO whose rollouts are collected in the env processes (`RolloutVecEnv`).

    It refuses any other vector env.  The model saves and loads as a ``PPO``
    (the class is not part of the file).
    """

    def collect_rollouts(self, env: VecEnv, callback: BaseCallback,
                         rollout_buffer: RolloutBuffer, n_rollout_steps: int) -> bool:
        """Fill ``rollout_buffer`` from one rollout of every env (SB3's contract and callbacks)."""
        envs = env.unwrapped
        if not isinstance(envs, RolloutVecEnv):
            raise TypeError("RolloutPPO collects its rollouts in the env processes: train it on "
                            "a RolloutVecEnv (smac_gym.rl.training.make_vec_env builds one)")
        if self.use_sde:
            raise ValueError("rollouts in the env processes do not support use_sde")
        self.policy.set_training_mode(False)
        rollout_buffer.reset()
        callback.on_rollout_start()

        vec_normalize = self.get_vec_normalize_env()
        dim = envs.observation_space.shape[0]  # type: ignore[index]
        normalizer = (ObservationNormalizer.from_vec_normalize(vec_normalize)
                      if vec_normalize is not None else ObservationNormalizer.identity(dim))
        seeds = torch.randint(2**31 - 1, (envs.num_envs,)).tolist()
        rollouts = envs.collect(n_rollout_steps, self.policy, normalizer, seeds)

        def per_step(name: str) -> NDArray:  # (n_steps, n_envs, ...)
            return np.stack([getattr(r, name) for r in rollouts], axis=1)

        observations, actions = per_step("observations"), per_step("actions")
        values, log_probs = per_step("values"), per_step("log_probs")
        raw_rewards, all_dones = per_step("rewards"), per_step("dones")
        episode_starts, terminal_values = per_step("episode_starts"), per_step("terminal_values")
        raw_observations = per_step("raw_observations")
        last_obs = np.stack([r.last_observation for r in rollouts])
        for t in range(n_rollout_steps):
            # the names SB3's loop gives its callbacks' locals: new_obs as the policy sees it
            new_obs = observations[t + 1] if t + 1 < n_rollout_steps else last_obs
            dones, infos = all_dones[t], [r.infos[t] for r in rollouts]
            rewards = (self._normalize_step(vec_normalize, raw_observations[t], raw_rewards[t],
                                            dones)
                       if vec_normalize is not None else raw_rewards[t].astype(np.float32))
            self.num_timesteps += envs.num_envs
            callback.update_locals(locals())
            if not callback.on_step():
                return False
            self._update_info_buffer(infos, dones)
            rewards = rewards + self.gamma * terminal_values[t]  # the timeout bootstrap
            rollout_buffer.add(observations[t], actions[t], rewards, episode_starts[t],
                               torch.as_tensor(values[t]), torch.as_tensor(log_probs[t]))

        self._last_obs, self._last_episode_starts = last_obs, dones
        with torch.no_grad():
            values = self.policy.predict_values(obs_as_tensor(last_obs, self.device))
        rollout_buffer.compute_returns_and_advantage(last_values=values, dones=dones)
        callback.update_locals(locals())
        callback.on_rollout_end()
        return True

    @staticmethod
    def _normalize_step(vec_normalize: Any, observations: NDArray, rewards: NDArray,
                        dones: NDArray) -> NDArray[np.float32]:
        """One vector step's ``VecNormalize.step_wait`` bookkeeping; the normalised rewards.

        The same updates in the same order as ``VecNormalize.step_wait`` of the
        pinned SB3 version (its ``_update_reward`` is private): observation
        statistics, the discounted return and its statistics, the normalised
        reward, the return reset at episode ends.
        """
        vec_normalize.old_obs, vec_normalize.old_reward = observations, rewards
        if vec_normalize.training and vec_normalize.norm_obs:
            vec_normalize.obs_rms.update(observations)
        if vec_normalize.training:
            vec_normalize._update_reward(rewards)
        normalized = vec_normalize.normalize_reward(rewards)
        vec_normalize.returns[dones] = 0
        return normalized
