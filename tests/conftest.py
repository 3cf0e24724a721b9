import gymnasium as gym
import pytest

import smac_gym  # noqa: F401  (registers the environments)
from smac_gym.policies import UniformSpeedPolicy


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


def pytest_collection_modifyitems(config, items):
    """Leave the ``slow`` tests out unless the ``-m`` expression names them (``pytest -m slow``)."""
    if "slow" in (config.getoption("markexpr") or ""):
        return
    slow = [item for item in items if "slow" in item.keywords]
    if slow:
        config.hook.pytest_deselected(items=slow)
        items[:] = [item for item in items if "slow" not in item.keywords]
