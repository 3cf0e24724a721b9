"""Bad input is refused where it enters the env, and a ground or course change is all or nothing."""

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest

from smac_gym.policies import UniformSpeedPolicy
from smac_gym.rover.sensors import NoiseModel
from tests.helpers import ENV_ID


def wheel_track(env, seed, options=None, steps=30):
    """Wheel centres at reset and over ``steps`` steps of uniform speed."""
    observation, info = env.reset(seed=seed, options=options)
    policy, track = UniformSpeedPolicy(env), [info["wheel_centres"]]
    for _ in range(steps):
        observation, *_, info = env.step(policy.predict(observation)[0])
        track.append(info["wheel_centres"])
    return np.array(track)


@pytest.mark.parametrize("first, then", [("sand", "high"), ("high", "sand"), ("high", "wood")])
def test_a_ground_change_is_the_ground_of_a_fresh_env(make_env, first, then):
    changed = make_env(terrain="hill", friction=first)
    wheel_track(changed, 0)
    after = wheel_track(changed, 1, {"friction": then})
    fresh = wheel_track(make_env(terrain="hill", friction=then), 1)
    assert changed.unwrapped.ground.name == then
    np.testing.assert_array_equal(after, fresh)


def test_reset_checks_every_option_before_applying_any(make_env):
    env = make_env(terrain="step")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="friction"):
        env.reset(options={"terrain": "hill", "friction": -1})
    assert env.reset()[1]["terrain"] == "step"  # the hill was not applied either
    with pytest.raises(ValueError, match="unknown reset options \\['terrian'\\]; valid: terrain"):
        env.reset(options={"terrian": "hill"})


@pytest.mark.parametrize("kwargs, error, message", [
    ({"control_hz": 0}, ValueError, "control_hz"),
    ({"control_hz": float("nan")}, ValueError, "control_hz"),
    ({"sim_hz": float("nan")}, ValueError, "sim_hz"),
    ({"sim_hz": float("inf")}, ValueError, "sim_hz"),
    ({"sim_hz": 1e6}, ValueError, "sim_hz must be a finite number in \\(0, 10000\\]"),
    ({"sim_hz": 200}, ValueError, "too low for the wheel servos.*at least 211 Hz"),
    ({"solver_iterations": 0}, ValueError,
     "solver_iterations must be an integer in \\[1, 10000\\]"),
    ({"solver_iterations": 2.5}, ValueError, "solver_iterations"),
    ({"solver_iterations": float("nan")}, ValueError, "solver_iterations"),
    ({"solver_iterations": True}, TypeError, "solver_iterations"),
    ({"slip_weight": float("inf")}, ValueError, "slip_weight"),
    ({"energy_weight": -float("inf")}, ValueError, "energy_weight"),
    ({"friction": True}, TypeError, "friction"),
    ({"sensor_noise": float("nan")}, ValueError, "sensor_noise"),
    ({"sensor_noise": 1e300}, ValueError, "sensor_noise"),  # the observation overflowed to inf
    ({"energy_weight": 1e308}, ValueError, "energy_weight"),  # the reward overflowed to inf
    ({"slip_weight": -1e300}, ValueError, "slip_weight"),
    ({"target_speed": "fast"}, TypeError, "target_speed"),
])
def test_make_refuses_bad_arguments_naming_them(kwargs, error, message):
    with pytest.raises(error, match=message):
        gym.make(ENV_ID, **kwargs)


def test_numpy_numbers_are_numbers(make_env):
    env = make_env(slip_weight=np.float32(10), progress_weight=np.int64(10),
                   friction=np.float64(0.7))
    env.reset(seed=0)
    assert env.unwrapped.weights.slip_weight == 10.0 and env.unwrapped.ground.friction == 0.7


@pytest.mark.parametrize("field, value", [("gyro_std", float("nan")), ("encoder_resolution", 0.0),
                                          ("accel_std", -1.0), ("gyro_std", 1e300),
                                          ("encoder_resolution", 1e300)])
def test_a_noise_model_that_would_give_nan_readings_is_refused(field, value):
    with pytest.raises(ValueError, match=f"NoiseModel.{field}"):
        NoiseModel(**{field: value})


def test_complex_actions_are_refused(make_env):
    env = make_env()
    env.reset(seed=0)
    with pytest.raises(TypeError, match="complex"):
        env.step(np.full(6, 0.5 + 1j))


def test_an_env_is_neither_copied_nor_pickled_and_a_closed_one_says_so(make_env):
    env = make_env()
    env.reset(seed=0)
    with pytest.raises(TypeError, match="cannot be copied"):
        copy.deepcopy(env)
    with pytest.raises(TypeError, match="cannot be pickled"):
        pickle.dumps(env)
    env.close()
    for call in (lambda: env.step(np.zeros(6)), lambda: env.reset()):
        with pytest.raises(RuntimeError, match="closed"):
            call()
