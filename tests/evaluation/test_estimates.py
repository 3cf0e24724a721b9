"""The evaluation scores what a policy says it estimates (`Estimating`), whatever its class."""

import math

import numpy as np

from smac_gym.evaluation import run_episode
from smac_gym.policies import Estimates, Estimating, SMACPolicy, UniformSpeedPolicy
from smac_gym.policies.traction import ContactAngleOraclePolicy, ContactAnglePolicy


class KnowsItsWheels(UniformSpeedPolicy):
    """Uniform speed, estimating its wheel centres as the truth plus 3 cm in x."""

    def __init__(self, env):
        super().__init__(env)
        self.rover = env.unwrapped

    def estimates(self):
        centres = self.rover.ground_truth().wheel_centres[:, [0, 2]] + [0.03, 0.0]
        return Estimates(wheel_centres=centres)


def test_a_user_policy_with_estimates_is_scored(make_env):
    env = make_env(terrain="flat", max_episode_steps=40)
    row = run_episode(env, KnowsItsWheels(env), seed=0)
    assert math.isclose(row["localization_rmse_cm"], 3.0, rel_tol=1e-9)
    assert math.isnan(row["terrain_rmse_cm"]) and math.isnan(row["contact_angle_rmse_deg"])
    plain = run_episode(env, UniformSpeedPolicy(env), seed=0)
    assert math.isnan(plain["localization_rmse_cm"])


def test_smac_and_the_contact_angle_policy_offer_estimates(make_env):
    env = make_env(terrain="step")
    assert isinstance(SMACPolicy(env), Estimating)
    assert isinstance(ContactAnglePolicy(env), Estimating)
    assert not isinstance(ContactAngleOraclePolicy(env), Estimating)
    smac = SMACPolicy(env)
    obs, _ = env.reset(seed=0)
    smac.predict(obs, episode_start=True)
    estimates = smac.estimates()
    assert estimates.wheel_centres.shape == (6, 2) and set(estimates.profiles) == {"left",
                                                                                   "right"}
    assert np.isfinite(estimates.wheel_centres).all() and estimates.contact_angles is None
