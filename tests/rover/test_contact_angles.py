"""The simulator's true contact angles (``info["contact_angle"]``) against the course."""

import math

import numpy as np
import pytest

from smac_gym.rover.geometry import WHEEL_ORDER

FRONT_LEFT = WHEEL_ORDER.index("front_left")


def drive(env, uniform, steps):
    observation, info = env.reset(seed=0)
    policy, infos = uniform(env), [info]
    for _ in range(steps):
        observation, _, terminated, truncated, info = env.step(policy.predict(observation)[0])
        infos.append(info)
        if terminated or truncated:
            break
    return infos


def test_on_flat_ground_every_wheel_reads_level(make_env, uniform):
    infos = drive(make_env(terrain="flat", friction="high"), uniform, 60)
    angles = np.array([info["contact_angle"] for info in infos])
    assert np.all(np.isfinite(angles)) and math.degrees(np.abs(angles).max()) < 0.5


@pytest.mark.parametrize("friction", ["high", "sand"])
def test_on_the_hill_they_are_the_slope_of_the_ground_at_the_contact(make_env, uniform, friction):
    env = make_env(terrain="hill", friction=friction)
    infos = drive(env, uniform, 280)
    terrain, radius = env.unwrapped.terrain, env.unwrapped.geometry.wheel_radius
    ground_slope = np.gradient(terrain.z_left, terrain.x)
    centre = np.array([info["wheel_centres"][FRONT_LEFT, 0] for info in infos])
    truth = np.array([info["contact_angle"][FRONT_LEFT] for info in infos])
    on_hill = (centre > 0.9) & (centre < 1.7)
    # a disc touches the ground where the normal through its centre meets it: r·sin γ ahead
    contact_x = centre[on_hill] + radius * np.sin(truth[on_hill])
    error = np.degrees(truth[on_hill] - np.arctan(np.interp(contact_x, terrain.x, ground_slope)))
    assert np.degrees(np.abs(truth[on_hill]).max()) > 20.0
    assert np.median(np.abs(error)) < (0.5 if friction == "high" else 3.0)
