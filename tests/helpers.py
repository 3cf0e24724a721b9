"""Helpers shared by the tests (import them: ``from tests.helpers import rollout``)."""

import importlib.util
from pathlib import Path
from types import ModuleType

import gymnasium as gym
import numpy as np
from gymnasium import spaces

import smac_gym  # noqa: F401  (registers the environments)

ROOT = Path(__file__).resolve().parents[1]
ENV_ID = "smac_gym/RockerBogie-v0"
ENV_IDS = [env_id for env_id in gym.registry if env_id.startswith("smac_gym/")]
SHIPPED = ROOT / "agents" / "trained" / "ppo_rocker_bogie"
SHIPPED_SMAC_PPO = ROOT / "agents" / "trained" / "smac_ppo_rocker_bogie"


def rollout(env, policy, seed, max_steps=None):
    """Run one episode; returns the list of (obs, reward, terminated, truncated, info)."""
    obs, _ = env.reset(seed=seed)
    steps = []
    while True:
        action, _ = policy.predict(obs, episode_start=not steps)
        obs, reward, terminated, truncated, info = env.step(action)
        steps.append((obs, reward, terminated, truncated, info))
        if terminated or truncated or (max_steps and len(steps) >= max_steps):
            return steps


def slip_per_meter(steps, dt):
    """Σ over wheels of ∫|slip_velocity| dt, divided by the distance travelled."""
    slip = sum(np.abs(info["slip_velocity"]).sum() * dt for *_, info in steps)
    return slip / steps[-1][-1]["distance_travelled"]


class ShortEpisodes(gym.Env):
    """Observation (step in episode, episode); episodes of 3 steps, cut off by time when even."""

    observation_space = spaces.Box(-10.0, 10.0, (2,), np.float32)
    action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)

    def __init__(self) -> None:
        self.t, self.episode = 0, -1

    def _obs(self) -> np.ndarray:
        return np.array([self.t, self.episode], np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t, self.episode = 0, self.episode + 1
        return self._obs(), {}

    def step(self, action):
        self.t += 1
        end = self.t == 3
        return self._obs(), float(action[0]), end and self.episode % 2 == 1, \
            end and self.episode % 2 == 0, {}


def load_script(path: Path, name: str | None = None) -> ModuleType:
    """A script (``baselines/*.py``, ``agents/*.py``) imported as a module named ``name``
    (its file's stem by default), without running its ``__main__`` block."""
    spec = importlib.util.spec_from_file_location(name or path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
