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
    """Leave the ``slow`` tests out unless the ``-m`` expression names them (``pytest -m slow``)
    or the command line names them by node id (``pytest tests/x.py::test_y``)."""
    if "slow" in (config.getoption("markexpr") or ""):
        return
    named = []  # the node ids named on the command line, relative to the root directory
    for arg in config.args:
        path, sep, rest = arg.partition("::")
        if sep:
            where = (config.invocation_params.dir / path).absolute()
            try:
                named.append(f"{where.relative_to(config.rootpath).as_posix()}::{rest}")
            except ValueError:  # outside the root: pytest reports it
                pass

    def is_named(nodeid: str) -> bool:  # the id itself, one of its parameters, or below it
        return any(nodeid == n or nodeid.startswith((n + "[", n + "::")) for n in named)

    slow = [item for item in items if "slow" in item.keywords and not is_named(item.nodeid)]
    if slow:
        config.hook.pytest_deselected(items=slow)
        ids = {item.nodeid for item in slow}
        items[:] = [item for item in items if item.nodeid not in ids]
