"""Building the PyBullet world: the course as a heightfield, and the rover loaded from its URDF.

Collision representation (measured, ``docs/environment.md``): the course is one
PyBullet heightfield on the 1 cm grid of `smac_gym.rover.terrain`, eight
columns across the track (left profile for y > 0, right for y < 0).  Its two
far corners are pinned at the ends of `HEIGHT_RANGE`, so the heightfield's
vertical origin never moves and a new course is written into it in place
(``replaceHeightfieldIndex``) in about a millisecond.

Bodies and joints are addressed by their URDF names; `RoverModel` holds the
PyBullet indices the simulator needs, resolved once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from smac_gym.rover.console import quiet
from smac_gym.rover.geometry import WHEEL_ORDER, RoverGeometry, wheel_joint, wheel_link
from smac_gym.rover.terrain import COURSE_X, HEIGHT_RANGE, RESOLUTION, Terrain

with quiet(2):  # PyBullet prints its build time on stderr when imported
    import pybullet
    from pybullet_utils.bullet_client import BulletClient

#: Heightfield columns across the track and their spacing, m.
TRACK_COLUMNS = 8
TRACK_COLUMN_SPACING = 0.25
#: Wheel tyre friction; PyBullet multiplies it with the ground's.
WHEEL_FRICTION = 1.0
#: The largest servo step K·Δt/J allowed (the explicit servo diverges at 2; at 1.5 its
#: speed error shrinks by half each physics step even on a wheel in the air).
MAX_SERVO_STEP = 1.5
#: On a soil ground, the rigid heightfield lies this far below the soil surface
#: (bedrock, m), or at the bottom of `HEIGHT_RANGE` where the soil dips deeper: the
#: soil model carries the wheels, PyBullet's contact only the rigid obstacles and a
#: wheel that digs this deep.
SOIL_DEPTH = 0.2


def rigid_profiles(terrain: Terrain, on_soil: bool) -> tuple[NDArray, NDArray]:
    """The rigid surface under each side of the track, m: the course, or on soil the bed
    under the soil (never below `HEIGHT_RANGE`) with the course's rigid parts on it."""
    left, right = terrain.z_left, terrain.z_right
    if on_soil:
        floor = HEIGHT_RANGE[0]  # below it, PyBullet would re-centre the whole heightfield
        left = np.where(terrain.rigid_left, left, np.maximum(left - SOIL_DEPTH, floor))
        right = np.where(terrain.rigid_right, right, np.maximum(right - SOIL_DEPTH, floor))
    return left, right


def heightfield_data(terrain: Terrain, on_soil: bool) -> list[float]:
    """The heightfield's samples for ``terrain``, m (`rigid_profiles` across the track)."""
    y = (np.arange(TRACK_COLUMNS) - 0.5 * (TRACK_COLUMNS - 1)) * TRACK_COLUMN_SPACING
    left, right = rigid_profiles(terrain, on_soil)
    heights = np.where(y[None, :] > 0, left[:, None], right[:, None])
    heights[0, 0], heights[0, -1] = HEIGHT_RANGE  # pin the vertical origin
    # PyBullet reads row-major by column: sample (i = x index, j = y index) at i + j·rows.
    return heights.T.ravel().tolist()


def create_terrain(client: BulletClient, terrain: Terrain, on_soil: bool) -> tuple[int, int]:
    """A static heightfield body for ``terrain``: (body id, collision shape id)."""
    shape = client.createCollisionShape(
        pybullet.GEOM_HEIGHTFIELD,
        meshScale=[RESOLUTION, TRACK_COLUMN_SPACING, 1.0],
        heightfieldData=heightfield_data(terrain, on_soil),
        numHeightfieldRows=len(terrain.x),
        numHeightfieldColumns=TRACK_COLUMNS,
    )
    centre = [0.5 * (COURSE_X[0] + COURSE_X[1]), 0.0, 0.5 * sum(HEIGHT_RANGE)]
    body = client.createMultiBody(0, shape, basePosition=centre)
    client.changeVisualShape(body, -1, rgbaColor=[0.76, 0.60, 0.42, 1.0])
    return body, shape


def replace_terrain(client: BulletClient, shape: int, terrain: Terrain, on_soil: bool) -> None:
    """Write ``terrain`` into the heightfield ``shape``, in place."""
    client.createCollisionShape(
        pybullet.GEOM_HEIGHTFIELD,
        meshScale=[RESOLUTION, TRACK_COLUMN_SPACING, 1.0],
        heightfieldData=heightfield_data(terrain, on_soil),
        numHeightfieldRows=len(terrain.x),
        numHeightfieldColumns=TRACK_COLUMNS,
        replaceHeightfieldIndex=shape,
    )


@dataclass(frozen=True)
class RoverModel:
    """A loaded rover's PyBullet indices (per wheel lists in `WHEEL_ORDER`)."""

    body: int
    wheels: list[int]
    """The wheel joints."""
    wheel_links: list[int]
    suspension: list[int]
    """The passive joints, in `RoverGeometry.suspension_joints` order."""
    wheel_of_link: dict[int, int]
    """Wheel link index → wheel number."""
    wheel_side: list[int]
    """0 for a left wheel, 1 for a right one."""
    carrier_links: list[int]
    """The links the wheels turn on other than the body, sorted."""
    carrier_of_wheel: list[int]
    """Each wheel's carrier, an index into `carrier_links`; -1 for the body."""


def start_height(geometry: RoverGeometry) -> float:
    """Body height that puts the wheels just on the flat start (z = 0), m."""
    lowest = min(geometry.wheel_position(w, {})[2] for w in WHEEL_ORDER)
    return -lowest + geometry.wheel_radius + 0.002


def load_rover(client: BulletClient, geometry: RoverGeometry, sim_dt: float) -> RoverModel:
    """Load ``geometry``'s URDF on the start area, its wheels torque-driven, its joints passive.

    Raises:
        ValueError: ``sim_dt`` too long for the wheel servos (`MAX_SERVO_STEP`).
    """
    g = geometry
    rover = client.loadURDF(str(g.urdf_path), basePosition=[0.0, 0.0, start_height(g)],
                            flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
    infos = [client.getJointInfo(rover, i) for i in range(client.getNumJoints(rover))]
    joint_index = {info[1].decode(): i for i, info in enumerate(infos)}
    link_index = {info[12].decode(): i for i, info in enumerate(infos)}
    wheels = [joint_index[wheel_joint(w)] for w in WHEEL_ORDER]
    wheel_links = [link_index[wheel_link(w)] for w in WHEEL_ORDER]
    # the wheels are torque-driven (`RoverSim.run`): PyBullet's default velocity motor is off
    client.setJointMotorControlArray(rover, wheels, pybullet.VELOCITY_CONTROL,
                                     forces=[0.0] * len(wheels))
    suspension = [joint_index[j] for j in g.suspension_joints]
    carriers = [g.joints[wheel_joint(w)].parent for w in WHEEL_ORDER]
    carrier_links = sorted({link_index[c] for c in carriers if c != g.base_link})
    for link in wheel_links:
        ixx, iyy, izz = client.getDynamicsInfo(rover, link)[2]
        # the drive train turns with the wheel about its spin axis (y); set here, since
        # a URDF inertia tensor must be one rigid body's (PyBullet zeroes it otherwise)
        client.changeDynamics(rover, link, lateralFriction=WHEEL_FRICTION,
                              localInertiaDiagonal=[ixx, iyy + g.drive_inertia, izz])
        inertia = iyy + g.drive_inertia
        if g.drive_speed_gain * sim_dt > MAX_SERVO_STEP * inertia:
            lowest = g.drive_speed_gain / (MAX_SERVO_STEP * inertia)
            raise ValueError(f"sim_hz {1 / sim_dt:g} is too low for the wheel servos "
                             f"(stiffness {g.drive_speed_gain:g} N·m·s/rad on "
                             f"{inertia:.4f} kg·m²): at least {lowest:.0f} Hz")
    for name, index in zip(g.suspension_joints, suspension, strict=True):
        # Passive joints: a zero-speed motor whose force limit is the joint's friction.
        client.setJointMotorControl2(rover, index, pybullet.VELOCITY_CONTROL,
                                     targetVelocity=0.0, force=g.joints[name].friction)
    if g.differential is not None:
        left, right = (joint_index[j] for j in g.differential)
        # Gear ratio 1 on links of one multibody: q_left + q_right = 0.
        gear = client.createConstraint(rover, left, rover, right, pybullet.JOINT_GEAR,
                                       [0, 1, 0], [0, 0, 0], [0, 0, 0])
        client.changeConstraint(gear, gearRatio=1.0, maxForce=1e4, erp=0.2)
    return RoverModel(
        body=rover, wheels=wheels, wheel_links=wheel_links, suspension=suspension,
        wheel_of_link={link: k for k, link in enumerate(wheel_links)},
        wheel_side=[0 if w.endswith("left") else 1 for w in WHEEL_ORDER],
        carrier_links=carrier_links,
        carrier_of_wheel=[carrier_links.index(link_index[c]) if c != g.base_link else -1
                          for c in carriers],
    )
