"""Soft soil in the simulator: grounds, rigid obstacles on soil, ruts, ground truth, the rig."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from smac_gym import GROUND_PRESETS, SOIL_PRESETS, Ground, Soil, Terrain
from smac_gym.rover.rig import run_rig
from smac_gym.rover.soil import MAX_SINKAGE, equilibrium
from smac_gym.rover.state import SOIL_READINGS
from smac_gym.rover.terrain import course_grid
from tests.helpers import ENV_ID

SOIL_INFO = SOIL_READINGS


def drive(env, seed, steps, options=None, command=0.47):
    """Infos of ``steps`` steps at one wheel speed (a fraction of ω_max) after a reset."""
    _, reset_info = env.reset(seed=seed, options=options)
    infos = [env.step(np.full(6, command, np.float32))[4] for _ in range(steps)]
    return reset_info, infos


def board(height=0.05, x0=1.0, length=0.6):
    x = np.array([-1.5, x0 - 1e-4, x0, x0 + length, x0 + length + 1e-4, 8.5])
    z = np.array([0.0, 0.0, height, height, 0.0, 0.0])
    return Terrain.from_profile(x, z, rigid=np.array([0, 0, 1, 1, 0, 0], dtype=bool))


def test_grounds_by_name_and_soil_objects():
    assert Ground.make("sand").soil == SOIL_PRESETS["dry_sand"]
    for name in SOIL_PRESETS:
        assert Ground.make(name).soil is SOIL_PRESETS[name]
    assert Ground.make("high").soil is None and Ground.make(0.7).friction == 0.7
    mine = Soil("mine", n=1.0, k_c=0.0, k_phi=1e6, cohesion=500.0, friction_angle=30.0,
                shear_modulus=0.01)
    assert Ground.make(mine).soil is mine
    with pytest.raises(ValueError, match="lete_sand, ding2011_simulant"):
        Ground.make("mud")


def test_the_presets_say_which_parts_are_rigid():
    step, hill, rocks = (Terrain.preset(n) for n in ("step", "hill", "rocks"))
    assert step.rigid_left[step.x >= 1.0].all() and not step.rigid_left[step.x < 1.0].any()
    assert not hill.rigid_left.any() and not hill.rigid_right.any()
    assert np.array_equal(rocks.rigid_left, rocks.z_left > 1e-6)
    assert np.array_equal(rocks.rigid_right, rocks.z_right > 1e-6)
    course = board()
    assert course.rigid_left[(course.x > 1.01) & (course.x < 1.59)].all()
    assert not course.rigid_left[course.x < 0.99].any()
    with pytest.raises(ValueError, match="rigid mask"):
        Terrain.from_profile([0.0, 9.0], [0.0, 0.0], rigid=[True])


def test_a_random_courses_sharp_steps_are_rigid():
    course = Terrain.preset("random", np.random.default_rng(3))
    steps = np.nonzero(np.abs(np.diff(course.z_left)) > 0.015)[0]  # sharp steps
    assert len(steps) and course.rigid_left[steps + 1].all()


def test_check_env_passes_on_sand(make_env):
    check_env(make_env(terrain="hill", friction="sand").unwrapped, skip_render_check=True)


@pytest.mark.parametrize("friction", ["sand", "ding2011_simulant"])
def test_the_rover_rests_and_drives_on_soil_with_finite_ground_truth(make_env, friction):
    env = make_env(terrain="flat", friction=friction)
    reset_info, infos = drive(env, 0, 60)
    assert np.all((0.003 < reset_info["sinkage"]) & (reset_info["sinkage"] < 0.025))
    for info in infos:
        for key in SOIL_INFO:
            assert info[key].shape == (6,) and np.isfinite(info[key]).all()
    last = infos[-1]
    assert last["base_position"][0] > 0.25  # it drives
    support = np.mean([info["soil_normal_force"].sum() for info in infos[10:]])
    assert support == pytest.approx(15.2 * 9.81, rel=0.05)  # the soil carries the rover
    np.testing.assert_array_equal(last["contact_normal_force"], last["soil_normal_force"])
    slip = np.mean([info["slip_ratio"] for info in infos[20:]])
    assert 0.02 < slip < 0.4  # a driven wheel on sand needs slip to make thrust


def test_rigid_ground_reports_zero_soil_and_keeps_its_contact(make_env):
    reset_info, infos = drive(make_env(terrain="flat", friction="high"), 0, 5)
    np.testing.assert_array_equal(reset_info["sinkage"], 0.0)
    for key in SOIL_INFO:
        np.testing.assert_array_equal(infos[-1][key], 0.0)
    assert infos[-1]["contact_normal_force"].sum() > 100


def test_following_wheels_run_in_the_front_wheels_rut_and_reset_smooths_it(make_env):
    env = make_env(terrain="flat", friction="sand")
    drive(env, 0, 120)
    soil = env.unwrapped.sim.soil
    x = env.unwrapped.terrain.x
    behind = (x > 0.5) & (x < 0.8)  # passed by all three wheels of each side
    rut = np.array(soil.rut[0])[behind]
    assert rut.min() > 0.01
    env.reset(seed=1)
    assert not np.any(soil.rut)


@pytest.mark.parametrize("friction", ["sand", "lete_sand"])
def test_a_rover_at_rest_stays_put_and_leaves_no_rut(make_env, friction):
    env = make_env(terrain="flat", friction=friction)
    reset_info, infos = drive(env, 0, 40, command=0.0)
    assert not np.any(env.unwrapped.sim.soil.rut)
    np.testing.assert_allclose(infos[-1]["sinkage"], reset_info["sinkage"], atol=5e-4)
    assert np.abs(infos[-1]["drawbar_pull"]).max() < 0.5  # no chatter
    assert abs(infos[-1]["base_position"][0] - reset_info["base_position"][0]) < 0.01


def test_reset_restores_the_soil_so_a_seed_replays_exactly(make_env):
    env = make_env(terrain="hill", friction="sand")
    first = drive(env, 5, 80)[1]
    second = drive(env, 5, 80)[1]
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(a["wheel_centres"], b["wheel_centres"])
        np.testing.assert_array_equal(a["sinkage"], b["sinkage"])


@pytest.mark.integration  # a full traverse (or a subprocess)
def test_a_wheel_on_a_rigid_board_is_carried_by_the_board_not_the_soil(make_env):
    env = make_env(terrain=board(), friction="sand")
    _, infos = drive(env, 0, 400)
    on_board = [(info, k) for info in infos for k in range(6)
                if 1.1 < info["wheel_centres"][k, 0] < 1.5
                and info["wheel_centres"][k, 2] > 0.05 + 0.07]
    assert on_board, "no wheel reached the top of the board"
    assert all(info["sinkage"][k] == 0.0 for info, k in on_board)


@pytest.mark.integration  # a full traverse (or a subprocess)
def test_slip_rises_with_the_slope(make_env):
    env = make_env(terrain="flat", friction="sand")

    def mean_slip(degrees):
        x = np.arange(-1.5, 8.5, 0.01)
        ramp = Terrain.from_profile(x, np.tan(np.radians(degrees)) * np.clip(x - 1.0, 0, 1.2))
        infos = drive(env, 0, 250, {"terrain": ramp})[1]
        # the body over the ramp (its front wheels 0.3 m up it and beyond)
        return np.mean([info["slip_ratio"] for info in infos
                        if 1.0 < info["base_position"][0] < 2.2])

    assert mean_slip(7.5) > mean_slip(2.5) + 0.1


def test_the_pybullet_rig_agrees_with_the_model():
    soil = SOIL_PRESETS["ding2011_simulant"]
    rig = run_rig(soil, 0.15735, 0.165, 80.0, 0.3)
    sinkage, forces = equilibrium(soil, 0.15735, 0.165, 80.0, 0.3)
    assert rig.sinkage == pytest.approx(float(sinkage[0]), rel=0.05)
    assert rig.drawbar_pull == pytest.approx(float(forces.drawbar_pull[0]), rel=0.05)
    assert rig.driving_torque == pytest.approx(float(forces.resistive_torque[0]), rel=0.05)


def test_every_soil_preset_is_a_ground():
    for name in SOIL_PRESETS:
        assert GROUND_PRESETS[name].soil is SOIL_PRESETS[name]
    env = gym.make(ENV_ID, terrain="flat", friction="lete_sand")
    try:
        _, infos = drive(env, 0, 20)
        assert np.isfinite(infos[-1]["sinkage"]).all()
    finally:
        env.close()


def test_a_deep_dip_in_the_soil_leaves_the_rigid_surfaces_where_they_are(make_env):
    """The soil's bed lies 0.2 m under its surface; where that would fall below the
    heightfield's range PyBullet re-centred the whole heightfield, raising every board."""
    x = course_grid()
    board = (x >= 1.0) & (x < 3.0)
    z = np.where(board, 0.05, 0.0)
    z[(x > 5.0) & (x < 5.5)] = -0.45
    course = Terrain.from_profile(x, z, rigid=board, goal_x=7.0)
    env = make_env(terrain=course, friction="sand")
    env.reset(seed=0)
    client = env.unwrapped.sim.client
    for px, expected in ((2.0, 0.05), (4.0, -0.2)):  # the board's top, the bed under sand
        hit = client.rayTest([px, 0.3, 1.0], [px, 0.3, -1.0])[0]
        assert hit[3][2] == pytest.approx(expected, abs=2e-3), px


#: A soil too soft to carry the rover: still sinking after the settling second.
SOFT = Soil("soft", n=1.1, k_c=0.0, k_phi=1e4, cohesion=1040.0, friction_angle=28.0,
            shear_modulus=0.01)


def test_a_soil_the_rover_cannot_rest_on_is_refused_not_started(make_env):
    """A stiff clay (cohesion 100 kPa) threw the settling rover 0.27 m: the episode
    then ended at its first step.  Such a world is an error (here the contact's rates say so
    first), so is a soil the rover still sinks into, and a reset onto either keeps the world
    the env had."""
    clay = Soil("stiff", n=1.1, k_c=0.99e3, k_phi=1528.43e3, cohesion=1e5,
                friction_angle=28.0, shear_modulus=0.01)
    with pytest.raises(ValueError, match="too stiff for the explicit soil contact"):
        gym.make(ENV_ID, friction=clay)
    with pytest.raises(ValueError, match="does not come to rest"):
        gym.make(ENV_ID, friction=SOFT)
    env = make_env(friction="sand")
    first, _ = env.reset(seed=0)
    with pytest.raises(ValueError, match="does not come to rest"):
        env.reset(seed=0, options={"friction": SOFT})
    again, info = env.reset(seed=0)
    assert info["ground"] == "sand"
    np.testing.assert_array_equal(first, again)


def test_a_wheel_buried_past_the_models_depth_stalls_and_the_bed_is_no_road(make_env):
    """A soil too soft to carry a driving wheel within `MAX_SINKAGE` radii let the wheels
    sink to the rigid bed 0.2 m down, where the rover then drove on at wood's friction
    (1.37 m more to the goal on flat, faster than its wheels turned).  A buried wheel
    stays buried: the rover creeps a few centimetres at most."""
    soft = Soil("soft", n=1.1, k_c=0.0, k_phi=1e5, cohesion=1040.0, friction_angle=28.0,
                shear_modulus=0.01)
    env = make_env(terrain="flat", friction=soft)
    radius = env.unwrapped.geometry.wheel_radius
    rim_speed = env.unwrapped.max_wheel_speed * radius
    _, infos = drive(env, 0, 200, command=1.0)
    x = np.array([info["base_position"][0] for info in infos])
    buried = np.flatnonzero([info["sinkage"].max() > MAX_SINKAGE * radius for info in infos])
    assert buried.size and buried[0] < 100  # the wheels do dig in past the model's depth
    assert x[-1] - x[buried[0]] < 0.15  # and then stay there (a stall, not a road)
    assert np.diff(x).max() / env.unwrapped.dt < rim_speed
    assert not infos[-1]["is_success"]


def test_after_a_first_reset_refused_the_env_resets_and_steps(make_env):
    """Gymnasium's passive checker, left without the first reset's data when it raised,
    made the first step raise TypeError."""
    env = make_env(terrain="flat")
    with pytest.raises(ValueError, match="does not come to rest"):
        env.reset(seed=0, options={"friction": SOFT})
    env.reset(seed=0)
    observation, *_ = env.step(np.zeros(6, np.float32))
    assert np.isfinite(observation).all()


def _rigid_start():
    """A flat course whose start area (and everything else) is a rigid board on the soil."""
    x = course_grid()
    return Terrain.from_profile(x, np.zeros_like(x), rigid=np.ones_like(x, dtype=bool))


def test_a_course_with_a_rigid_start_settles_the_rover_anew(make_env):
    """The start state settled on one course was restored on any other: a start on sand
    restored on a rigid start left the wheels sunk into the rigid surface."""
    env = make_env(terrain="flat", friction="sand")
    _, info = env.reset(seed=0)
    radius = env.unwrapped.geometry.wheel_radius
    assert info["wheel_centres"][:, 2].max() < radius - 0.005  # sunk into the sand
    _, info = env.reset(seed=0, options={"terrain": _rigid_start()})
    np.testing.assert_allclose(info["wheel_centres"][:, 2], radius, atol=2e-3)  # on the board
    assert np.all(info["sinkage"] == 0.0)


def test_a_start_the_rover_cannot_rest_on_is_refused_and_the_env_keeps_its_course(make_env):
    """A soft soil's rover rests on a rigid start but sinks into its own soil: a reset onto
    a soil start was refused, then the world before could not be rebuilt and the next reset
    raised PyBullet's "Couldn't restore state"."""
    board = _rigid_start()
    env = make_env(terrain=board, friction=SOFT)
    first, _ = env.reset(seed=0)
    with pytest.raises(ValueError, match="does not come to rest"):
        env.reset(seed=0, options={"terrain": "flat"})
    again, _ = env.reset(seed=0)
    assert env.unwrapped.terrain is board
    np.testing.assert_array_equal(first, again)


@pytest.mark.parametrize("values", [
    {"damping": 1e15},  # the edge Soil accepts
    {"friction_angle": 89.999, "k_phi": 9.8e7},
])
def test_a_soil_too_stiff_for_the_contacts_rate_is_refused_even_on_a_rigid_start(values):
    """Found by the soak: on a course starting on a rigid board the rover settled, then threw
    itself once its wheels met the soil (a body jump over 0.5 m in one step)."""
    soil = Soil("fuzzed", **{**dict(n=1.1, k_c=0.99e3, k_phi=1528.43e3, cohesion=1040.0,
                                    friction_angle=28.0, shear_modulus=0.01), **values})
    with pytest.raises(ValueError, match="too stiff for the explicit soil contact.*sim_hz"):
        gym.make(ENV_ID, terrain=_rigid_start(), friction=soil)
