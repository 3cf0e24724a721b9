"""PPO's rollouts collected in the env processes (`smac_gym.rl.rollouts`)."""

import numpy as np
import pytest
import torch
from gymnasium import spaces
from stable_baselines3.common.policies import ActorCriticPolicy

from smac_gym.policies.learned import ObservationNormalizer
from smac_gym.rl.rollouts import RolloutCollector, RolloutPPO, RolloutVecEnv
from smac_gym.rl.training import _training_env, course_kwargs, load_hyperparams, make_vec_env
from tests.helpers import ENV_ID, ROOT, ShortEpisodes


def policy_for(observation_space, action_space) -> ActorCriticPolicy:
    return ActorCriticPolicy(observation_space, action_space, lambda _: 1e-3)


def test_collector_resets_stacks_and_bootstraps_as_sb3s_wrappers_do():
    actor = RolloutCollector(ShortEpisodes(), frame_stack=2, rank=1)
    actor.reset()
    policy = policy_for(spaces.Box(-10.0, 10.0, (4,), np.float32), actor.action_space)
    normalize = ObservationNormalizer(np.array([1.0, 0.0]), np.array([4.0, 1.0]), 5.0, 0.0)
    rollout = actor.collect_rollout(8, policy, normalize, seeds=[0, 3])

    # episode 0 (steps 0-2) is cut off by time, episode 1 (3-5) terminates, episode 2 goes on
    assert rollout.dones.tolist() == [False, False, True, False, False, True, False, False]
    assert rollout.episode_starts.tolist() == [True, False, False, True, False, False, True,
                                               False]
    norm = [normalize(np.array(o, np.float32)) for o in ([0, 0], [1, 0], [2, 0], [3, 0])]
    np.testing.assert_array_equal(rollout.observations[0], [0, 0, *norm[0]])  # zeros first
    np.testing.assert_array_equal(rollout.observations[2], [*norm[1], *norm[2]])
    terminal = rollout.infos[2]["terminal_observation"]
    np.testing.assert_array_equal(terminal, [*norm[2], *norm[3]])
    assert rollout.infos[2]["TimeLimit.truncated"] and not rollout.infos[5]["TimeLimit.truncated"]
    with torch.no_grad():
        bootstrap = policy.predict_values(torch.as_tensor(terminal[None])).item()
    assert rollout.terminal_values[2] == pytest.approx(bootstrap, rel=1e-6)
    assert rollout.terminal_values[[0, 1, 3, 4, 5, 6, 7]].tolist() == [0.0] * 7
    np.testing.assert_array_equal(rollout.raw_observations[2], [0, 1])  # the next episode's first
    # rewards are the clipped actions; values and log-probabilities are the policy's
    np.testing.assert_allclose(rollout.rewards, np.clip(rollout.actions[:, 0], -1, 1))
    with torch.no_grad():
        values, log_probs, _ = policy.evaluate_actions(torch.as_tensor(rollout.observations),
                                                       torch.as_tensor(rollout.actions))
    np.testing.assert_allclose(rollout.values, values.flatten().numpy(), rtol=1e-5)
    np.testing.assert_allclose(rollout.log_probs, log_probs.numpy(), rtol=1e-5)
    # the next rollout goes on from where this one stopped, and is seeded by the env's rank
    assert actor.collect_rollout(1, policy, normalize, seeds=[0, 3]).observations[0].tolist() \
        == rollout.last_observation.tolist()
    again = RolloutCollector(ShortEpisodes(), frame_stack=2, rank=0)
    again.reset()
    np.testing.assert_array_equal(again.collect_rollout(8, policy, normalize, [3, 0]).actions,
                                  rollout.actions)


def test_collector_follows_steps_taken_outside_rollouts():
    actor = RolloutCollector(ShortEpisodes(), frame_stack=2)
    with pytest.raises(RuntimeError, match="reset"):
        actor.collect_rollout(1, policy_for(spaces.Box(-10, 10, (4,)), actor.action_space),
                              ObservationNormalizer(np.zeros(2), np.ones(2), 10.0, 0.0), [0])
    actor.reset()
    actor.step(np.zeros(1, np.float32))
    assert [f.tolist() for f in actor.frames] == [[0, 0], [1, 0]] and not actor.episode_start
    for _ in range(2):  # the episode ends at its third step; SB3's vector env then resets it
        actor.step(np.zeros(1, np.float32))
    actor.reset()
    assert [f.tolist() for f in actor.frames] == [[0, 1]] and actor.episode_start


def test_ppo_refuses_a_vector_env_that_does_not_collect():
    from stable_baselines3.common.vec_env import DummyVecEnv

    model = RolloutPPO("MlpPolicy", DummyVecEnv([ShortEpisodes]), n_steps=8, batch_size=8,
                       device="cpu")
    with pytest.raises(TypeError, match="RolloutVecEnv"):
        model.learn(8)


@pytest.mark.integration  # a full traverse (or a subprocess)
def test_ppo_rollout_buffer_replays_in_the_env():
    """What RolloutPPO puts in PPO's buffer is what the rover env does with those actions."""
    config = load_hyperparams(ROOT / "agents" / "hyperparams" / "ppo.yml", ENV_ID)
    env_kwargs = {**config["env_kwargs"], "terrain": "step", "max_episode_steps": 25}
    venv = make_vec_env(ENV_ID, 2, 11, env_kwargs, {"norm_obs": True, "norm_reward": False,
                                                    "gamma": 0.95}, frame_stack=2,
                        residual=config["residual"], rollouts=True)
    assert isinstance(venv.unwrapped, RolloutVecEnv)
    # the model seeds the envs too (SB3's set_random_seed): with the same seed as make_vec_env
    model = RolloutPPO("MlpPolicy", venv, n_steps=30, batch_size=60, n_epochs=1, seed=11,
                       gamma=0.95, device="cpu", policy_kwargs={"log_std_init": -1.0})
    _, callback = model._setup_learn(60, None)
    callback.on_training_start(locals(), globals())
    normalize = ObservationNormalizer.from_vec_normalize(model.get_vec_normalize_env())
    assert model.collect_rollouts(model.env, callback, model.rollout_buffer, 30)
    venv.close()
    buffer = model.rollout_buffer
    assert model.num_timesteps == 60 and buffer.full

    for k in range(2):
        env = _training_env(k, 11, ENV_ID, config["residual"], course_kwargs(env_kwargs))
        stack = np.zeros(2 * env.observation_space.shape[0], np.float32)
        observation, _ = env.reset(seed=11 + k)
        for t in range(30):
            stack = np.concatenate([stack[len(observation):], normalize(observation)])
            np.testing.assert_array_equal(buffer.observations[t, k], stack)
            assert buffer.episode_starts[t, k] == (t in (0, 25))
            clipped = np.clip(buffer.actions[t, k], -1.0, 1.0)
            observation, reward, terminated, truncated, _ = env.step(clipped)
            if t == 24:  # the time limit, bootstrapped with the critic
                assert truncated and not terminated
                terminal = np.concatenate([stack[len(observation):], normalize(observation)])
                with torch.no_grad():
                    reward += 0.95 * model.policy.predict_values(
                        torch.as_tensor(terminal[None])).item()
                observation, _ = env.reset()
                stack[:] = 0.0
            assert buffer.rewards[t, k] == pytest.approx(reward, rel=1e-5, abs=1e-6)
        env.close()
    with torch.no_grad():
        values, log_probs, _ = model.policy.evaluate_actions(
            torch.as_tensor(buffer.observations.reshape(60, -1)),
            torch.as_tensor(buffer.actions.reshape(60, -1)))
    np.testing.assert_allclose(buffer.values.reshape(60), values.flatten().numpy(), rtol=1e-4,
                               atol=1e-6)
    np.testing.assert_allclose(buffer.log_probs.reshape(60), log_probs.numpy(), rtol=1e-4)
