import gymnasium as gym
import numpy as np
import pytest

import smac_gym  # noqa: F401  (registers the environments)
from smac_gym.policies import UniformSpeedPolicy

ENV_IDS = [env_id for env_id in gym.registry if env_id.startswith("smac_gym/")]


def rollout(env, policy, seed, max_steps=None):
    """Run one episode; returns the list of (obs, reward, terminated, truncated, info)."""
    obs, _ = env.reset(seed=seed)
    steps = []
    while True:
        action, _ = policy.predict(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        steps.append((obs, reward, terminated, truncated, info))
        if terminated or truncated or (max_steps and len(steps) >= max_steps):
            return steps


def slip_per_meter(steps, dt):
    """Σ over wheels of ∫|slip_velocity| dt, divided by the distance travelled."""
    slip = sum(np.abs(info["slip_velocity"]).sum() * dt for *_, info in steps)
    return slip / steps[-1][-1]["distance_travelled"]


@pytest.fixture
def make_env():
    envs = []

    def factory(env_id="smac_gym/RockerBogie-v0", **kwargs):
        env = gym.make(env_id, **kwargs)
        envs.append(env)
        return env

    yield factory
    for env in envs:
        env.close()


@pytest.fixture
def uniform():
    return UniformSpeedPolicy
