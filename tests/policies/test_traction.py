"""ContactAnglePolicy in the simulator."""

import math

import gymnasium as gym
import numpy as np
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


def _drive(env, policy, corrupt, ticks):
    """``ticks`` actions of ``policy`` reading observations ``corrupt(tick, observation)``
    gives (the env is untouched); returns the actions."""
    observation, _ = env.reset(seed=0)
    actions = []
    for tick in range(ticks):
        action, _ = policy.predict(corrupt(tick, observation.copy()), episode_start=tick == 0)
        actions.append(action)
        observation, *_ = env.step(action)
    return np.array(actions)


@pytest.fixture(scope="module")
def clean_actions():
    """The actions on clean readings, once for the faults below."""
    env = gym.make("smac_gym/RockerBogie-v0", terrain="smooth_step", friction="high")
    try:
        return _drive(env, ContactAnglePolicy(env), lambda tick, observation: observation, 130)
    finally:
        env.close()


@pytest.mark.integration  # a part of a traverse, several times over
@pytest.mark.parametrize("fault", ["inf wheel speed once", "NaN pitch every 10th",
                                   "NaN suspension angle every 10th", "pitch +10 rad once",
                                   "suspension angle +1 rad once", "all NaN every 10th"])
def test_impossible_readings_never_reach_the_actions(make_env, clean_actions, fault):
    """Each fault found by fuzzing the earlier policy (one inf wheel speed left every later
    action NaN; NaN readings gave NaN actions); a glitch leaves no lasting trace either."""
    env = make_env(terrain="smooth_step", friction="high")
    rover = env.unwrapped
    pitch, speeds = rover.obs_slices["imu_pitch"], rover.obs_slices["wheel_speed"]
    angle = rover.obs_slices[rover.suspension_names[0]]

    def corrupt(tick, observation):
        if fault == "inf wheel speed once" and tick == 60:
            observation[speeds.start] = np.inf
        elif fault == "NaN pitch every 10th" and tick % 10 == 9:
            observation[pitch] = np.nan
        elif fault == "NaN suspension angle every 10th" and tick % 10 == 9:
            observation[angle] = np.nan
        elif fault == "pitch +10 rad once" and tick == 60:
            observation[pitch] += 10.0
        elif fault == "suspension angle +1 rad once" and tick == 60:
            observation[angle] += 1.0
        elif fault == "all NaN every 10th" and tick % 10 == 9:
            observation[:] = np.nan
        return observation

    policy = ContactAnglePolicy(env)
    faulty = _drive(env, policy, corrupt, 130)
    assert np.all(np.isfinite(faulty))
    assert np.all(np.isfinite(policy.contact_angles))
    if "once" in fault:  # from 40 ticks (2 s) after the glitch on, driving as without it
        np.testing.assert_allclose(faulty[100:], clean_actions[100:], atol=0.05)
