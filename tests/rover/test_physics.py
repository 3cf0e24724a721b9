"""Physics sanity with the uniform-speed baseline at high friction (issue: the rover env)."""

import numpy as np
import pytest

from tests.helpers import rollout, slip_per_meter

#: Plausible bound on the body's height above the ground under it, m (nominal 0.25).
MAX_BODY_CLEARANCE = 0.40


def test_flat_ground_barely_slips(make_env, uniform):
    env = make_env(terrain="flat", sensor_noise=0.0)
    rover = env.unwrapped
    steps = rollout(env, uniform(env), seed=0)
    assert steps[-1][-1]["is_success"]
    assert slip_per_meter(steps, rover.dt) < 0.02
    rockers = np.array([[o[rover.obs_slices["rocker_angle_left"]][0],
                         o[rover.obs_slices["rocker_angle_right"]][0]] for o, *_ in steps])
    assert np.abs(rockers).max() < np.radians(0.5)


@pytest.mark.integration
@pytest.mark.parametrize("terrain", ["step", "hill", "smooth_step"])
def test_uniform_speed_crosses_the_obstacles(make_env, uniform, terrain):
    env = make_env(terrain=terrain)
    results = [rollout(env, uniform(env), seed=seed) for seed in range(5)]
    successes = sum(steps[-1][-1]["is_success"] for steps in results)
    assert successes == 5
    if terrain == "step":
        flat = rollout(make_env(terrain="flat"), uniform(env), seed=0)
        step_slip = np.mean([slip_per_meter(s, env.unwrapped.dt) for s in results])
        assert step_slip > 10 * slip_per_meter(flat, env.unwrapped.dt)


def _random_action_episodes(make_env, episodes, max_steps):
    env = make_env(terrain="random")
    rover = env.unwrapped
    env.action_space.seed(0)
    highest = 0.0
    for seed in range(episodes):
        obs, _ = env.reset(seed=seed)
        for _ in range(max_steps):
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            assert np.all(np.isfinite(obs)) and np.isfinite(reward)
            for key, value in info.items():
                if isinstance(value, np.ndarray) and key != "contact_angle":
                    assert np.all(np.isfinite(value)), key
            # NaN marks a wheel in the air, and only that
            touching = info["contact_normal_force"] > 0.0
            assert np.array_equal(np.isfinite(info["contact_angle"]), touching)
            x, _, z = info["base_position"]
            ground = max(rover.terrain.height(x, "left"), rover.terrain.height(x, "right"))
            highest = max(highest, z - ground)
            if terminated or truncated:
                break
    assert highest < MAX_BODY_CLEARANCE


@pytest.mark.integration
def test_random_actions_on_random_terrain(make_env):
    _random_action_episodes(make_env, episodes=12, max_steps=120)


@pytest.mark.slow
def test_random_actions_full_episodes(make_env):
    _random_action_episodes(make_env, episodes=50, max_steps=1000)
