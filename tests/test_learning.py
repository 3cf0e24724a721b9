"""Learned policies: the training script, saving and loading, the shipped model."""

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

import smac_gym  # noqa: F401
from smac_gym.evaluation import run_episode
from smac_gym.learned import LearnedPolicy
from smac_gym.policies import UniformSpeedPolicy
from smac_gym.training import load_hyperparams, make_vec_env
from smac_gym.vec_env import available_cpus, cpu_plan, pinned
from smac_gym.wrappers import ResidualSpeedAction

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "agents" / "trained" / "ppo_rocker_bogie"
SHIPPED_SMAC_PPO = ROOT / "agents" / "trained" / "smac_ppo_rocker_bogie"
ENV_ID = "smac_gym/RockerBogie-v0"


def _load_train_script():
    spec = importlib.util.spec_from_file_location("train", ROOT / "agents" / "train.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


train_script = _load_train_script()


def tiny_hyperparams(tmp_path, algo):
    """The shipped YAML's entry, shrunk to a few hundred steps (one eval course, one seed)."""
    config = load_hyperparams(ROOT / "agents" / "hyperparams" / f"{algo}.yml", ENV_ID)
    config["eval"] = {"courses": [["step", "high"]], "episodes": 1, "seed": 7, "freq": 10**6}
    config["checkpoint_freq"] = 128
    if algo == "ppo":
        config["algo_kwargs"].update(n_steps=64, batch_size=64, n_epochs=2)
        if "imitation" in config:
            config["imitation"].update(iterations=2, episodes=1, epochs=2, critic_warmup=128)
    else:
        config["algo_kwargs"].update(learning_starts=50, batch_size=32, buffer_size=1000)
    path = tmp_path / f"{algo}.yml"
    path.write_text(yaml.safe_dump({ENV_ID: config}))
    return path


def check_round_trip(out):
    """The saved folder reproduces the final in-training evaluation, episode for episode."""
    final = json.loads((out / "evaluations.json").read_text())[-1]
    env = gym.make(ENV_ID, terrain="step", friction="high")
    policy = LearnedPolicy.load(env, out)
    result = run_episode(env, policy, seed=7)
    env.close()
    course = final["courses"]["step/high"]
    assert result["mean_reward"] == pytest.approx(course["return"], abs=1e-9)
    assert result["slip_per_meter"] == pytest.approx(course["slip_per_meter"], abs=1e-12)


def test_ppo_trains_saves_loads_and_resumes(tmp_path):
    out = tmp_path / "ppo"
    hyper = tiny_hyperparams(tmp_path, "ppo")
    cpus = available_cpus()
    run = train_script.main(["--algo", "ppo", "--timesteps", "256", "--n-envs", "2", "--seed",
                             "3", "--out", str(out), "--hyperparams", str(hyper),
                             "--no-progress"])
    assert run["timesteps"] == 256 and run["fps"] > 0
    assert run["rollouts"] == "in the env processes" and run["cpu_pinning"] is None
    for name in ("model.zip", "vecnormalize.pkl", "config.yml", "run.json", "evaluations.json"):
        assert (out / name).is_file(), name
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["algo"] == "ppo" and config["n_envs"] == 2 and config["n_timesteps"] == 256
    assert "stable_baselines3" in json.loads((out / "run.json").read_text())["versions"]
    assert list((out / "tb").iterdir()), "no TensorBoard log"
    if "imitation" in config:  # the shipped recipe imitates the oracle before PPO
        history = json.loads((out / "imitation.json").read_text())
        assert [h["driver"] for h in history] == ["teacher", "student"]
        assert run["imitation"]["samples"] == history[-1]["samples"] > history[0]["samples"]
    check_round_trip(out)

    checkpoint = out / "checkpoints" / "ppo_128_steps.zip"
    assert checkpoint.is_file()
    assert (out / "checkpoints" / "ppo_vecnormalize_128_steps.pkl").is_file()
    resumed = tmp_path / "resumed"
    run = train_script.main(["--algo", "ppo", "--timesteps", "384", "--n-envs", "2", "--out",
                             str(resumed), "--hyperparams", str(hyper), "--resume",
                             str(checkpoint), "--no-progress", "--lockstep"])
    assert run["timesteps"] == 384 and run["timesteps_this_run"] == 256
    # SB3's own loop goes on from the checkpoint, pinned by default
    assert run["rollouts"] == "lockstep" and run["cpu_pinning"] == cpu_plan(2, pin=True)
    assert available_cpus() == cpus, "training left this process pinned"


def test_residual_target_inverts_the_residual_command():
    from smac_gym.imitation import residual_target
    from smac_gym.wrappers import residual_command

    rng = np.random.default_rng(0)
    base = np.full(6, 0.47, np.float32)
    teacher = np.clip(base + rng.uniform(-0.4, 0.4, (200, 6)), 0, 1).astype(np.float32)
    for scale, deadband in ((0.5, 0.04), (0.25, 0.0)):
        for wanted in teacher:
            target = residual_target(wanted, base, scale, deadband)
            got = residual_command(base, target, scale, deadband)
            expected = np.clip(wanted, base - scale, base + scale)  # beyond the range: saturates
            # within 10⁻³ of the range of the base, the base itself
            np.testing.assert_allclose(got, expected, atol=1e-3 * scale + 1e-6)
    assert not residual_target(base, base, 0.5, 0.04).any()  # the base itself: no correction


def _tiny_ppo(env_kwargs, frame_stack=2):
    from stable_baselines3 import PPO

    residual = {"base": "uniform", "scale": 0.5, "deadband": 0.04}
    venv = make_vec_env(ENV_ID, 1, 0, env_kwargs, {"norm_obs": True, "norm_reward": False},
                        frame_stack, residual=residual)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=2, seed=0,
                device="cpu", policy_kwargs={"log_std_init": -4.0})
    return model, residual


def test_imitating_the_oracle_teaches_the_hill():
    """Two DAgger iterations on the hill: the student, from sensors alone, slips far less
    than uniform speed there; the observation statistics are then fixed."""
    from smac_gym.imitation import FixedRunningMeanStd, imitate
    from smac_gym.learned import ObservationNormalizer

    model, residual = _tiny_ppo({"terrain": "hill", "friction": "high"})
    env = gym.make(ENV_ID, terrain="hill", friction="high")
    history = imitate(model, env, "oracle", 2, residual, iterations=2, episodes=2, epochs=40)
    assert [h["driver"] for h in history] == ["teacher", "student"]
    vec_normalize = model.get_vec_normalize_env()
    assert isinstance(vec_normalize.obs_rms, FixedRunningMeanStd)
    mean = vec_normalize.obs_rms.mean.copy()
    vec_normalize.obs_rms.update(np.ones((5, len(mean))))
    np.testing.assert_array_equal(vec_normalize.obs_rms.mean, mean)

    student = LearnedPolicy(env, model, ObservationNormalizer.from_vec_normalize(vec_normalize),
                            2, residual)
    learned = run_episode(env, student, seed=0)["slip_per_meter"]
    uniform = run_episode(env, UniformSpeedPolicy(env), seed=0)["slip_per_meter"]
    env.close()
    assert learned < 0.5 * uniform, (learned, uniform)


def test_imitation_refuses_what_it_cannot_imitate():
    from smac_gym.imitation import imitate

    model, residual = _tiny_ppo({"terrain": "flat"})
    env = gym.make(ENV_ID, terrain="flat")
    with pytest.raises(ValueError, match="valid: oracle, smac"):
        imitate(model, env, "teacher", 2, residual)
    with pytest.raises(ValueError, match="per-wheel corrections"):
        imitate(model, env, "oracle", 2, {**residual, "zero_mean": True})
    env.close()


def test_critic_warmup_holds_the_actor_and_trains_the_critic():
    import torch

    from smac_gym.training import CriticWarmup

    def parameters(model):
        policy = model.policy
        actor = [*policy.mlp_extractor.policy_net.parameters(),
                 *policy.action_net.parameters(), policy.log_std]
        critic = [*policy.mlp_extractor.value_net.parameters(), *policy.value_net.parameters()]
        return [torch.cat([p.detach().flatten() for p in group]).clone()
                for group in (actor, critic)]

    model, _ = _tiny_ppo({"terrain": "flat"}, frame_stack=1)
    actor, critic = parameters(model)
    model.learn(128, callback=CriticWarmup(129))  # updates at 64 and 128 steps: critic only
    held_actor, trained_critic = parameters(model)
    assert torch.equal(held_actor, actor)
    assert not torch.equal(trained_critic, critic)
    model.learn(64, callback=CriticWarmup(129), reset_num_timesteps=False)  # at 192: both
    assert not torch.equal(parameters(model)[0], actor)


def test_sac_trains_saves_and_loads(tmp_path):
    out = tmp_path / "sac"
    run = train_script.main(["--algo", "sac", "--timesteps", "200", "--n-envs", "1", "--out",
                             str(out), "--hyperparams", str(tiny_hyperparams(tmp_path, "sac")),
                             "--no-progress"])
    assert run["timesteps"] == 200
    check_round_trip(out)


def test_unknown_env_id_lists_the_known_ones(tmp_path):
    with pytest.raises(ValueError, match="RockerBogie-v0"):
        load_hyperparams(ROOT / "agents" / "hyperparams" / "ppo.yml", "smac_gym/Nope-v0")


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


@pytest.mark.skipif(available_cpus() is None, reason="CPU affinity is Linux-only")
def test_pinned_holds_this_process_on_one_cpu_then_lets_it_go():
    cpus = available_cpus()
    with pinned(cpus[-1]):
        assert available_cpus() == [cpus[-1]]
    assert available_cpus() == cpus
    with pinned(None):
        assert available_cpus() == cpus


@pytest.mark.skipif(available_cpus() is None, reason="CPU affinity is Linux-only")
def test_pinned_training_envs_run_on_their_cpu_and_compute_what_unpinned_ones_do():
    config = load_hyperparams(ROOT / "agents" / "hyperparams" / "ppo.yml", ENV_ID)
    first, last = available_cpus()[0], available_cpus()[-1]
    actions = np.random.default_rng(0).uniform(-0.2, 0.2, (30, 2, 6)).astype(np.float32)
    runs = []
    # (env CPUs, learner CPU): both envs on one CPU; one CPU each, the first env
    # alone on its CPU busy-waiting (with two CPUs or more); left to the scheduler
    for cpus, learner in (([last, last], None), ([first, last], last), (None, None)):
        with pinned(learner):
            venv = make_vec_env(ENV_ID, 2, 4, config["env_kwargs"], residual=config["residual"],
                                cpus=cpus, learner_cpu=learner)
            if cpus:
                processes = venv.venv.processes
                assert [os.sched_getaffinity(p.pid) for p in processes] == [{c} for c in cpus]
                assert venv.venv.env_spins == [first != last and learner is not None, False]
                assert venv.venv.busy_waits == (first != last and learner is not None)
            runs.append(np.array([venv.reset()] + [venv.step(a)[0] for a in actions]))
            venv.close()
    np.testing.assert_array_equal(runs[0], runs[2])
    np.testing.assert_array_equal(runs[1], runs[2])


def test_terrain_mix_is_drawn_from_the_seeded_rng():
    def names(seed):
        env = gym.make(ENV_ID, terrain=["step", "hill", "random"])
        drawn = [env.reset(seed=seed)[1]["terrain"]] + [env.reset()[1]["terrain"]
                                                         for _ in range(11)]
        env.close()
        return drawn

    first = names(5)
    assert first == names(5)
    assert set(first) == {"step", "hill", "random"}
    with pytest.raises(ValueError, match="valid presets"):
        gym.make(ENV_ID, terrain=["step", "cliff"])


def test_shipped_model_runs_a_full_episode():
    env = gym.make(ENV_ID, terrain="step", friction="high")
    policy = LearnedPolicy.load(env, SHIPPED)
    result = run_episode(env, policy, seed=0)
    env.close()
    assert result["success_rate"] == 1.0
    assert np.isfinite(result["mean_reward"]) and result["slip_per_meter"] > 0


@pytest.mark.parametrize("folder", [SHIPPED, SHIPPED_SMAC_PPO], ids=lambda f: f.name)
def test_shipped_models_match_their_committed_hyperparameter_files(folder):
    """A shipped model is the product of its YAML as committed (no silent drift)."""
    saved = yaml.safe_load((folder / "config.yml").read_text())
    committed = train_script.resolve_config(train_script.parse_args(
        ["--algo", saved["algo"], "--env-id", saved["env_id"], "--seed", str(saved["seed"]),
         "--hyperparams", str(ROOT / saved["hyperparams_file"])]))
    assert committed == saved
    assert json.loads((folder / "run.json").read_text())["timesteps"] >= saved["n_timesteps"]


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

    from smac_gym.policies import SMACPolicy

    plain = gym.make(ENV_ID, terrain="step")
    expected = commands(plain, SMACPolicy(plain))
    assert np.ptp(expected[-30:], axis=1).max() > 0.3  # SMAC did vary the wheels' speeds
    wrapped = ResidualSpeedAction(gym.make(ENV_ID, terrain="step"), base="smac", scale=0.5)
    np.testing.assert_allclose(commands(wrapped), expected, atol=1e-6)


def test_learned_policy_names_must_match_the_model_folder():
    from smac_gym.evaluation import make_policy

    env = gym.make(ENV_ID, terrain="hill")
    with pytest.raises(ValueError, match="holds a ppo model, not smac\\+ppo"):
        make_policy("smac+ppo", env, SHIPPED)
    with pytest.raises(ValueError, match="holds a ppo model, not sac"):
        make_policy("sac", env, SHIPPED)
    assert isinstance(make_policy("ppo", env, SHIPPED), LearnedPolicy)
    env.close()


@pytest.mark.slow
def test_training_benchmark_reports_every_mode():
    spec = importlib.util.spec_from_file_location("bench_train",
                                                  ROOT / "agents" / "bench_train.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    summary = bench.main(["--steps", "128", "--repeats", "1"])
    modes = ("rollouts", "rollouts_pinned", "lockstep")
    for mode in modes:
        assert len(summary[mode]["fps_excluding_evaluation"]) == 1
        assert summary[mode]["fps_excluding_evaluation"][0] > 0
    assert summary["rollouts"]["cpu_pinning"] is None
    assert summary["rollouts_pinned"]["cpu_pinning"] == summary["lockstep"]["cpu_pinning"] == \
        cpu_plan(2, pin=True)
    assert summary["rollouts"]["rollouts"] == summary["rollouts_pinned"]["rollouts"] == \
        "in the env processes"
    assert summary["lockstep"]["rollouts"] == "lockstep"
    # something polls once two CPUs hold the envs
    assert summary["lockstep"]["busy_wait"] == (len(available_cpus() or []) > 1)
    assert set(summary["over_lockstep"]) == {"rollouts", "rollouts_pinned"}
    assert len(summary["envs_only"]["env_steps_per_s"]) == 1
    assert summary["envs_only"]["env_steps_per_s"][0] > 0
    assert set(summary["of_envs_only"]) == set(modes)
