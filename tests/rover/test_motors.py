"""The wheel motors: speed servos of finite stiffness, and the solver settings (issue 29)."""

import numpy as np
import pytest

from smac_gym.evaluation import metrics
from smac_gym.rover.sim import SIM_HZ, SOLVER_ITERATIONS
from tests.helpers import rollout, slip_per_meter


def test_solver_iterations_reach_the_physics_engine(make_env):
    env = make_env(terrain="flat", solver_iterations=37, sim_hz=480)
    sim = env.unwrapped.sim
    parameters = sim.client.getPhysicsEngineParameters()
    assert parameters["numSolverIterations"] == 37
    assert parameters["fixedTimeStep"] == pytest.approx(1 / 480)
    env.reset(options={"friction": "wood"})  # a new ground rebuilds the world with them
    assert sim.client.getPhysicsEngineParameters()["numSolverIterations"] == 37


def test_the_wheels_follow_their_commands_with_the_servo_s_droop(make_env):
    env = make_env(terrain="flat", sensor_noise=0.0)
    rover = env.unwrapped
    gain, limit = rover.geometry.drive_speed_gain, rover.geometry.max_wheel_torque
    env.reset(seed=0)
    for _ in range(30):  # 1.5 s at half speed on flat ground
        _, _, _, _, info = env.step(np.full(6, 0.5, dtype=np.float32))
    command = 0.5 * rover.max_wheel_speed
    assert np.all(np.abs(info["wheel_torque"]) <= limit)
    # in steady rolling, each wheel lags its command by its torque over the servo's stiffness
    np.testing.assert_allclose(info["wheel_speed"], command - info["wheel_torque"] / gain,
                               atol=0.02)
    # full reverse: the error (6 rad/s) asks for 38 N·m; the servo gives its limit, not more
    _, _, _, _, info = env.step(np.full(6, -1.0, dtype=np.float32))
    assert np.all(info["wheel_torque"] >= -limit) and info["wheel_torque"].min() < -0.5 * limit


@pytest.mark.slow
@pytest.mark.parametrize("terrain, friction", [("step", "high"), ("hill", "sand")])
def test_the_default_physics_stays_within_tolerance_of_a_four_times_finer_one(
        make_env, uniform, terrain, friction):
    """The guard of the convergence study (docs/environment.md): on two courses it found
    converged (the rigid step; the sand hill, the soil's forces applied per physics step),
    uniform speed's slip and energy per metre at the default lie within 5 % (or the CI) of a
    solve four times finer in rate and iterations."""
    def metrics_at(**physics):
        env = make_env(terrain=terrain, friction=friction, **physics)
        runs = [rollout(env, uniform(env), seed=seed) for seed in range(3)]
        slip = [slip_per_meter(steps, env.unwrapped.dt) for steps in runs]
        energy = [sum(s[-1]["energy"] for s in steps) / steps[-1][-1]["distance_travelled"]
                  for steps in runs]
        return slip, energy

    default = metrics_at()
    finer = metrics_at(sim_hz=4 * SIM_HZ, solver_iterations=4 * SOLVER_ITERATIONS)
    for name, mine, reference in zip(("slip", "energy"), default, finer, strict=True):
        deviation, within = metrics.deviation(mine, reference)
        assert within, f"{name} per metre deviates {100 * deviation:+.1f} % from the reference"
