"""The SMAC estimator and controller: kinematics, filter, profiler, policies."""

import numpy as np
import pytest

from smac_gym.evaluation import metrics
from smac_gym.rover.assets import urdf_path
from smac_gym.rover.geometry import SIDES, WHEEL_ORDER, RoverGeometry
from smac_gym.rover.kinematics import PlanarKinematics
from smac_gym.rover.terrain import Terrain
from smac_gym.smac.controller import WheelSpeedController
from smac_gym.smac.estimator import SMACEstimator, SMACParams
from smac_gym.smac.localization import MarkovLocalizer, motion_kernel, predict, update
from smac_gym.smac.terrain_profile import TerrainProfile
from tests.helpers import rollout


@pytest.fixture(scope="module")
def kinematics():
    return PlanarKinematics(RoverGeometry.from_urdf(urdf_path("rocker_bogie")))


def _observed_angles(rover, obs):
    return [float(obs[rover.obs_slices[name]][0]) for name in rover.suspension_names]


@pytest.mark.parametrize("env_id", ["smac_gym/RockerBogie-v0", "smac_gym/Crab-v0"])
@pytest.mark.parametrize("terrain", ["hill", "step", "rocks"])
def test_offsets_from_the_observation_match_the_wheel_centres(make_env, uniform, terrain, env_id):
    """Within 2 mm; on the rocks the planar view neglects the roll the sides differ by."""
    env = make_env(env_id, terrain=terrain, sensor_noise=0.0)
    rover = env.unwrapped
    kinematics = PlanarKinematics(rover.geometry)
    worst = 0.0
    for obs, *_, info in rollout(env, uniform(env), seed=0):
        pitch = float(obs[rover.obs_slices["imu_pitch"]][0])
        offsets = kinematics.offsets(pitch, _observed_angles(rover, obs))
        centres = info["wheel_centres"][:, [0, 2]]
        for side in SIDES:
            front, rear = offsets[side]
            middle = centres[WHEEL_ORDER.index(f"middle_{side}")]
            worst = max(worst,
                        np.abs(centres[WHEEL_ORDER.index(f"front_{side}")] - middle - front).max(),
                        np.abs(centres[WHEEL_ORDER.index(f"rear_{side}")] - middle - rear).max())
    assert worst < 0.002


@pytest.mark.parametrize("rover", ["rocker_bogie", "crab"])
def test_planar_kinematics_agree_with_the_urdf_forward_kinematics(rover):
    """The fast planar chains against RoverGeometry's general 3-D forward kinematics."""
    geometry = RoverGeometry.from_urdf(urdf_path(rover))
    kinematics = PlanarKinematics(geometry)
    rng = np.random.default_rng(0)
    for _ in range(20):
        pitch = rng.uniform(-0.3, 0.3)
        angles = rng.uniform(-0.4, 0.4, len(geometry.suspension_joints))
        fast = kinematics.offsets(pitch, list(angles))
        by_name = dict(zip(geometry.suspension_joints, angles, strict=True))
        for side in SIDES:
            front, rear = geometry.wheel_offsets(pitch, by_name, side)
            np.testing.assert_allclose(fast[side][0], front, atol=1e-12)
            np.testing.assert_allclose(fast[side][1], rear, atol=1e-12)


def test_links_come_from_the_urdf(kinematics):
    link = kinematics.links["left"]
    assert link.front_middle == pytest.approx(0.30)
    assert link.pivot == pytest.approx((0.15, 0.07))
    assert link.pivot_rear == pytest.approx(np.hypot(0.45, 0.07))


# ------------------------------------------------------------------- filter


def test_belief_stays_normalised():
    localizer = MarkovLocalizer(0.0, p_slip=0.1)
    rng = np.random.default_rng(0)
    for _ in range(50):
        localizer.predict(0.0075)
        localizer.update(rng.normal(0.0, 3.0, localizer.n))
        assert localizer.belief.sum() == pytest.approx(1.0)
        assert np.all(localizer.belief >= 0)


def test_motion_without_slip_shifts_the_mean_by_the_rolled_distance():
    localizer = MarkovLocalizer(0.0, p_slip=0.0, recentre=10.0)
    start = localizer.mean
    for _ in range(20):
        localizer.predict(0.0075)
    assert localizer.mean - start == pytest.approx(20 * 0.0075, abs=1e-3)


def test_kernel_is_one_sided_and_normalised():
    first, kernel = motion_kernel(0.02, 0.005, 0.001, 0.3, 0.002)
    assert kernel.sum() == pytest.approx(1.0)
    offsets = 0.005 * (first + np.arange(len(kernel)))
    assert kernel[offsets < -0.005].sum() < 1e-3  # never much against the wheels
    assert kernel[(offsets > 0.002) & (offsets < 0.015)].sum() > 0.1  # the slip plateau
    back_first, back = motion_kernel(-0.02, 0.005, 0.001, 0.3, 0.002)
    np.testing.assert_allclose(back, kernel[::-1])


def test_flat_ground_widens_the_belief():
    localizer = MarkovLocalizer(0.0, p_slip=0.1)
    before = localizer.std
    for _ in range(30):
        localizer.predict(0.0075)
        localizer.update(np.zeros(localizer.n))  # a flat stretch: uninformative
    assert localizer.std > 2 * before


def test_a_distinctive_configuration_narrows_the_belief(kinematics):
    """The middle wheel on the step: only one place along the path fits the measurement."""
    radius = 0.08
    path = TerrainProfile.from_samples(*Terrain.preset("step").wheel_centre_path(radius))
    controller = WheelSpeedController(kinematics.links, radius, 4.0)
    (x_front, x_middle, x_rear), _ = controller.place(path, 1.25, "left")
    assert 0.92 < x_middle < 1.0  # on the step's arc
    delta_front = (x_front - x_middle, path.height(x_front) - path.height(x_middle))
    delta_rear = (x_rear - x_middle, path.height(x_rear) - path.height(x_middle))
    localizer = MarkovLocalizer(x_middle + 0.05, sigma_start=0.05, grid_origin=path.x0,
                                cell=path.step)
    before = localizer.std
    first = round((localizer.origin - path.x0) / path.step)
    from smac_gym.smac.localization import sensor_log_likelihood

    z_middle, z_front, z_rear = (path.heights_on_grid(first, localizer.n, dx) for dx in
                                 (0.0, delta_front[0], delta_rear[0]))
    localizer.update(sensor_log_likelihood(z_middle, z_rear, delta_rear, 0.004,
                                           (z_front, delta_front, 0.004, localizer.n)))
    assert localizer.std < before / 5
    assert abs(localizer.map - x_middle) < 0.01


def test_update_keeps_the_prior_when_nothing_fits():
    belief = np.full(10, 0.1)
    np.testing.assert_allclose(update(belief, np.full(10, -np.inf)), belief)
    moved = predict(belief, -1, np.array([0.0, 0.0, 0.0, 1.0]))  # two cells forward
    assert moved[:2].sum() == 0 and moved.sum() == pytest.approx(0.8)  # two cells fell off


# ----------------------------------------------------------------- profiler


def test_profile_extends_and_extrapolates():
    profile = TerrainProfile.flat(0.0, 1.0, 0.08, step=0.005)
    profile.add(1.05, 0.085)
    assert profile.height(1.025) == pytest.approx(0.0825)
    assert profile.end == pytest.approx(1.05)
    assert profile.slope(2.0) == pytest.approx(profile.end_slope())
    assert profile.height(1.15) == pytest.approx(0.085 + 0.1 * profile.end_slope())
    assert profile.heights_on_grid(200, 3, 0.0) == pytest.approx([0.08, 0.0805, 0.081])


def test_reconstructs_a_known_profile_from_exact_measurements(make_env, kinematics):
    """Synthetic: the rover placed kinematically along the true path, exact readings.

    Exact encoders mean no slip, so the slip prior is 0 here (with the default
    p_slip the estimate lags by p_slip / 2 of the distance, see SMACParams).
    """
    env = make_env(terrain="hill")
    rover = env.unwrapped
    radius = rover.geometry.wheel_radius
    path = TerrainProfile.from_samples(*rover.terrain.wheel_centre_path(radius), step=0.001)
    controller = WheelSpeedController(kinematics.links, radius, 4.0)
    flat = TerrainProfile.flat(-2.0, 2.0, radius)
    _, (bogie_zero, rocker_zero) = controller.place(flat, 0.3, "left")
    slices = rover.obs_slices

    def observe(x_front, encoder):
        (xf, xm, xr), (bogie, rocker) = controller.place(path, x_front, "left")
        obs = np.zeros(rover.observation_space.shape, dtype=np.float64)
        pitch = rocker - rocker_zero  # identical sides: the differential keeps the rockers at 0
        obs[slices["imu_pitch"]] = pitch
        bogie_angle = bogie - bogie_zero - pitch
        obs[slices["bogie_angle_left"]] = obs[slices["bogie_angle_right"]] = bogie_angle
        obs[slices["wheel_angle"]] = encoder
        return obs, xm, bogie

    estimator = SMACEstimator(kinematics, radius, slices, rover.suspension_names,
                              SMACParams(p_slip=0.0))
    x_front = 0.3
    obs, x_middle, bogie = observe(x_front, 0.0)
    mx, mz = kinematics.wheel_centre(0.0, [0.0] * 4, "left", "middle")
    estimator.reset(obs, x_middle - mx, path.height(x_middle) - mz)
    encoder = 0.0
    errors = []
    while x_front < 2.2:
        x_front += 0.0075
        previous_middle, previous_bogie = x_middle, bogie
        _, x_middle, bogie = observe(x_front, 0.0)
        arc = np.hypot(x_middle - previous_middle,
                       path.height(x_middle) - path.height(previous_middle))
        encoder += arc / radius - (bogie - previous_bogie)  # the motor turns on the bogie
        obs, *_ = observe(x_front, encoder)
        estimator.update(obs)
        errors.append(estimator.position("left") - x_middle)
    x, z = estimator.profiles["left"].x, estimator.profiles["left"].z
    keep = (x > 0.3) & (x < estimator.profiles["left"].end)
    truth = np.array([path.height(v) for v in x[keep]])
    assert np.abs(z[keep] - truth).max() < 0.002
    assert metrics.rmse(errors) < 0.002


# ------------------------------------------------------------------ policies
