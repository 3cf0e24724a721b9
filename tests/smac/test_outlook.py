"""SMAC's variants of the paper's outlook: the optional ground sensors and the joint estimator."""

import numpy as np
import pytest

from smac_gym.policies import SMACPolicy, make_policy
from smac_gym.rover.geometry import WHEEL_ORDER
from smac_gym.smac.estimator import LocalLineFit, SMACEstimator
from smac_gym.smac.joint import ParticleProfiles
from smac_gym.smac.terrain_profile import TerrainProfile

MIDDLE_LEFT = WHEEL_ORDER.index("middle_left")


def test_a_sensor_the_env_lacks_and_an_unknown_estimator_are_refused(make_env):
    env = make_env(terrain="hill")
    with pytest.raises(ValueError, match=r"extra_sensors=\('ground_speed',\)"):
        SMACPolicy(env, sensors=("ground_speed",))
    with pytest.raises(ValueError, match="valid: ground_speed, sinkage"):
        SMACPolicy(make_env(terrain="hill", extra_sensors=("sinkage",)), sensors=("sonar",))
    with pytest.raises(ValueError, match="valid: grid, joint"):
        SMACPolicy(env, estimator="kalman")


def test_each_particle_lays_the_profile_the_grid_estimator_lays():
    singles = [TerrainProfile.flat(-0.5, 0.2, 0.1, 0.005) for _ in range(2)]
    cloud = ParticleProfiles(singles[0], 0.0, 2, smoothing=1, rng=np.random.default_rng(0))
    rng = np.random.default_rng(1)
    x = np.array([0.2, 0.2])
    for _ in range(700):  # forward, back, in place, jumps of several cells; apart, past the
        x = x + rng.choice([0.004, 0.0, -0.003, 0.017, 0.0021], size=2) * [1.0, 2.0]  # buffer
        z = 0.1 + 0.05 * np.sin(8 * x)
        for single, xi, zi in zip(singles, x, z, strict=True):
            single.add(xi, zi)
        cloud.add(x, z)
    assert cloud.z.shape[1] > 1024  # the buffer grew
    for i, single in enumerate(singles):
        assert cloud.n[i] == len(single.z)
        np.testing.assert_allclose(cloud.z[i, : cloud.n[i]], single.z, atol=1e-12)
        for probe in (-0.3, 0.25, single.end - 0.0012):
            assert cloud.heights(np.full(2, probe))[i] == pytest.approx(single.height(probe),
                                                                        abs=1e-12)


def test_the_particles_smooth_their_points_as_the_grid_estimators_line_fit():
    start = TerrainProfile.flat(-0.5, 0.2, 0.1, 0.005)
    cloud = ParticleProfiles(start, 0.0, 2, smoothing=9, rng=np.random.default_rng(0))
    fits = [LocalLineFit(9), LocalLineFit(9)]
    rng = np.random.default_rng(2)
    x = np.array([0.2, 0.25])
    for _ in range(300):
        x = x + rng.choice([0.004, 0.0, 0.006], size=2)
        z = 0.1 + 0.05 * np.sin(8 * x) + 0.002 * rng.standard_normal(2)
        expected = [fit.add(xi, zi)[1] for fit, xi, zi in zip(fits, x, z, strict=True)]
        np.testing.assert_allclose(cloud._smooth(x, z), expected, atol=1e-9)


def test_the_sinkage_average_smooths_noise_and_follows_a_step_onto_a_board(make_env):
    env = make_env(terrain="flat", extra_sensors=("sinkage",))
    policy = SMACPolicy(env, sensors=("sinkage",))
    obs, _ = env.reset(seed=0)
    sinkage = env.unwrapped.obs_slices["sinkage"]
    front_left = sinkage.start + WHEEL_ORDER.index("front_left")

    def read(front):
        reading = obs.copy()
        reading[sinkage] = 0.02
        reading[front_left] = front
        return reading

    policy.predict(read(0.02), episode_start=True)
    for tick in range(8):  # noise of a millimetre is averaged
        policy.predict(read(0.02 + (0.001 if tick % 2 else -0.001)))
    assert abs(policy.estimator.sinkage[0][0] - 0.02) < 0.0003
    policy.predict(read(0.0))  # the front wheel on a rigid board: at once, not averaged in
    assert policy.estimator.sinkage[0][0] == pytest.approx(0.0, abs=1e-7)


def drive(env, policy, ticks, seed=0):
    """SMAC drives ``ticks``; the left middle wheel's estimate error at each tick, m."""
    obs, info = env.reset(seed=seed)
    errors = []
    for tick in range(ticks):
        action, _ = policy.predict(obs, episode_start=tick == 0)
        assert np.isfinite(action).all()
        errors.append(policy.position_estimate("left") - info["wheel_centres"][MIDDLE_LEFT, 0])
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    return np.array(errors)


def test_the_ground_speed_gives_the_middle_wheels_displacement_on_a_hill(make_env, monkeypatch):
    env = make_env(terrain="hill", extra_sensors=("ground_speed",), sensor_noise=0.0)
    policy = SMACPolicy(env, sensors=("ground_speed",), slip_tolerance=0.0)  # always the sensor
    read = []
    ground_distance = SMACEstimator._ground_distance

    def spy(self, speed, k, *args):
        distance = ground_distance(self, speed, k, *args)
        if k == 0:
            read[-1] = distance
        return distance

    monkeypatch.setattr(SMACEstimator, "_ground_distance", spy)
    obs, info = env.reset(seed=0)
    x = [info["wheel_centres"][MIDDLE_LEFT, 0]]
    action, _ = policy.predict(obs, episode_start=True)
    for _ in range(250):  # over the hill's both slopes
        obs, *_, info = env.step(action)
        x.append(info["wheel_centres"][MIDDLE_LEFT, 0])
        read.append(np.nan)
        action, _ = policy.predict(obs)
    read, true = np.array(read, dtype=float), np.diff(x)
    assert np.isfinite(read).all()  # noise-free: every tick tracked
    # Δx = (v·Δt + e·Δr) / (cos θ − s·sin θ); with the slope's sign wrong: 1.2 % and 0.24 mm
    assert abs(read.sum() - true.sum()) < 0.008 * true.sum()
    assert np.sqrt(np.mean((read - true) ** 2)) < 0.00016


@pytest.mark.integration  # two sand traverses
def test_on_slack_sand_the_ground_speed_sensor_stops_the_encoders_drift(make_env):
    env = make_env(terrain="stones", friction="sand_slack",
                   extra_sensors=("ground_speed", "sinkage"))
    encoder = drive(env, make_policy("smac", env), 220)
    sensed = drive(env, make_policy("smac_sensors", env), 220)
    assert encoder[-1] > 0.05  # the slipping wheels' encoders overstate the distance
    # it still drifts where the sensor loses track (a tenth of the ticks on sand: the encoder
    # stands in), but less, and on the stones the map pulls it back
    assert abs(sensed[-1]) < 0.7 * encoder[-1]
    assert np.sqrt(np.mean(sensed**2)) < 0.5 * np.sqrt(np.mean(encoder**2))


def test_the_joint_estimator_localizes_on_the_hill_and_repeats_itself(make_env):
    env = make_env(terrain="hill")
    first = drive(env, SMACPolicy(env, estimator="joint"), 150)
    again = drive(env, SMACPolicy(env, estimator="joint"), 150)
    assert np.sqrt(np.mean(first**2)) < 0.015
    np.testing.assert_array_equal(first, again)  # seeded draws: the same episode twice


def test_the_joint_estimator_drops_impossible_readings(make_env):
    env = make_env(terrain="step")
    policy = SMACPolicy(env, estimator="joint")
    obs, _ = env.reset(seed=0)
    policy.predict(obs, episode_start=True)
    for tick in range(60):
        obs, *_ = env.step(policy.act())
        read = np.full_like(obs, np.nan) if tick % 10 == 9 else obs
        if tick == 30:
            read = obs.copy()
            read[env.unwrapped.obs_slices["imu_pitch"]] += 10.0
        action, _ = policy.predict(read)
        assert np.isfinite(action).all()
        assert np.isfinite(policy.position_estimate("left"))
    grid, belief = policy.belief("left")  # the particles binned: centred on the estimate
    assert float(grid @ belief) == pytest.approx(policy.position_estimate("left"), abs=0.003)
