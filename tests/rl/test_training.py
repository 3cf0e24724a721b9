"""Training: the script, saving, loading and resuming, imitation, the critic warm-up."""

import json

import gymnasium as gym
import numpy as np
import pytest
import yaml

from smac_gym.evaluation.episode import run_episode
from smac_gym.policies import UniformSpeedPolicy
from smac_gym.policies.learned import LearnedPolicy
from smac_gym.rl.training import load_hyperparams, make_vec_env
from tests.helpers import ENV_ID, ROOT, SHIPPED, SHIPPED_SMAC_PPO, load_script


def _load_train_script():
    module = load_script(ROOT / "agents" / "train.py", "train")
    return module


train_script = _load_train_script()


def tiny_hyperparams(tmp_path, algo):
    """The shipped YAML's entry, shrunk to a few hundred steps (one eval course, one seed)."""
    config = load_hyperparams(ROOT / "agents" / "hyperparams" / f"{algo}.yml", ENV_ID, algo)
    config["eval"] = {"courses": [["step", "high"]], "episodes": 1, "seed": 7, "freq": 10**6}
    config["checkpoint_freq"] = 128
    if algo == "ppo":
        config["algo_kwargs"].update(n_steps=64, batch_size=64, n_epochs=2)
        if "imitation" in config:
            config["imitation"].update(iterations=2, episodes=1, epochs=2, critic_warmup=128)
    else:
        config["algo_kwargs"].update(learning_starts=50, batch_size=32, buffer_size=1000)
    path = tmp_path / f"{algo}.yml"
    path.write_text(yaml.safe_dump({"algo": algo, "env_ids": [ENV_ID], **config}))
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


@pytest.mark.integration
def test_ppo_trains_saves_loads_and_resumes(tmp_path):
    out = tmp_path / "ppo"
    hyper = tiny_hyperparams(tmp_path, "ppo")
    run = train_script.main(["--algo", "ppo", "--timesteps", "256", "--n-envs", "2", "--seed",
                             "3", "--out", str(out), "--hyperparams", str(hyper),
                             "--no-progress"])
    assert run["timesteps"] == 256 and run["fps"] > 0
    assert run["rollouts"] == "in the env processes"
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
                             str(checkpoint), "--no-progress"])
    assert run["timesteps"] == 384 and run["timesteps_this_run"] == 256
    check_round_trip(resumed)


def test_residual_target_inverts_the_residual_command():
    from smac_gym.rl.imitation import residual_target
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


@pytest.mark.integration
def test_imitating_the_oracle_teaches_the_hill():
    """Two DAgger iterations on the hill: the student, from sensors alone, slips far less
    than uniform speed there; the observation statistics are then fixed."""
    from smac_gym.policies.learned import ObservationNormalizer
    from smac_gym.rl.imitation import FixedRunningMeanStd, imitate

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
    from smac_gym.rl.imitation import imitate

    model, residual = _tiny_ppo({"terrain": "flat"})
    env = gym.make(ENV_ID, terrain="flat")
    with pytest.raises(ValueError, match="valid: oracle, smac"):
        imitate(model, env, "teacher", 2, residual)
    with pytest.raises(ValueError, match="per-wheel corrections"):
        imitate(model, env, "oracle", 2, {**residual, "zero_mean": True})
    env.close()


def test_critic_warmup_holds_the_actor_and_trains_the_critic():
    import torch

    from smac_gym.rl.training import CriticWarmup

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


@pytest.mark.integration
def test_sac_trains_saves_and_loads(tmp_path):
    out = tmp_path / "sac"
    run = train_script.main(["--algo", "sac", "--timesteps", "200", "--n-envs", "1", "--out",
                             str(out), "--hyperparams", str(tiny_hyperparams(tmp_path, "sac")),
                             "--no-progress"])
    assert run["timesteps"] == 200
    check_round_trip(out)


def test_a_recipe_names_its_env_ids_and_algorithm(tmp_path):
    recipe = ROOT / "agents" / "hyperparams" / "ppo.yml"
    with pytest.raises(ValueError, match="RockerBogie-v0"):
        load_hyperparams(recipe, "smac_gym/Nope-v0")
    with pytest.raises(ValueError, match="a ppo recipe, not sac"):
        load_hyperparams(recipe, ENV_ID, "sac")
    zoo_style = tmp_path / "zoo.yml"  # rl-zoo3's format: keyed by env id
    zoo_style.write_text(yaml.safe_dump({ENV_ID: {"n_timesteps": 100, "policy": "MlpPolicy"}}))
    with pytest.raises(ValueError, match="not a smac_gym training recipe"):
        load_hyperparams(zoo_style, ENV_ID)


@pytest.mark.parametrize("folder", [SHIPPED, SHIPPED_SMAC_PPO], ids=lambda f: f.name)
def test_shipped_models_match_their_committed_hyperparameter_files(folder):
    """A shipped model is the product of its YAML as committed (no silent drift)."""
    saved = yaml.safe_load((folder / "config.yml").read_text())
    committed = train_script.resolve_config(train_script.parse_args(
        ["--algo", saved["algo"], "--env-id", saved["env_id"], "--seed", str(saved["seed"]),
         "--hyperparams", str(ROOT / saved["hyperparams_file"])]))
    assert committed == saved
    assert json.loads((folder / "run.json").read_text())["timesteps"] >= saved["n_timesteps"]


@pytest.mark.slow
def test_training_benchmark_reports_training_against_the_envs_alone():
    bench = load_script(ROOT / "agents" / "bench_train.py", "bench_train")
    summary = bench.main(["--steps", "128", "--repeats", "1"])
    assert len(summary["envs_only"]) == len(summary["training"]) == 1
    assert summary["envs_only"][0] > 0 and summary["training"][0] > 0
    assert summary["of_envs_only"] == [round(summary["training"][0] / summary["envs_only"][0], 3)]
