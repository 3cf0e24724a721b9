"""Rover geometry, read from the URDF: the one source of truth for link lengths.

`RoverGeometry.from_urdf` parses joint origins, axes, limits and friction, the
wheel radius and the differential; its forward kinematics place the wheel
centres in the body frame for any suspension angles.  The planar view the SMAC
estimator needs (paper assumption 3: no roll, per-side 2-D problem) is
`RoverGeometry.wheel_offsets`: the world-aligned (x, z) offsets of the front and
rear wheel centres from the middle wheel centre.

Conventions: body frame x forward, y left, z up.  A rotation about +y by a
positive angle pitches the front end *down* (right-hand rule); IMU pitch and all
suspension angles share that sign.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

#: The fixed wheel order of every per-wheel array (actions, observations, info).
WHEEL_ORDER: tuple[str, ...] = (
    "front_left",
    "middle_left",
    "rear_left",
    "front_right",
    "middle_right",
    "rear_right",
)
SIDES: tuple[str, str] = ("left", "right")
#: A side's wheels, front to rear (a wheel's name is ``<position>_<side>``).
WHEEL_POSITIONS: tuple[str, str, str] = ("front", "middle", "rear")


def side_wheels(side: str) -> list[int]:
    """Indices in `WHEEL_ORDER` of ``side``'s front, middle and rear wheels."""
    return [WHEEL_ORDER.index(f"{position}_{side}") for position in WHEEL_POSITIONS]


def wheel_link(wheel: str) -> str:
    """URDF link name of a wheel, e.g. ``front_left_wheel``."""
    return f"{wheel}_wheel"


def wheel_joint(wheel: str) -> str:
    """URDF joint name of a wheel motor, e.g. ``front_left_wheel_joint``."""
    return f"{wheel}_wheel_joint"


def rotation_about(axis: NDArray[np.float64], angle: float) -> NDArray[np.float64]:
    """3x3 rotation matrix about a unit ``axis`` by ``angle`` (rad), Rodrigues' formula."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def rotation_rpy(rpy: NDArray[np.float64]) -> NDArray[np.float64]:
    """3x3 rotation of URDF fixed-axis roll-pitch-yaw angles (rad): Rz(y) Ry(p) Rx(r)."""
    roll, pitch, yaw = rpy
    return (
        rotation_about(np.array([0.0, 0.0, 1.0]), yaw)
        @ rotation_about(np.array([0.0, 1.0, 0.0]), pitch)
        @ rotation_about(np.array([1.0, 0.0, 0.0]), roll)
    )


@dataclass(frozen=True)
class JointSpec:
    """One URDF joint.  Lengths in metres, angles in radians."""

    name: str
    type: str
    parent: str
    child: str
    origin_xyz: NDArray[np.float64]
    origin_rpy: NDArray[np.float64]
    axis: NDArray[np.float64]
    lower: float = -np.inf
    upper: float = np.inf
    effort: float = 0.0
    """Torque limit, N·m (wheel motors)."""
    velocity: float = 0.0
    """Speed limit, rad/s (wheel motors)."""
    friction: float = 0.0
    """Coulomb friction, N·m (passive joints)."""


def _floats(text: str | None, default: str) -> NDArray[np.float64]:
    return np.array([float(v) for v in (text or default).split()], dtype=np.float64)


def _parse_joint(element: ET.Element) -> JointSpec:
    origin = element.find("origin")
    axis = element.find("axis")
    limit = element.find("limit")
    dynamics = element.find("dynamics")
    axis_vec = _floats(axis.get("xyz") if axis is not None else None, "1 0 0")

    def attr(node: ET.Element | None, key: str, default: float) -> float:
        return float(node.get(key, default)) if node is not None else default

    return JointSpec(
        name=element.get("name", ""),
        type=element.get("type", "fixed"),
        parent=element.find("parent").get("link"),  # type: ignore[union-attr]
        child=element.find("child").get("link"),  # type: ignore[union-attr]
        origin_xyz=_floats(origin.get("xyz") if origin is not None else None, "0 0 0"),
        origin_rpy=_floats(origin.get("rpy") if origin is not None else None, "0 0 0"),
        axis=axis_vec / np.linalg.norm(axis_vec),
        lower=attr(limit, "lower", -np.inf) if element.get("type") == "revolute" else -np.inf,
        upper=attr(limit, "upper", np.inf) if element.get("type") == "revolute" else np.inf,
        effort=attr(limit, "effort", 0.0),
        velocity=attr(limit, "velocity", 0.0),
        friction=attr(dynamics, "friction", 0.0),
    )


def _wheel_radius(robot: ET.Element, link_name: str) -> float:
    link = robot.find(f"link[@name='{link_name}']")
    if link is None:
        raise ValueError(f"URDF has no link {link_name!r}")
    for collision in link.findall("collision"):
        for shape in ("sphere", "cylinder"):
            node = collision.find(f"geometry/{shape}")
            if node is not None:
                return float(node.get("radius", "nan"))
    raise ValueError(f"link {link_name!r} has no sphere or cylinder collision shape")


def _wheel_width(robot: ET.Element, link_name: str) -> float:
    link = robot.find(f"link[@name='{link_name}']")
    if link is not None:
        for visual in link.findall("visual"):
            node = visual.find("geometry/cylinder")
            if node is not None:
                return float(node.get("length", "nan"))
    raise ValueError(f"link {link_name!r} has no cylinder visual giving the wheel's width")


@dataclass(frozen=True)
class RoverGeometry:
    """The rover's kinematic tree, as read from its URDF.

    Attributes:
        urdf_path: the file it was read from.
        base_link: name of the body link.
        joints: every joint, by name.
        wheel_radius: m, from the wheels' collision shape.
        wheel_width: m, the length of the wheels' visual cylinder (the tyre the
            soil model presses into the ground).
        differential: the two joints a differential couples with equal and
            opposite angles, or ``None``.
    """

    urdf_path: Path
    base_link: str
    joints: Mapping[str, JointSpec]
    wheel_radius: float
    differential: tuple[str, str] | None
    wheel_width: float = float("nan")
    drive_inertia: float = 0.0
    """kg·m²: each wheel's drive train (the motor's rotor through the gearhead,
    J_rotor·N²) as the wheel feels it, about its spin axis (``<smac_gym><drive
    reflected_inertia>``; the simulator adds it to the wheel link's inertia)."""
    drive_speed_gain: float = float("inf")
    """N·m per rad/s: the stiffness of each wheel's speed servo, τ = K·(ω* − ω)
    clipped to the wheel joint's effort limit (``<smac_gym><drive speed_gain>``)."""
    mass: float = float("nan")
    """kg: the rover's mass, the sum of its links' ``<inertial><mass>``."""
    _parent_joint: Mapping[str, JointSpec] = field(repr=False, default_factory=dict)

    @classmethod
    def from_urdf(cls, path: str | Path) -> RoverGeometry:
        """Parse a rover URDF.  It must have the six wheels of `WHEEL_ORDER`."""
        path = Path(path)
        robot = ET.parse(path).getroot()
        joints = {j.name: j for j in (_parse_joint(e) for e in robot.findall("joint"))}
        children = {j.child for j in joints.values()}
        links = [link.get("name") for link in robot.findall("link")]
        roots = [name for name in links if name not in children]
        if len(roots) != 1:
            raise ValueError(f"{path}: expected one root link, found {roots}")
        for wheel in WHEEL_ORDER:
            if wheel_joint(wheel) not in joints:
                raise ValueError(f"{path}: missing wheel joint {wheel_joint(wheel)!r}")
        radii = {_wheel_radius(robot, wheel_link(w)) for w in WHEEL_ORDER}
        if len(radii) != 1:
            raise ValueError(f"{path}: wheels have different radii {sorted(radii)}")
        widths = {_wheel_width(robot, wheel_link(w)) for w in WHEEL_ORDER}
        if len(widths) != 1:
            raise ValueError(f"{path}: wheels have different widths {sorted(widths)}")
        node = robot.find("smac_gym/differential")
        differential = None
        if node is not None:
            pair = node.get("joints", "").split()
            if len(pair) != 2 or any(j not in joints for j in pair):
                raise ValueError(f"{path}: <differential joints=...> must name two joints")
            differential = (pair[0], pair[1])
        drive = robot.find("smac_gym/drive")
        if drive is None or drive.get("speed_gain") is None:
            raise ValueError(f"{path}: needs <smac_gym><drive speed_gain=... "
                             "reflected_inertia=...> (the wheel motors)")
        drive_inertia = float(drive.get("reflected_inertia", "0"))
        speed_gain = float(drive.get("speed_gain", "nan"))
        if not drive_inertia >= 0.0 or not 0.0 < speed_gain < float("inf"):
            raise ValueError(f"{path}: <drive> needs reflected_inertia ≥ 0 kg·m² and a finite "
                             "speed_gain > 0 N·m·s/rad")
        return cls(
            urdf_path=path,
            base_link=str(roots[0]),
            joints=joints,
            wheel_radius=radii.pop(),
            differential=differential,
            wheel_width=widths.pop(),
            drive_inertia=drive_inertia,
            drive_speed_gain=speed_gain,
            mass=sum(float(m.get("value", "0")) for m in robot.findall("link/inertial/mass")),
            _parent_joint={j.child: j for j in joints.values()},
        )

    # ------------------------------------------------------------------ joints
    @property
    def suspension_joints(self) -> tuple[str, ...]:
        """The passive revolute joints (rocker, bogie, ...), in URDF order."""
        return tuple(n for n, j in self.joints.items() if j.type == "revolute")

    @property
    def wheel_joints(self) -> tuple[str, ...]:
        """The six wheel motor joints, in `WHEEL_ORDER`."""
        return tuple(wheel_joint(w) for w in WHEEL_ORDER)

    @property
    def max_wheel_speed(self) -> float:
        """Wheel motor speed limit, rad/s (URDF ``<limit velocity>``)."""
        return min(self.joints[j].velocity for j in self.wheel_joints)

    @property
    def max_wheel_torque(self) -> float:
        """Wheel motor torque limit, N·m (URDF ``<limit effort>``)."""
        return min(self.joints[j].effort for j in self.wheel_joints)

    def chain(self, link: str) -> list[JointSpec]:
        """The joints from the base link down to ``link``, base first."""
        joints = []
        while link != self.base_link:
            joint = self._parent_joint[link]
            joints.append(joint)
            link = joint.parent
        return joints[::-1]

    # -------------------------------------------------------------- kinematics
    def wheel_position(self, wheel: str, angles: Mapping[str, float]) -> NDArray[np.float64]:
        """Wheel centre in the body frame (m), for suspension ``angles`` (rad, by joint name).

        Joints missing from ``angles`` are taken at zero.
        """
        position = np.zeros(3)
        rotation = np.eye(3)
        for joint in self.chain(wheel_link(wheel)):
            position = position + rotation @ joint.origin_xyz
            rotation = rotation @ rotation_rpy(joint.origin_rpy)
            if joint.type in ("revolute", "continuous"):
                rotation = rotation @ rotation_about(joint.axis, angles.get(joint.name, 0.0))
        return position

    def wheel_offsets(
        self, pitch: float, angles: Mapping[str, float], side: str
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Planar offsets of one side's front and rear wheel centres from its middle wheel.

        Args:
            pitch: body pitch, rad (positive = nose down).
            angles: suspension angles, rad, by joint name.
            side: "left" or "right".

        Returns:
            ``(delta_front, delta_rear)``: world-aligned (x, z) offsets in metres,
            W_F − W_M and W_B − W_M of the SMAC method (roll is neglected).
        """
        if side not in SIDES:
            raise ValueError(f"side must be one of {SIDES}, got {side!r}")
        pitch_rotation = rotation_about(np.array([0.0, 1.0, 0.0]), pitch)
        centre = {
            pos: pitch_rotation @ self.wheel_position(f"{pos}_{side}", angles)
            for pos in WHEEL_POSITIONS
        }
        delta_front = (centre["front"] - centre["middle"])[[0, 2]]
        delta_rear = (centre["rear"] - centre["middle"])[[0, 2]]
        return delta_front, delta_rear

    @property
    def length(self) -> float:
        """Front-to-rear wheel-centre distance at zero suspension angles, m."""
        front = self.wheel_position("front_left", {})
        rear = self.wheel_position("rear_left", {})
        return float(front[0] - rear[0])
