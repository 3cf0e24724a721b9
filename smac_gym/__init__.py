"""smac_gym: terrain-aware wheel-speed control of six-wheel passive-suspension rovers.

Importing the package registers the environments with Gymnasium::

    import gymnasium as gym
    import smac_gym  # noqa: F401

    env = gym.make("smac_gym/RockerBogie-v0", terrain="hill", friction="high")

Subpackages: `smac_gym.rover` (the env and its world), `smac_gym.smac` (the
estimator and controller), `smac_gym.policies` (uniform, SMAC, oracle, learned),
`smac_gym.evaluation` (episodes, metrics, tables, figures) and `smac_gym.rl`
(training; the only one that needs torch and stable-baselines3).
"""

from gymnasium.envs.registration import register

from smac_gym.rover.geometry import WHEEL_ORDER, RoverGeometry
from smac_gym.rover.ground import GROUND_PRESETS, Ground
from smac_gym.rover.soil import SOIL_PRESETS, Soil
from smac_gym.rover.terrain import PRESETS, Terrain
from smac_gym.rover.wheel import Wheel

__version__ = "0.1.0"

#: Control steps before TimeLimit truncates an episode (50 s at the default 20 Hz).
MAX_EPISODE_STEPS = 1000

# Without Gymnasium's passive env checker: when the first reset raises (a ground the rover
# cannot rest on, refused), the checker of Gymnasium 1.4 is left without the reset's data
# and its first step raises TypeError, though the env is fine.  The env passes
# gymnasium.utils.env_checker.check_env (tests/rover/test_env.py).
register(
    id="smac_gym/RockerBogie-v0",
    entry_point="smac_gym.rover.env:RoverEnv",
    max_episode_steps=MAX_EPISODE_STEPS,
    disable_env_checker=True,
    kwargs={"rover": "rocker_bogie"},
)
register(
    id="smac_gym/Crab-v0",
    entry_point="smac_gym.rover.env:RoverEnv",
    max_episode_steps=MAX_EPISODE_STEPS,
    disable_env_checker=True,
    kwargs={"rover": "crab"},
)

__all__ = [
    "GROUND_PRESETS",
    "MAX_EPISODE_STEPS",
    "PRESETS",
    "SOIL_PRESETS",
    "WHEEL_ORDER",
    "Ground",
    "RoverGeometry",
    "Soil",
    "Terrain",
    "Wheel",
]
