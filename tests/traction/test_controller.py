"""The contact-angle controller: the rigid suspension's wheel speeds from the contact angles."""

import numpy as np
import pytest

from smac_gym.rover.assets import urdf_path
from smac_gym.rover.geometry import SIDES, WHEEL_ORDER, WHEEL_POSITIONS, RoverGeometry
from smac_gym.rover.kinematics import PlanarKinematics
from smac_gym.traction.controller import side_wheel_speeds
from tests.traction.test_estimator import motion, truth


def true_rims(kinematics, t, joints, side, h=1e-6):
    """Rim speeds and carrier pitch rates of a side's wheels in the synthetic motion."""
    (_, _, _, _, motors), _ = truth(kinematics, t, joints)
    ahead, behind = motion(t + h, joints), motion(t - h, joints)
    carriers = [(kinematics.carrier_pitch(*ahead[:2], side, p)
                 - kinematics.carrier_pitch(*behind[:2], side, p)) / (2 * h)
                for p in WHEEL_POSITIONS]
    index = [WHEEL_ORDER.index(f"{p}_{side}") for p in WHEEL_POSITIONS]
    r = kinematics.geometry.wheel_radius
    return np.array([(motors[k] + c) * r for k, c in zip(index, carriers, strict=True)]), \
        np.array(carriers), index


@pytest.mark.parametrize("rover", ["rocker_bogie", "crab"])
def test_the_true_contact_angles_give_the_wheel_speeds_of_rolling_without_slip(rover):
    geometry = RoverGeometry.from_urdf(urdf_path(rover))
    kinematics = PlanarKinematics(geometry)
    joints = len(geometry.suspension_joints)
    for t in np.arange(0.0, 12.0, 0.25):
        (pitch, _, angles, _, _), contact = truth(kinematics, t, joints)
        for side in SIDES:
            rims, carriers, index = true_rims(kinematics, t, joints, side)
            got, got_carriers = side_wheel_speeds(kinematics, pitch, angles, contact[index],
                                                  side, 0.15)
            scale = got[1] / rims[1]  # the controller sets the overall speed itself
            # the bogie's wheels are exact on both rovers; the rear wheel is exact on the
            # rocker, whereas the CRAB's rolling rear bogie moves it in a way one side cannot see
            np.testing.assert_allclose(got[0], scale * rims[0], rtol=1e-6)
            np.testing.assert_allclose(got_carriers[0], scale * carriers[0], atol=1e-6)
            if rover == "rocker_bogie":
                np.testing.assert_allclose(got[2], scale * rims[2], rtol=1e-6)
                np.testing.assert_allclose(got_carriers[2], scale * carriers[2], atol=1e-6)


def test_level_ground_gives_the_nominal_speed_to_every_wheel():
    geometry = RoverGeometry.from_urdf(urdf_path("rocker_bogie"))
    kinematics = PlanarKinematics(geometry)
    rims, carriers = side_wheel_speeds(kinematics, 0.0, [0.0] * 4, [0.0] * 3, "left", 0.15)
    np.testing.assert_allclose(rims, 0.15)
    np.testing.assert_allclose(carriers, 0.0, atol=1e-12)
