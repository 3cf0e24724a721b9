"""Learned policies and residual actions: the shipped models, loading by name."""

import os
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

from smac_gym.evaluation.episode import run_episode
from smac_gym.policies import SMACPolicy, UniformSpeedPolicy
from smac_gym.policies.learned import LearnedPolicy
from smac_gym.wrappers import ResidualSpeedAction
from tests.helpers import ENV_ID, ROOT, SHIPPED


def test_zero_residual_is_uniform_speed_and_nan_is_refused():
    env = ResidualSpeedAction(gym.make(ENV_ID, terrain="hill"), base="uniform", scale=0.5)
    uniform = UniformSpeedPolicy(env)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(6, dtype=np.float32))
    expected = uniform.action * env.unwrapped.max_wheel_speed
    np.testing.assert_allclose(info["wheel_speed_command"], expected, rtol=1e-6)
    _, _, _, _, info = env.step(np.ones(6, dtype=np.float32))
    np.testing.assert_allclose(info["wheel_speed_command"],
                               expected + 0.5 * env.unwrapped.max_wheel_speed, rtol=1e-6)
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.full(6, np.nan, dtype=np.float32))
    env.close()


def test_symmetric_residual_corrects_both_sides_alike():
    env = ResidualSpeedAction(gym.make(ENV_ID, terrain="hill"), base="uniform", scale=0.5,
                              deadband=0.04, symmetric=True)
    assert env.action_space.shape == (3,)
    omega_max = env.unwrapped.max_wheel_speed
    uniform = UniformSpeedPolicy(env).action * omega_max
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(3, dtype=np.float32))
    np.testing.assert_allclose(info["wheel_speed_command"], uniform, rtol=1e-6)
    _, _, _, _, info = env.step(np.array([1.0, -1.0, 0.02], dtype=np.float32))
    expected = uniform + 0.5 * omega_max * np.array([1, -1, 0, 1, -1, 0])  # front, middle, rear
    np.testing.assert_allclose(info["wheel_speed_command"], expected, rtol=1e-6)
    with pytest.raises(ValueError, match="shape \\(3,\\)"):
        env.step(np.zeros(6, dtype=np.float32))
    env.close()


def test_zero_mean_residual_shares_speed_out_along_each_side():
    env = ResidualSpeedAction(gym.make(ENV_ID, terrain="hill"), base="uniform", scale=0.5,
                              zero_mean=True)
    omega_max = env.unwrapped.max_wheel_speed
    uniform = UniformSpeedPolicy(env).action * omega_max
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([0.6, -0.3, 0.0, 0.3, 0.3, 0.3], dtype=np.float32))
    left, right = info["wheel_speed_command"][:3], info["wheel_speed_command"][3:]
    # the left side's mean (0.1) is taken off; the right side's equal corrections cancel
    np.testing.assert_allclose(left, uniform[:3] + 0.5 * omega_max * np.array([0.5, -0.4, -0.1]),
                               rtol=1e-6)
    np.testing.assert_allclose(right, uniform[3:], rtol=1e-6)
    assert left.mean() == pytest.approx(uniform[:3].mean(), rel=1e-6)
    env.close()


def test_zero_residual_on_smac_drives_like_smac():
    def commands(env, policy=None):
        obs, _ = env.reset(seed=3)
        out = []
        for _ in range(110):  # past the front wheel's meeting the step
            action = np.zeros(6, np.float32) if policy is None else policy.predict(obs)[0]
            obs, _, _, _, info = env.step(action)
            out.append(info["wheel_speed_command"])
        env.close()
        return np.array(out)


    plain = gym.make(ENV_ID, terrain="step")
    expected = commands(plain, SMACPolicy(plain))
    assert np.ptp(expected[-30:], axis=1).max() > 0.3  # SMAC did vary the wheels' speeds
    wrapped = ResidualSpeedAction(gym.make(ENV_ID, terrain="step"), base="smac", scale=0.5)
    np.testing.assert_allclose(commands(wrapped), expected, atol=1e-6)


@pytest.mark.integration  # a full traverse (or a subprocess)
def test_shipped_model_runs_a_full_episode():
    env = gym.make(ENV_ID, terrain="step", friction="high")
    policy = LearnedPolicy.load(env, SHIPPED)
    result = run_episode(env, policy, seed=0)
    env.close()
    assert result["success_rate"] == 1.0
    assert np.isfinite(result["mean_reward"]) and result["slip_per_meter"] > 0


def test_learned_policy_names_must_match_the_model_folder():
    from smac_gym.policies import make_policy

    env = gym.make(ENV_ID, terrain="hill")
    with pytest.raises(ValueError, match="holds a ppo model, not smac\\+ppo"):
        make_policy("smac+ppo", env, SHIPPED)
    with pytest.raises(ValueError, match="holds a ppo model, not sac"):
        make_policy("sac", env, SHIPPED)
    assert isinstance(make_policy("ppo", env, SHIPPED), LearnedPolicy)
    env.close()


@pytest.mark.integration
def test_evaluate_script_runs_the_shipped_model(tmp_path):
    script = ROOT / "baselines" / "evaluate.py"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    result = subprocess.run([sys.executable, str(script), "--policies", "uniform", "ppo",
                             "smac+ppo", "--terrains", "hill", "--frictions", "high",
                             "--episodes", "1", "--workers", "1", "--out", str(tmp_path)],
                            capture_output=True, text=True, env=env, timeout=300)
    assert result.returncode == 0, result.stderr
    assert "| ppo | hill | high | 100% |" in result.stdout
    assert "| smac+ppo | hill | high | 100% |" in result.stdout
    missing = subprocess.run([sys.executable, str(script), "--policies", "sac", "--model",
                              str(tmp_path / "none")], capture_output=True, text=True, env=env,
                             timeout=120)
    assert missing.returncode == 2 and "no sac model" in missing.stderr
