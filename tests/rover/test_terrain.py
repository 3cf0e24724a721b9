import numpy as np
import pytest

from smac_gym.rover.terrain import (
    COURSE_X,
    FLAT_START_END,
    LAST_GOAL_X,
    PRESETS,
    RESOLUTION,
    Terrain,
)


def test_presets_share_the_grid_and_start_flat():
    for name in PRESETS:
        terrain = Terrain.preset(name, np.random.default_rng(0))
        assert terrain.x[0] == pytest.approx(COURSE_X[0])
        assert np.allclose(np.diff(terrain.x), RESOLUTION)
        assert np.all(terrain.height(np.linspace(-1.0, 0.6, 50), "left") == 0.0)
        assert terrain.x[0] < 0 < terrain.goal_x < terrain.x[-1]


def test_obstacle_heights():
    assert Terrain.preset("step").height(2.0) == pytest.approx(0.08)
    assert Terrain.preset("step").height(0.99) == pytest.approx(0.0)
    assert Terrain.preset("hill").max_height == pytest.approx(0.08, abs=1e-3)
    assert Terrain.preset("smooth_step").height(3.0) == pytest.approx(0.08)
    rocks = Terrain.preset("rocks")
    assert not np.allclose(rocks.z_left, rocks.z_right)  # a different rock per side


def test_the_sand_pool_obstacles_are_rigid_and_shaped_as_documented():
    bricks = Terrain.preset("brick_step")
    assert bricks.height(1.3) == pytest.approx(0.065) and bricks.height(1.7) == 0.0
    on_bricks = np.flatnonzero(bricks.z_left > 0)
    assert bricks.rigid_left[on_bricks].all() and not bricks.rigid_left[bricks.z_left == 0].any()
    assert (on_bricks[-1] - on_bricks[0] + 1) * RESOLUTION == pytest.approx(0.67, abs=0.011)
    # the wooden hill is the hill's shape, rigid; the indoor hill stays soil on a soil ground
    wood, hill = Terrain.preset("wooden_hill"), Terrain.preset("hill")
    assert np.array_equal(wood.z_left, hill.z_left) and not hill.rigid_left.any()
    assert np.array_equal(wood.rigid_left, wood.z_left > 1e-9)
    stones = Terrain.preset("stones")
    assert not np.allclose(stones.z_left, stones.z_right)  # different stones per side
    for z, rigid in ((stones.z_left, stones.rigid_left), (stones.z_right, stones.rigid_right)):
        assert 0.035 <= z.max() <= 0.06 and np.array_equal(rigid, z > 1e-9)
        # partly buried: they leave the ground steeply, where a stone on the surface would not
        slope = np.degrees(np.arctan(np.abs(np.diff(z)) / RESOLUTION))
        assert 45.0 < slope.max() < 70.0


def test_unknown_preset_lists_the_valid_ones():
    with pytest.raises(ValueError, match="smooth_step"):
        Terrain.preset("moon")


def test_random_course_is_seeded():
    a = Terrain.preset("random", np.random.default_rng(3))
    b = Terrain.preset("random", np.random.default_rng(3))
    c = Terrain.preset("random", np.random.default_rng(4))
    np.testing.assert_array_equal(a.z_left, b.z_left)
    assert not np.array_equal(a.z_left, c.z_left)
    assert np.ptp(a.z_left) > 0.02


def test_from_profile_interpolates_and_extends():
    terrain = Terrain.from_profile([0.0, 1.0, 1.5, 2.0], [0.0, 0.0, 0.1, 0.1])
    assert terrain.height(1.25) == pytest.approx(0.05)
    assert terrain.height(5.0) == pytest.approx(0.1)  # held at the last value
    assert terrain.goal_x == pytest.approx(1.5 + 0.6)
    right = Terrain.from_profile([0.0, 3.0], [0.0, 0.0], right=([0.0, 1.0, 1.1], [0.0, 0.0, 0.05]))
    assert right.height(2.0, "left") == 0.0 and right.height(2.0, "right") == pytest.approx(0.05)


@pytest.mark.parametrize(
    "x, z, message",
    [([0.0, np.nan, 2.0], [0.0, 0.0, 0.0], "NaN"),
     ([0.0, 2.0, 1.0], [0.0, 0.0, 0.0], "increasing"),
     ([0.0, 1.0], [0.0], "equal length"),
     ([0.0, 0.3, 2.0], [0.0, 0.1, 0.1], "departs from z = 0 by \\+100.0 mm at x = 0.30 m"),
     ([0.0, 1.0, 2.0], [0.0, 0.0, 5.0], "heights")],
)
def test_bad_profiles_are_refused(x, z, message):
    with pytest.raises(ValueError, match=message):
        Terrain.from_profile(x, z)


def test_wheel_centre_path_is_the_dilated_ground():
    r = 0.08
    x, zc = Terrain.preset("step").wheel_centre_path(r)
    at = lambda q: float(np.interp(q, x, zc))  # noqa: E731
    assert at(0.5) == pytest.approx(r)  # flat, far from the step
    assert at(1.5) == pytest.approx(0.08 + r)  # on top
    # centre 4 cm before the step edge (x = 1.0): the upper corner lifts it
    assert at(0.96) == pytest.approx(0.08 + np.sqrt(r**2 - 0.04**2), abs=2e-3)
    assert np.all(np.diff(zc) >= -1e-12)  # never dips on a step up
    _, hill = Terrain.preset("hill").wheel_centre_path(r)
    assert hill.max() == pytest.approx(0.08 + r, abs=1e-3)


def test_a_measured_start_area_is_levelled_within_the_tolerance():
    rng = np.random.default_rng(0)
    x = np.linspace(-1.5, 3.0, 451)
    hill = np.where((x > 1.0) & (x < 1.6), 0.04 * (1 - np.cos(2 * np.pi * (x - 1.0) / 0.6)), 0.0)
    for _ in range(40):
        noisy = hill + rng.normal(0.0, 1e-3, x.shape).clip(-4e-3, 4e-3)  # a laser scan's noise
        terrain = Terrain.from_profile(x, noisy)
        start = terrain.x <= FLAT_START_END
        assert not terrain.z_left[start].any()
        assert np.abs(np.diff(terrain.z_left)).max() < 0.02  # no step where the levelling ends
        assert 1.6 < terrain.goal_x <= LAST_GOAL_X  # noise past the hill: still a goal
    with pytest.raises(ValueError, match="departs from z = 0 by \\+8.0 mm at x = 0.20 m"):
        Terrain.from_profile(x, np.where(np.abs(x - 0.2) < 1e-9, 0.008, 0.0) + hill)


@pytest.mark.parametrize("x, z, message", [
    (np.linspace(10.0, 20.0, 11), np.zeros(11), "starts at x = 10 m"),  # not the course's x
    (np.linspace(0.0, 2000.0, 201), np.where(np.linspace(0, 2000, 201) > 1000, 0.08, 0.0),
     "beyond the course's end"),  # millimetres
])
def test_a_profile_that_does_not_cover_the_course_is_refused(x, z, message):
    with pytest.raises(ValueError, match=message):
        Terrain.from_profile(x, z)


@pytest.mark.parametrize("goal_x", [0.0, 0.6, 1.2, 9.0])
def test_a_goal_not_past_the_start_and_the_obstacle_is_refused(goal_x):
    x = np.array([-1.5, 1.0, 1.5, 8.5])
    with pytest.raises(ValueError, match="goal_x"):
        Terrain.from_profile(x, np.array([0.0, 0.0, 0.05, 0.05]), goal_x=goal_x)

