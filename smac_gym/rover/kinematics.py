"""Suspension kinematics: from body pitch and suspension angles to wheel centres and their rates.

The SMAC method (paper eqs. 3–4, generalised) needs, per side, the world-aligned
(x, z) offsets of the front and rear wheel centres from the middle wheel centre,

    Δf = W_F − W_M,    Δb = W_B − W_M,

and, for the controller, the rigid distances between the wheels.  Every length
comes from the URDF through `RoverGeometry`; nothing is re-typed here.

`PlanarKinematics` serves the rocker-bogie (every passive joint about the lateral
axis ±y: planar chains) and the CRAB (whose rear bogie rolls about x).  A
suspension it cannot describe adds its own class with the members of
`SuspensionKinematics`.

SMAC (`smac_gym.smac`) and the contact-angle estimator (`smac_gym.traction`) both
read the suspension through this module.  `centre_rates`, `_chain_rate` and
`_rolled_rate` are plain Python that numba can also compile: the
contact-angle estimator's update compiles them with it where numba is installed
(`smac_gym.rover.jit`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from math import cos, sin
from typing import Any, NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from smac_gym.rover.geometry import SIDES, WHEEL_POSITIONS, RoverGeometry, wheel_link

Vec2 = tuple[float, float]


@dataclass(frozen=True)
class SideLinks:
    """The rigid links of one side that the wheel-speed controller uses, m.

    Attributes:
        front_middle: distance from the middle to the front wheel centre.
        pivot: the pivot that carries the front and middle wheels (the bogie
            joint), relative to the middle wheel centre, in the frame whose first
            axis points from the middle to the front wheel centre and whose
            second axis is that axis turned 90° upward.
        pivot_rear: distance from that pivot to the rear wheel centre.
    """

    front_middle: float
    pivot: Vec2
    pivot_rear: float


class SuspensionKinematics(Protocol):
    """What the SMAC estimator and controller need from a suspension."""

    links: dict[str, SideLinks]

    def wheel_centre(self, pitch: float, angles: Sequence[float], side: str, position: str) -> Vec2:
        """World-aligned (x, z) of a wheel centre relative to the body origin, m."""
        ...

    def carrier_pitch(self, pitch: float, angles: Sequence[float], side: str, position: str
                      ) -> float:
        """Pitch (rad) of the link a wheel turns on: its motor turns relative to it."""
        ...

    def offsets(self, pitch: float, angles: Sequence[float]) -> dict[str, tuple[Vec2, Vec2]]:
        """``{side: (Δf, Δb)}`` for body ``pitch`` (rad) and suspension ``angles`` (rad)."""
        ...


def rotate(x: float, z: float, angle: float) -> Vec2:
    """Rotate the planar vector (x, z) about +y by ``angle`` (rad; positive tips +x down)."""
    c, s = cos(angle), sin(angle)
    return x * c + z * s, -x * s + z * c


class RatePlan(NamedTuple):
    """One side's kinematics as arrays, for `centre_rates` (compiled, it takes no objects).

    Attributes:
        nodes: (n, 3) the side's planar chains as one tree, the links the wheels share
            (rocker, bogie) once, parents first; per node: joint origin x and z (m), axis
            sign.
        tree: (n, 2) per node: its parent node or -1, its joint's index or -1.
        ends: (3,) each wheel's (front, middle, rear) last node; -1 for a wheel below a
            joint about ±x.
        chains: (3, m, 6) the 3-D chains of the wheels below a joint about ±x (the rows
            `centre_3d` takes), padded with rows that change nothing (no offset, no joint).
        rolled: (3, 6) per wheel hung from the body by one joint about ±x and nothing else
            (the CRAB's rolling bogie), the `_rolled_rate` row: the wheel's x (m: the
            joint's origin x plus the wheel's offset x), the joint's origin z (m), its
            index (-1: not such a wheel), its axis sign, the wheel's offset y and z from
            the joint (m).
    """

    nodes: NDArray[np.float64]
    tree: NDArray[np.int64]
    ends: NDArray[np.int64]
    chains: NDArray[np.float64]
    rolled: NDArray[np.float64]

    def plain(self) -> tuple[list[Any], list[Any], list[int], list[Any], list[Any]]:
        """The same as nested lists of floats and ints: what `centre_rates` reads fastest as
        Python, where indexing an array costs several times a list's."""
        return (self.nodes.tolist(), self.tree.tolist(), self.ends.tolist(),
                self.chains.tolist(), self.rolled.tolist())


def centre_3d(pitch: float, angles: Sequence[float], chain: Sequence[Sequence[float]]) -> Vec2:
    """World-aligned (x, z) of a wheel centre (m) at the end of a chain of joints about ±x
    and ±y, for body ``pitch`` (rad) and suspension ``angles`` (rad); see `_centre_3d`."""
    x, z, _ = _centre_3d(pitch, angles, chain)
    return x, z


def _centre_3d(pitch: float, angles: Any, chain: Any) -> tuple[float, float, float]:
    """`centre_3d`, and the pitch of the link the wheel turns on (rad): the rows x and z
    of `RoverGeometry.wheel_position` in plain floats (the rotation's rows a and c; the
    lateral row changes neither), turned by the ``pitch``, and β + Σ q over the joints
    about ±y (a roll about x leaves the pitch unchanged, to first order).

    ``chain``'s rows: joint origin x, y, z (m), joint index or -1, about x (true) or y,
    axis sign.  Plain Python, for `PlanarKinematics.wheel_centre`.
    """
    x = z = 0.0
    a0, a1, a2, c0, c1, c2 = 1.0, 0.0, 0.0, 0.0, 0.0, 1.0
    carrier = pitch
    for link in chain:
        ox, oy, oz, joint, about_x, sign = link
        x += a0 * ox + a1 * oy + a2 * oz
        z += c0 * ox + c1 * oy + c2 * oz
        index = int(joint)
        if index >= 0:
            q = sign * angles[index]
            cq, sq = cos(q), sin(q)
            if about_x:  # R·Rx(q): columns 1 and 2 turn
                a1, a2 = a1 * cq + a2 * sq, a2 * cq - a1 * sq
                c1, c2 = c1 * cq + c2 * sq, c2 * cq - c1 * sq
            else:  # R·Ry(q): columns 0 and 2 turn
                a0, a2 = a0 * cq - a2 * sq, a0 * sq + a2 * cq
                c0, c2 = c0 * cq - c2 * sq, c0 * sq + c2 * cq
                carrier += q
    c, s = cos(pitch), sin(pitch)  # `rotate`, written out
    return x * c + z * s, -x * s + z * c, carrier


def _chain_rate(pitch: float, pitch_rate: float, angles: Any, angle_rates: Any, chain: Any
                ) -> tuple[float, float, float]:
    """The rate of change of `_centre_3d` (m/s, x and z; rad/s, the carrier's pitch),
    analytically: `_centre_3d`'s loop differentiated in time, the rotation's rows carried
    with their rates.  Turned by a joint about x, a row's pair (u, w) becomes
    (u', w') = (u cos q + w sin q, w cos q − u sin q) and its rate (u̇, ẇ) becomes
    (u̇ cos q + ẇ sin q + q̇·w', ẇ cos q − u̇ sin q − q̇·u'); about y likewise with −q
    for q.  The pitch β turns the result: d/dt rotate(c, β) = rotate(ċ, β) + β̇·(z', −x')
    for the centre c and its turned (x', z').  Exact where a central difference of
    `_centre_3d` is not, and one pass where that takes two.
    """
    x = z = dx = dz = 0.0
    a0, a1, a2, c0, c1, c2 = 1.0, 0.0, 0.0, 0.0, 0.0, 1.0
    da0 = da1 = da2 = dc0 = dc1 = dc2 = 0.0  # the rotation's rows' rates
    carrier_rate = pitch_rate
    for link in chain:
        ox, oy, oz, joint, about_x, sign = link
        x += a0 * ox + a1 * oy + a2 * oz
        z += c0 * ox + c1 * oy + c2 * oz
        dx += da0 * ox + da1 * oy + da2 * oz
        dz += dc0 * ox + dc1 * oy + dc2 * oz
        index = int(joint)
        if index >= 0:
            q, rate = sign * angles[index], sign * angle_rates[index]
            cq, sq = cos(q), sin(q)
            if about_x:  # R·Rx(q): columns 1 and 2 turn
                a1, a2 = a1 * cq + a2 * sq, a2 * cq - a1 * sq
                c1, c2 = c1 * cq + c2 * sq, c2 * cq - c1 * sq
                da1, da2 = da1 * cq + da2 * sq + rate * a2, da2 * cq - da1 * sq - rate * a1
                dc1, dc2 = dc1 * cq + dc2 * sq + rate * c2, dc2 * cq - dc1 * sq - rate * c1
            else:  # R·Ry(q): columns 0 and 2 turn
                a0, a2 = a0 * cq - a2 * sq, a0 * sq + a2 * cq
                c0, c2 = c0 * cq - c2 * sq, c0 * sq + c2 * cq
                da0, da2 = da0 * cq - da2 * sq - rate * a2, da0 * sq + da2 * cq + rate * a0
                dc0, dc2 = dc0 * cq - dc2 * sq - rate * c2, dc0 * sq + dc2 * cq + rate * c0
                carrier_rate += rate
    c, s = cos(pitch), sin(pitch)  # `rotate`, written out, and its rate
    turned_x, turned_z = x * c + z * s, -x * s + z * c
    return (dx * c + dz * s + pitch_rate * turned_z, -dx * s + dz * c - pitch_rate * turned_x,
            carrier_rate)


def _rolled_rate(pitch: float, pitch_rate: float, angles: Any, angle_rates: Any, link: Any
                 ) -> tuple[float, float, float]:
    """`_chain_rate` of a wheel hung from the body by one joint about ±x and nothing
    else (the CRAB's rolling bogie), from its `RatePlan.rolled` row ``link``: the same
    operations less those on the rotation's entries that stay 0 or 1 there, so the
    same value to the bit for finite readings (a zero's sign aside) in far fewer
    operations.

    Turned by the roll q, the wheel's offset (y, z) from the joint leaves x alone and
    adds sin q·y + cos q·z to z, at the rate q̇·(cos q·y − sin q·z); the pitch turns
    the sum as in `_chain_rate`.
    """
    x, z, joint, sign, oy, oz = link
    index = int(joint)
    q, rate = sign * angles[index], sign * angle_rates[index]
    cq, sq = cos(q), sin(q)
    z += sq * oy + cq * oz
    dz = (rate * cq) * oy + (-(rate * sq)) * oz
    c, s = cos(pitch), sin(pitch)  # `rotate`, written out, and its rate
    turned_x, turned_z = x * c + z * s, -x * s + z * c
    return dz * s + pitch_rate * turned_z, dz * c - pitch_rate * turned_x, pitch_rate


def centre_rates(nodes: Any, tree: Any, ends: Any, chains: Any, rolled: Any, pitch: float,
                 pitch_rate: float, angles: Any, angle_rates: Any
                 ) -> list[tuple[float, float, float]]:
    """Per wheel of a side (front, middle, rear): the rate of change of its centre (m/s,
    x and z) and of the pitch of the link it turns on (rad/s).

    For a planar chain, analytically: each origin rotated by its accumulated angle a
    turns at ȧ, d/dt rotate(o, a) = ȧ·(z', −x') for the rotated (x', z'); the links
    the wheels share are computed once.  A wheel below a joint about ±x, by
    `_chain_rate`, also analytically, or by `_rolled_rate` where one joint alone hangs
    it from the body.  Compiled with the contact-angle estimator's update
    (its hot path), which hands it arrays; as Python it runs several times faster on
    plain lists (`RatePlan.plain`), which it takes as well: it only indexes and
    unpacks its inputs.

    Args:
        nodes, tree, ends, chains, rolled: the side's `RatePlan` (arrays, or its `plain`
            lists).
        pitch: body pitch, rad (positive nose down).
        pitch_rate: its rate, rad/s.
        angles: suspension angles, rad, in ``geometry.suspension_joints`` order.
        angle_rates: their rates, rad/s.

    Returns:
        (3,) tuples (vx, vz, carrier pitch rate), front, middle, rear.
    """
    states = [(0.0, 0.0, 0.0, 0.0)] * len(nodes)  # per node: vx, vz, angle, rate
    for k in range(len(nodes)):
        ox, oz, sign = nodes[k]
        parent, joint = tree[k]
        if parent < 0:
            vx = vz = 0.0
            angle, rate = pitch, pitch_rate
        else:
            vx, vz, angle, rate = states[parent]
        c, s = cos(angle), sin(angle)  # `rotate`, written out
        vx += rate * (-ox * s + oz * c)
        vz -= rate * (ox * c + oz * s)
        if joint >= 0:
            angle += sign * angles[joint]
            rate += sign * angle_rates[joint]
        states[k] = (vx, vz, angle, rate)
    out = [(0.0, 0.0, 0.0)] * 3
    for wheel in range(3):
        end = ends[wheel]
        if end >= 0:
            vx, vz, _, rate = states[end]
            out[wheel] = (vx, vz, rate)
        elif rolled[wheel][2] >= 0:  # hung from the body by one joint about ±x
            out[wheel] = _rolled_rate(pitch, pitch_rate, angles, angle_rates, rolled[wheel])
        else:  # below a joint about ±x, and others
            out[wheel] = _chain_rate(pitch, pitch_rate, angles, angle_rates, chains[wheel])
    return out


class PlanarKinematics:
    """Kinematics of a suspension whose passive joints turn about ±y, or about ±x.

    Chains of joints about ±y (rocker, bogie) are planar: each wheel centre is the
    sum of the joint origins rotated by the accumulated angle β + Σ q, in plain
    Python.  A wheel below a joint about ±x (the CRAB's rolling rear bogie) takes
    `RoverGeometry.wheel_position`'s 3-D forward kinematics, which gives the
    ±(w/2)·sin θ height change of each side, before the pitch rotation.

    Args:
        geometry: the rover geometry (its URDF).

    Raises:
        ValueError: a passive joint turns about another axis, or a joint origin
            carries a rotation.
    """

    def __init__(self, geometry: RoverGeometry) -> None:
        self.geometry = geometry
        index = {name: k for k, name in enumerate(geometry.suspension_joints)}
        # chain[side][position]: list of (origin x, origin z, joint index or -1, axis sign)
        self._chains: dict[str, dict[str, list[tuple[float, float, int, float]]]] = {}
        # the wheels below a joint about ±x (the CRAB's rolling bogie), with their 3-D chains:
        # (origin x, y, z, joint index or -1, about x?, axis sign)
        self._rolling: dict[tuple[str, str], list[tuple[float, float, float, int, bool, float]]]
        self._rolling = {}
        for side in SIDES:
            self._chains[side] = {}
            for position in WHEEL_POSITIONS:
                links, links_3d, rolling = [], [], False
                for joint in geometry.chain(wheel_link(f"{position}_{side}")):
                    if np.any(np.abs(joint.origin_rpy) > 1e-9):
                        raise ValueError(f"joint {joint.name!r} has a rotated origin")
                    moving = joint.type == "revolute"
                    about_x = moving and abs(abs(joint.axis[1]) - 1.0) > 1e-9
                    if about_x:
                        if abs(abs(joint.axis[0]) - 1.0) > 1e-9:
                            raise ValueError(f"joint {joint.name!r} turns about neither ±y nor ±x")
                        rolling = True
                    ox, oy, oz = (float(v) for v in joint.origin_xyz)
                    joint_index = index[joint.name] if moving else -1
                    links.append((ox, oz, joint_index, float(np.sign(joint.axis[1]))))
                    links_3d.append((ox, oy, oz, joint_index, about_x,
                                     float(np.sign(joint.axis[0] if about_x else joint.axis[1]))))
                self._chains[side][position] = links
                if rolling:
                    self._rolling[(side, position)] = links_3d
        #: per side, its kinematics as arrays, for `centre_rates`
        self.rate_plans = {side: self._rate_plan(side) for side in SIDES}
        self.links = {side: self._side_links(side) for side in SIDES}

    def _rate_plan(self, side: str) -> RatePlan:
        """The side's planar chains as one tree, the links they share (rocker, bogie) once,
        and the 3-D chains of its wheels below a joint about ±x (`RatePlan`)."""
        nodes: list[tuple[float, float, float]] = []
        tree: list[tuple[int, int]] = []
        index: dict[tuple[tuple[float, float, int, float], ...], int] = {}
        ends = []
        chains = [self._rolling.get((side, position), []) for position in WHEEL_POSITIONS]
        for position, chain_3d in zip(WHEEL_POSITIONS, chains, strict=True):
            if chain_3d:
                ends.append(-1)
                continue
            chain = self._chains[side][position]
            parent = -1
            for depth in range(len(chain)):
                prefix = tuple(chain[:depth + 1])
                if prefix not in index:
                    index[prefix] = len(nodes)
                    ox, oz, joint, sign = chain[depth]
                    nodes.append((ox, oz, sign))
                    tree.append((parent, joint))
                parent = index[prefix]
            ends.append(parent)
        padded = np.zeros((len(WHEEL_POSITIONS), max(map(len, chains)) or 1, 6))
        padded[:, :, 3] = -1  # no joint
        rolled = np.zeros((len(WHEEL_POSITIONS), 6))
        rolled[:, 2] = -1  # not hung by one joint about ±x
        for rows, row, chain_3d in zip(padded, rolled, chains, strict=True):
            if chain_3d:
                rows[:len(chain_3d)] = chain_3d
            if len(chain_3d) == 2 and chain_3d[0][4] and chain_3d[1][3] < 0:
                (x, _, z, joint, _, sign), (offset_x, oy, oz, _, _, _) = chain_3d
                row[:] = x + offset_x, z, joint, sign, oy, oz
        return RatePlan(np.array(nodes, dtype=np.float64).reshape(-1, 3),
                        np.array(tree, dtype=np.int64).reshape(-1, 2),
                        np.array(ends, dtype=np.int64), padded, rolled)

    def wheel_centre(self, pitch: float, angles: Sequence[float], side: str, position: str) -> Vec2:
        """World-aligned (x, z) of a wheel centre relative to the body origin, m."""
        chain_3d = self._rolling.get((side, position))
        if chain_3d is not None:  # 3-D chain: the roll moves the wheel up or down
            return centre_3d(pitch, angles, chain_3d)
        x = z = 0.0
        angle = pitch
        for ox, oz, joint, sign in self._chains[side][position]:
            dx, dz = rotate(ox, oz, angle)
            x += dx
            z += dz
            if joint >= 0:
                angle += sign * angles[joint]
        return x, z

    def side_centre_rates(self, pitch: float, pitch_rate: float, angles: Sequence[float],
                          angle_rates: Sequence[float], side: str) -> NDArray[np.float64]:
        """(3, 3): per wheel of ``side`` (front, middle, rear), the rate of change of
        `wheel_centre` (m/s, x and z) and of `carrier_pitch` (rad/s); see `centre_rates`.

        Args:
            pitch: body pitch, rad (positive nose down).
            pitch_rate: its rate, rad/s.
            angles: suspension angles, rad, in ``geometry.suspension_joints`` order.
            angle_rates: their rates, rad/s.
            side: "left" or "right".
        """
        return np.array(centre_rates(*self.rate_plans[side].plain(), pitch, pitch_rate,
                                     [float(a) for a in angles],
                                     [float(r) for r in angle_rates]))

    def carrier_pitch(self, pitch: float, angles: Sequence[float], side: str, position: str
                      ) -> float:
        """Pitch (rad, positive nose down) of the link a wheel turns on: β + Σ q over the
        joints about ±y (a roll about x leaves the pitch unchanged, to first order)."""
        angle = pitch
        for _, _, joint, sign in self._chains[side][position]:
            if joint >= 0:
                angle += sign * angles[joint]
        return angle

    def offsets(self, pitch: float, angles: Sequence[float]) -> dict[str, tuple[Vec2, Vec2]]:
        """``{side: (Δf, Δb)}``: front and rear wheel centres minus the middle one, m.

        Args:
            pitch: body pitch, rad (positive nose down).
            angles: suspension angles, rad, in ``geometry.suspension_joints`` order.
        """
        result = {}
        for side in SIDES:
            fx, fz = self.wheel_centre(pitch, angles, side, "front")
            mx, mz = self.wheel_centre(pitch, angles, side, "middle")
            bx, bz = self.wheel_centre(pitch, angles, side, "rear")
            result[side] = ((fx - mx, fz - mz), (bx - mx, bz - mz))
        return result

    def _side_links(self, side: str) -> SideLinks:
        zero = [0.0] * len(self.geometry.suspension_joints)
        front = np.array(self.wheel_centre(0.0, zero, side, "front"))
        middle = np.array(self.wheel_centre(0.0, zero, side, "middle"))
        rear = np.array(self.wheel_centre(0.0, zero, side, "rear"))
        # the pivot: origin of the deepest joint shared by the front and middle wheel chains
        front_chain = self.geometry.chain(wheel_link(f"front_{side}"))
        middle_chain = self.geometry.chain(wheel_link(f"middle_{side}"))
        shared = [a for a, b in zip(front_chain, middle_chain, strict=False) if a.name == b.name]
        pivot = np.zeros(2)
        for joint in shared:
            pivot += (joint.origin_xyz[0], joint.origin_xyz[2])
        axis = (front - middle) / np.linalg.norm(front - middle)
        normal = np.array([-axis[1], axis[0]])
        relative = pivot - middle
        return SideLinks(
            front_middle=float(np.linalg.norm(front - middle)),
            pivot=(float(relative @ axis), float(relative @ normal)),
            pivot_rear=float(np.linalg.norm(pivot - rear)),
        )
