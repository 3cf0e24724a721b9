"""The simulator's step contract: a step returns what it produced; the env's ground truth."""

import numpy as np
import pytest

from smac_gym.rover.state import SOIL_READINGS, GroundTruth, SoilReadings, StepResult
from tests.helpers import rollout


def test_a_step_returns_its_torques_energy_and_soil_readings(make_env, uniform):
    env = make_env(terrain="flat", friction="sand")
    rover = env.unwrapped
    env.reset(seed=0)
    rover.sim.command_wheel_speeds(np.full(6, 2.0))
    result = rover.sim.run(rover.substeps)
    assert isinstance(result, StepResult)
    assert result.wheel_torque.shape == result.wheel_power.shape == (6,)
    assert result.energy > 0.0
    # on sand every wheel sinks and carries load; the readings are the step's, not an attribute
    assert np.all(result.soil.sinkage > 0.0) and np.all(result.soil.soil_normal_force > 0.0)
    assert not hasattr(rover.sim, "soil_readings")
    assert set(result.soil.as_info()) == set(SOIL_READINGS)


def test_the_state_takes_the_soil_readings_it_needs(make_env):
    """On soil the wheels' normal forces come from the readings passed in, not from memory."""
    env = make_env(terrain="flat", friction="sand")
    rover = env.unwrapped
    env.reset(seed=0)
    result = rover.sim.run(rover.substeps)
    loaded = rover.sim.state(result.soil).contact_forces
    unloaded = rover.sim.state(SoilReadings.zeros(6)).contact_forces
    np.testing.assert_allclose(loaded - unloaded, result.soil.soil_normal_force)


def test_ground_truth_is_the_state_of_the_latest_observation(make_env, uniform):
    env = make_env(terrain="hill")
    rover = env.unwrapped
    with pytest.raises(RuntimeError, match="reset"):
        rover.ground_truth()
    steps = rollout(env, uniform(env), seed=2, max_steps=200)
    info = steps[-1][-1]
    truth = rover.ground_truth()
    assert isinstance(truth, GroundTruth)
    np.testing.assert_array_equal(truth.wheel_centres, info["wheel_centres"])
    np.testing.assert_array_equal(truth.contact_angles, info["contact_angle"])
    # the ground under each wheel centre lies a radius below it (r / cos θ on a slope θ)
    gap = truth.wheel_centres[:, 2] - truth.terrain_height
    radius = rover.geometry.wheel_radius
    assert np.all(gap > 0.99 * radius) and np.all(gap < radius / np.cos(np.radians(30)))
    assert truth.terrain is rover.terrain
    front, rear = truth.wheel_centres[0, 2], truth.wheel_centres[2, 2]  # left front, rear
    assert (truth.pitch > 0.0) == (front < rear)  # positive pitch: nose down
    truth.wheel_centres[:] = 0.0  # a copy: the env's state is untouched
    assert np.all(rover.ground_truth().wheel_centres[:, 0] != 0.0)
    env.close()
    with pytest.raises(RuntimeError, match="closed"):
        rover.ground_truth()
