"""Gravity and wheels as options of the env: the Moon and Mars, grousered wheels."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

from smac_gym import Wheel
from smac_gym.rover.state import GRAVITIES
from tests.helpers import rollout

ROVER_MASS = 15.2  # kg, the rocker-bogie's URDF


@pytest.mark.parametrize("gravity", [*GRAVITIES, 5.0])
def test_the_wheels_carry_the_rovers_weight_in_each_gravity(gravity):
    env = gym.make("smac_gym/RockerBogie-v0", terrain="flat", friction="high", gravity=gravity)
    try:
        g = GRAVITIES.get(gravity, gravity)
        assert env.unwrapped.gravity == g
        env.reset(seed=0)
        steps = [env.step(np.zeros(6, np.float32)) for _ in range(5)]  # standing, settled
        for observation, *_, info in steps:
            assert info["contact_normal_force"].sum() == pytest.approx(ROVER_MASS * g, rel=0.01)
            # the accelerometer reads the specific force: g, up (within its noise and bias)
            up = observation[env.unwrapped.obs_slices["imu_linear_acceleration"]][2]
            assert up == pytest.approx(g, abs=0.1)
    finally:
        env.close()


def test_the_soil_carries_the_rovers_weight_on_the_moon():
    env = gym.make("smac_gym/RockerBogie-v0", terrain="flat", friction="lunar_regolith",
                   gravity="moon")
    try:
        env.reset(seed=0)
        support = np.mean([env.step(np.zeros(6, np.float32))[-1]["soil_normal_force"].sum()
                           for _ in range(10)])
        assert support == pytest.approx(ROVER_MASS * 1.62, rel=0.05)
    finally:
        env.close()


@pytest.mark.parametrize(("gravity", "error", "message"), [
    ("jupiter", ValueError, "valid: earth, mars, moon"), (0.0, ValueError, "gravity"),
    (float("nan"), ValueError, "gravity"), ([9.81], TypeError, "gravity")])
def test_bad_gravity_is_refused(gravity, error, message):
    with pytest.raises(error, match=message):
        gym.make("smac_gym/RockerBogie-v0", gravity=gravity)


def test_wheels_must_have_the_rovers_rim():
    with pytest.raises(ValueError, match="rover's rim"):
        gym.make("smac_gym/RockerBogie-v0", wheels=Wheel(0.1, 0.06))
    with pytest.raises(TypeError, match="Wheel"):
        gym.make("smac_gym/RockerBogie-v0", wheels=(0.08, 0.06))


def test_grousers_change_the_soil_forces_and_the_smooth_rim_changes_nothing(uniform):
    def drive(wheels):
        env = gym.make("smac_gym/RockerBogie-v0", terrain="flat", friction="sand",
                       wheels=wheels)
        try:
            return env.unwrapped.wheels, rollout(env, uniform(env), seed=1, max_steps=25)
        finally:
            env.close()

    rim, default = drive(None)
    _, smooth = drive(dataclasses.replace(rim))
    assert all(np.array_equal(a[0], b[0]) for a, b in zip(default, smooth, strict=True))
    _, lugged = drive(dataclasses.replace(rim, grouser_height=0.01, grousers=18))
    torque = [np.mean([s[-1]["soil_resistive_torque"].sum() for s in run[-10:]])
              for run in (default, lugged)]
    assert not np.array_equal(default[-1][0], lugged[-1][0]) and torque[1] != torque[0]
