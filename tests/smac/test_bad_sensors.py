"""SMAC keeps localizing when the rover reverses or turns, and when its sensors lie."""

import time

import numpy as np
import pytest

from smac_gym.policies import SMACPolicy
from smac_gym.wrappers import SMACInfo


def drive(env, policy, actions, seed=0):
    """SMAC reads every observation while ``actions`` (or, where None, SMAC) drive."""
    obs, _ = env.reset(seed=seed)
    policy.predict(obs, episode_start=True)
    for action in actions:
        obs, *_ = env.step(policy.act() if action is None else action)
        command, _ = policy.predict(obs)
        assert np.isfinite(command).all()
    return env.unwrapped.ground_truth().wheel_centres


@pytest.mark.parametrize("left, right", [(-1.0, -1.0), (1.0, -1.0)])
def test_reversing_and_turning_on_the_spot_keep_the_estimate(make_env, left, right):
    env = make_env(terrain="hill")
    policy = SMACPolicy(env)
    action = np.array([left] * 3 + [right] * 3, np.float32)
    centres = drive(env, policy, [action] * 60)  # about 0.9 m of wheel travel each side
    if left == right:  # straight back, past where the map started
        assert centres[1, 0] < -0.5
        assert policy.position_estimate("left") == pytest.approx(centres[1, 0], abs=0.02)


def localization_rmse(env, corrupt, seeds=(0, 1)):
    """RMSE (m) of SMAC's middle-wheel estimate driving the hill, reading corrupt(tick, obs)."""
    policy, errors = SMACPolicy(env), []
    for seed in seeds:
        obs, info = env.reset(seed=seed)
        for tick in range(400):
            policy.predict(corrupt(tick, obs), episode_start=tick == 0)
            errors.append(policy.position_estimate("left") - info["wheel_centres"][1, 0])
            obs, _, terminated, _, info = env.step(policy.act())
            if terminated:
                break
    return float(np.sqrt(np.mean(np.square(errors))))


@pytest.mark.integration  # a full traverse (or a subprocess)
def test_dropped_readings_cost_little_localization(make_env):
    env = make_env(terrain="hill", friction="high")
    clean = localization_rmse(env, lambda tick, obs: obs)
    nan_every_10th = localization_rmse(
        env, lambda tick, obs: np.full_like(obs, np.nan) if tick % 10 == 9 else obs)
    pitch = env.unwrapped.obs_slices["imu_pitch"].start

    def glitch(tick, obs):
        if tick != 100:
            return obs
        obs = obs.copy()
        obs[pitch] += 10.0
        return obs

    assert clean < 0.01
    assert nan_every_10th < clean + 0.005
    assert localization_rmse(env, glitch) < clean + 0.002


def test_a_bad_first_reading_and_huge_values_cost_no_more_than_a_normal_tick(make_env):
    env = SMACInfo(make_env(terrain="step"))
    obs, info = env.reset(seed=0)
    assert info["smac"]["dropped"] == ()
    policy = SMACPolicy(env)
    first = obs.copy()
    first[env.unwrapped.obs_slices["imu_pitch"]] = np.nan
    action, _ = policy.predict(first, episode_start=True)
    assert policy.estimator.dropped == ("attitude",) and np.isfinite(action).all()
    for _ in range(20):
        obs, *_ = env.step(policy.act())
        assert np.isfinite(policy.predict(obs)[0]).all()
    assert policy.estimator.dropped == ()
    for value in (1e5, 1e6):
        huge = obs.copy()
        huge[env.unwrapped.obs_slices["imu_pitch"]] += value
        huge[env.unwrapped.obs_slices["wheel_angle"]] += value
        started = time.perf_counter()
        action, _ = policy.predict(huge)
        assert time.perf_counter() - started < 0.05 and np.isfinite(action).all()
        assert set(policy.estimator.dropped) == {"attitude", "encoder_left", "encoder_right"}
