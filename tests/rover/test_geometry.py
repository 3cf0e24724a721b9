import numpy as np
import pytest

from smac_gym.rover.assets import urdf_path
from smac_gym.rover.geometry import WHEEL_ORDER, RoverGeometry
from smac_gym.rover.sensors import roll_pitch
from smac_gym.rover.state import SoilReadings


@pytest.fixture(scope="module")
def geometry():
    return RoverGeometry.from_urdf(urdf_path("rocker_bogie"))


def test_reads_the_urdf(geometry):
    assert geometry.wheel_radius == pytest.approx(0.08)
    assert geometry.differential == ("left_rocker_joint", "right_rocker_joint")
    assert set(geometry.suspension_joints) == {
        "left_rocker_joint", "left_bogie_joint", "right_rocker_joint", "right_bogie_joint"}
    assert geometry.max_wheel_speed == pytest.approx(4.0)
    assert geometry.max_wheel_torque == pytest.approx(8.0)
    assert 0.6 <= geometry.length + 2 * geometry.wheel_radius <= 0.8
    assert geometry.drive_inertia == pytest.approx(0.018)
    assert geometry.drive_speed_gain == pytest.approx(6.3)


def test_a_urdf_without_its_wheel_drive_is_refused(tmp_path):
    text = urdf_path("rocker_bogie").read_text()
    start = text.index("<drive ")
    broken = tmp_path / "rover.urdf"
    broken.write_text(text[:start] + text[text.index("/>", start) + 2:])
    with pytest.raises(ValueError, match="speed_gain"):
        RoverGeometry.from_urdf(broken)


def test_zero_pose_composes_joint_origins(geometry):
    # rocker origin + bogie origin + front wheel origin, as written in the URDF
    joints = geometry.joints
    expected = sum(joints[j].origin_xyz for j in
                   ("left_rocker_joint", "left_bogie_joint", "front_left_wheel_joint"))
    np.testing.assert_allclose(geometry.wheel_position("front_left", {}), expected)


def test_bogie_rotation_lifts_the_front_wheel(geometry):
    front, rear = geometry.wheel_offsets(0.0, {"left_bogie_joint": -0.2}, "left")
    assert front[1] > 0.05  # nose-up bogie: front wheel above the middle wheel
    np.testing.assert_allclose(np.linalg.norm(front), 0.30, atol=1e-9)  # rigid bogie
    assert rear[0] < 0


def test_offsets_match_the_simulator(make_env, uniform):
    """FK from true angles and pitch reproduces PyBullet's wheel centres (rigid links)."""
    env = make_env(terrain="rocks", sensor_noise=0.0)
    rover = env.unwrapped
    policy = uniform(env)
    obs, _ = env.reset(seed=1)
    worst = 0.0
    for _ in range(150):
        obs, *_, info = env.step(policy.predict(obs)[0])
        truth = rover.sim.state(SoilReadings.zeros(6))  # rigid ground
        angles = dict(zip(rover.geometry.suspension_joints, truth.suspension_angles, strict=True))
        rotation = truth.rotation
        for k, wheel in enumerate(WHEEL_ORDER):
            predicted = info["base_position"] + rotation @ rover.geometry.wheel_position(wheel,
                                                                                          angles)
            worst = max(worst, float(np.abs(predicted - info["wheel_centres"][k]).max()))
        _, pitch = roll_pitch(rotation)
        assert abs(pitch - obs[rover.obs_slices["imu_pitch"]][0]) < 1e-5
    assert worst < 1e-3


def test_unknown_side_is_refused(geometry):
    with pytest.raises(ValueError, match="left"):
        geometry.wheel_offsets(0.0, {}, "centre")
