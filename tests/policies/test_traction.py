"""ContactAnglePolicy in the simulator."""

import math

import pytest

from smac_gym.evaluation.episode import run_episode
from smac_gym.policies import UniformSpeedPolicy
from smac_gym.policies.traction import ContactAngleOraclePolicy, ContactAnglePolicy


@pytest.mark.integration  # a full traverse (or a subprocess)
@pytest.mark.parametrize("noise", [0.0, 1.0])
@pytest.mark.parametrize("terrain", ["hill", "smooth_step"])
def test_on_smooth_obstacles_it_removes_most_of_uniform_speeds_slip(make_env, terrain, noise):
    env = make_env(terrain=terrain, friction="high", sensor_noise=noise)
    uniform = run_episode(env, UniformSpeedPolicy(env), 0)
    contact = run_episode(env, ContactAnglePolicy(env), 0)
    assert contact["success_rate"] == 1.0
    assert contact["slip_per_meter"] < 0.5 * uniform["slip_per_meter"]


def test_it_refuses_a_batch_of_observations(make_env):
    env = make_env(terrain="flat")
    observation, _ = env.reset(seed=0)
    with pytest.raises(ValueError, match="one raw observation"):
        ContactAnglePolicy(env).predict(observation[None, :])


@pytest.mark.integration  # a full traverse (or a subprocess)
def test_the_oracle_on_the_hill_removes_most_of_uniform_speeds_slip(make_env):
    env = make_env(terrain="hill", friction="high")
    uniform = run_episode(env, UniformSpeedPolicy(env), 0)
    oracle = run_episode(env, ContactAngleOraclePolicy(env), 0)
    assert oracle["success_rate"] == 1.0
    assert oracle["slip_per_meter"] < 0.1 * uniform["slip_per_meter"]
    assert math.isnan(oracle["contact_angle_rmse_deg"])  # it estimates nothing


@pytest.mark.integration  # a full traverse (or a subprocess)
def test_the_episode_reports_the_estimates_error_in_degrees(make_env):
    env = make_env(terrain="hill", friction="high", sensor_noise=0.0)
    result = run_episode(env, ContactAnglePolicy(env), 0)
    assert 0.1 < result["contact_angle_rmse_deg"] < 3.0
    assert math.isnan(run_episode(env, UniformSpeedPolicy(env), 0)["contact_angle_rmse_deg"])
