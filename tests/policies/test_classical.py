"""The SMAC estimator and controller: kinematics, filter, profiler, policies."""

import numpy as np
import pytest

from smac_gym.evaluation import metrics
from smac_gym.policies import OracleSpeedPolicy, Policy, SMACPolicy, UniformSpeedPolicy
from smac_gym.rover.geometry import SIDES
from smac_gym.wrappers import SMACInfo
from tests.helpers import rollout, slip_per_meter


def test_smac_policy_interface(make_env):
    env = make_env(terrain="hill")
    policy = SMACPolicy(env)
    obs, _ = env.reset(seed=0)
    action, state = policy.predict(obs, state="s", episode_start=np.array([True]))
    assert action.shape == (6,) and action.dtype == np.float32 and state == "s"
    assert np.all(np.abs(action) <= 1)
    for _ in range(40):
        obs, *_ = env.step(action)
        action, _ = policy.predict(obs)
    for side in SIDES:
        x, z = policy.estimated_profile(side)
        assert x.shape == z.shape and x[-1] > 0.5
        grid, probabilities = policy.belief(side)
        assert grid.shape == probabilities.shape and probabilities.sum() == pytest.approx(1)
        assert 0.2 < policy.position_estimate(side) < 0.5
    # told that an episode begins, the estimate restarts at the new start pose
    before = policy.position_estimate("left")
    obs, info = env.reset(seed=1)
    policy.predict(obs, episode_start=True)
    assert policy.position_estimate("left") == pytest.approx(info["start_pose"]["position"][0],
                                                              abs=0.01)
    assert before > 0.2


def test_every_policy_offers_the_protocol_and_restarts_only_when_told(make_env):
    env = make_env(terrain="hill")
    for policy in (UniformSpeedPolicy(env), SMACPolicy(env), OracleSpeedPolicy(env)):
        assert isinstance(policy, Policy)
    policy = SMACPolicy(env)
    obs, _ = env.reset(seed=0)
    policy.predict(obs)  # the first call begins an episode
    for _ in range(30):
        obs, *_ = env.step(policy.act())
        policy.predict(obs)
    profiled = policy.estimated_profile("left")[0][-1]  # the front wheel's last profiled x
    obs, info = env.reset(seed=0)
    policy.predict(obs)  # not told: the episode goes on, its profile kept
    assert policy.estimated_profile("left")[0][-1] >= profiled
    policy.predict(obs, episode_start=np.array([True]))  # told: a new map from the start pose
    assert policy.estimated_profile("left")[0][-1] < profiled - 0.15
    assert policy.position_estimate("left") == pytest.approx(info["start_pose"]["position"][0],
                                                              abs=0.01)


def test_smac_reads_only_the_observation(make_env):
    env = make_env(terrain="step")
    rover = env.unwrapped
    policy = SMACPolicy(env)
    obs, _ = env.reset(seed=0)
    real_truth, real_state = rover.ground_truth, rover.sim.state

    def forbidden(*args):
        raise AssertionError("SMAC read the simulator's ground truth")

    for _ in range(30):
        rover.ground_truth = rover.sim.state = forbidden
        action, _ = policy.predict(obs)
        rover.ground_truth, rover.sim.state = real_truth, real_state
        obs, *_ = env.step(action)


@pytest.mark.integration
@pytest.mark.parametrize("env_id", ["smac_gym/RockerBogie-v0", "smac_gym/Crab-v0"])
def test_smac_and_oracle_beat_uniform_on_the_hill(make_env, uniform, env_id):
    env = make_env(env_id, terrain="hill")
    rover = env.unwrapped
    smac = SMACPolicy(env)
    uniform_slip = slip_per_meter(rollout(env, uniform(env), seed=0), rover.dt)
    steps = rollout(env, smac, seed=0)
    assert steps[-1][-1]["is_success"]
    assert slip_per_meter(steps, rover.dt) < 0.5 * uniform_slip
    fronts = [rover.start_pose["position"][0] + 0.3] * 2
    terrain_rmse = metrics.profile_rmse(
        [smac.estimated_profile(s) for s in SIDES],
        [rover.terrain.wheel_centre_path(rover.geometry.wheel_radius, s) for s in SIDES], fronts)
    assert terrain_rmse < 0.01
    oracle = rollout(env, OracleSpeedPolicy(env), seed=0)
    assert slip_per_meter(oracle, rover.dt) < 0.3 * uniform_slip


def test_smac_info_wrapper(make_env, uniform):
    env = SMACInfo(make_env(terrain="hill"))
    obs, info = env.reset(seed=0)
    assert set(info["smac"]) == {"position", "position_std", "front_position", "command",
                                 "dropped"}
    policy = uniform(env)
    for _ in range(20):
        obs, _, _, _, info = env.step(policy.predict(obs)[0])
    assert info["smac"]["position"]["left"] == pytest.approx(info["wheel_centres"][1, 0],
                                                             abs=0.02)
    assert info["smac"]["command"].shape == (6,)


@pytest.mark.slow
@pytest.mark.parametrize("rover", ["rocker_bogie", "crab"])
@pytest.mark.parametrize("terrain", ["hill", "smooth_step", "step"])
def test_smac_acceptance_figures(terrain, rover):
    """The SMAC issue's figures at 10 seeds: profile, localization, slip against uniform."""
    from smac_gym.evaluation import evaluate

    smac, _ = evaluate("smac", terrain, "high", episodes=10, seed=0, rover=rover)
    uniform, _ = evaluate("uniform", terrain, "high", episodes=10, seed=0, rover=rover)
    assert smac["success_rate"] == 1.0
    assert smac["terrain_rmse_cm"] <= (2.0 if terrain == "step" else 1.0)
    assert smac["localization_rmse_cm"] <= 2.0
    assert smac["slip_per_meter"] <= 0.7 * uniform["slip_per_meter"]


def test_smac_refuses_observations_it_cannot_read(make_env):
    from gymnasium.wrappers import FrameStackObservation, NormalizeObservation

    for wrapper in (NormalizeObservation, lambda env: FrameStackObservation(env, 2)):
        with pytest.raises(ValueError, match="raw sensor readings"):
            SMACPolicy(wrapper(make_env()))
    env = make_env()
    policy = SMACPolicy(env)
    obs, _ = env.reset(seed=0)
    with pytest.raises(ValueError, match="shape \\(30,\\)"):
        policy.predict(obs[:-1], episode_start=True)
    SMACInfo(env)  # wrappers that leave the observation as it is are fine


def test_a_policy_holding_its_env_refuses_pickling_in_its_own_name(make_env):
    import copy
    import pickle

    env = make_env()
    for policy in (SMACPolicy(env), OracleSpeedPolicy(env)):
        name = type(policy).__name__
        with pytest.raises(TypeError, match=f"a {name} holds its env"):
            pickle.dumps(policy)
        with pytest.raises(TypeError, match=f"a {name} holds its env"):
            copy.deepcopy(policy)
