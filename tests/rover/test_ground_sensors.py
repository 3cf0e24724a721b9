"""The optional ground sensors: off by default, the v0 readings untouched when on, and
readings that follow the truth as their noise model says."""

import gymnasium as gym
import numpy as np
import pytest

from smac_gym.rover.ground_sensors import EXTRA_SENSORS, GroundSensorNoise

BOTH = ("ground_speed", "sinkage")


def _drive(steps, **kwargs):
    """Observations and infos of a seeded episode at a constant 0.5 ω_max on every wheel."""
    env = gym.make("smac_gym/RockerBogie-v0", **kwargs)
    observation, _ = env.reset(seed=3)
    observations, infos = [observation], []
    for _ in range(steps):
        observation, _, terminated, truncated, info = env.step(np.full(6, 0.5, np.float32))
        observations.append(observation)
        infos.append(info)
        if terminated or truncated:
            break
    slices = env.unwrapped.obs_slices
    env.close()
    return np.array(observations), infos, slices


def test_extras_come_after_the_v0_readings_and_leave_them_unchanged():
    plain, plain_infos, v0 = _drive(60, terrain="hill", friction="sand_slack")
    extra, infos, slices = _drive(60, terrain="hill", friction="sand_slack", extra_sensors=BOTH)
    assert plain.shape[1] == 30 and extra.shape[1] == 30 + 2 + 1 + 6
    assert {k: v for k, v in slices.items() if k in v0} == v0
    assert list(slices)[-3:] == ["ground_speed", "ground_speed_quality", "sinkage"]
    np.testing.assert_array_equal(extra[:, :30], plain)  # drawn after: every v0 bit as before
    np.testing.assert_array_equal(infos[-1]["wheel_centres"], plain_infos[-1]["wheel_centres"])


def test_exact_readings_are_the_truth():
    observations, infos, slices = _drive(60, terrain="flat", friction="sand_slack",
                                         extra_sensors=BOTH, sensor_noise=0.0)
    sinkage = observations[1:, slices["sinkage"]]
    np.testing.assert_allclose(sinkage, [info["sinkage"] for info in infos], atol=1e-7)
    assert sinkage.mean() > 0.005  # the wheels are in the sand
    # on the flat the mount point moves with the body: the distance it reads is the body's,
    # scaled by the lens's h0/h (the body rides a little lower driving than at the start)
    travelled = infos[-1]["base_position"][0] - infos[0]["base_position"][0]
    read = observations[2:, slices["ground_speed"]][:, 0].sum() / 20
    assert travelled > 0.3 and travelled < read < 1.03 * travelled
    assert (observations[:, slices["ground_speed_quality"]] == 1).all()


def test_ground_speed_loses_frames_on_sand_and_reads_the_distance():
    quality, distance = {}, {}
    for ground in ("high", "sand_slack"):
        observations, infos, slices = _drive(150, terrain="flat", friction=ground,
                                             extra_sensors=("ground_speed",))
        quality[ground] = observations[1:, slices["ground_speed_quality"]].mean()
        distance[ground] = (observations[1:, slices["ground_speed"]][:, 0].sum() / 20,
                            infos[-1]["distance_travelled"])
        assert "sinkage" not in slices
    assert quality["sand_slack"] < quality["high"] - 0.03  # low texture: more dropouts
    read, true = distance["high"]
    assert abs(read - true) < 0.05 * true  # a few lost frames and the calibration error
    read, true = distance["sand_slack"]
    assert read < true  # the lost frames' motion does not come back


def test_bad_extra_sensors_are_refused():
    valid = ", ".join(EXTRA_SENSORS)
    with pytest.raises(ValueError, match=f"unknown extra sensors.*valid: {valid}"):
        gym.make("smac_gym/RockerBogie-v0", extra_sensors=("lidar",))
    with pytest.raises(ValueError, match="flow_dropout_soil"):
        GroundSensorNoise(flow_dropout_soil=1.5)
    with pytest.raises(ValueError, match="flow_resolution"):
        GroundSensorNoise(flow_resolution=0.0)
