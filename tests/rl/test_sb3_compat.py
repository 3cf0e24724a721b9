"""The stable-baselines3 names that `smac_gym.rl.rollouts` uses beyond SB3's public API."""

import inspect

import stable_baselines3
from stable_baselines3 import PPO
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv

from smac_gym.rl.rollouts import SB3_PRIVATE_ATTRIBUTES, SB3_PRIVATE_METHODS, RolloutPPO
from tests.helpers import ShortEpisodes

PIN = ("pyproject.toml pins stable-baselines3 to the minor version that smac_gym.rl.rollouts "
       "was read from")


def test_sb3_private_methods_are_still_there_with_their_parameters():
    for owner, name, parameters in SB3_PRIVATE_METHODS:
        method = getattr(owner, name, None)
        assert method is not None, (
            f"stable-baselines3 {stable_baselines3.__version__} has no {owner.__name__}.{name}, "
            f"which RolloutPPO calls; {PIN}")
        found = tuple(inspect.signature(method).parameters)
        assert found == parameters, (
            f"stable-baselines3 {stable_baselines3.__version__}: {owner.__name__}.{name}"
            f"{found} (RolloutPPO calls it as {parameters}); {PIN}")


def test_sb3_private_attributes_and_the_collect_rollouts_contract():
    model = PPO("MlpPolicy", DummyVecEnv([ShortEpisodes]), n_steps=8, device="cpu")
    for name in SB3_PRIVATE_ATTRIBUTES:
        assert hasattr(model, name), (
            f"stable-baselines3 {stable_baselines3.__version__}: PPO has no attribute {name}, "
            f"which RolloutPPO sets after a rollout; {PIN}")
    ours = inspect.signature(RolloutPPO.collect_rollouts).parameters
    sb3 = inspect.signature(OnPolicyAlgorithm.collect_rollouts).parameters
    assert list(ours) == list(sb3), (
        f"stable-baselines3 {stable_baselines3.__version__} calls collect_rollouts"
        f"{tuple(sb3)}, RolloutPPO overrides it as {tuple(ours)}; {PIN}")
