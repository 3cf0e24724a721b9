"""SMAC (Strupler, Pradalier & Siegwart 2012): terrain profiling, localization, wheel speeds.

Pure numpy on the env's observations and the rover's geometry and kinematics
(`smac_gym.rover.geometry`, `smac_gym.rover.kinematics`): no PyBullet, no env here.

- `smac_gym.smac.terrain_profile`: the profiled wheel-centre path;
- `smac_gym.smac.localization`: the Markov (grid Bayes) filter;
- `smac_gym.smac.estimator`: `SMACEstimator`, the three above per side, each tick;
- `smac_gym.smac.controller`: the wheel speeds the profile asks for.

The policy that drives the env with them is `smac_gym.policies.SMACPolicy`;
``docs/smac.md`` describes the method as built and where it departs from the paper.
"""

from smac_gym.smac.estimator import SMACEstimator, SMACParams

__all__ = ["SMACEstimator", "SMACParams"]
