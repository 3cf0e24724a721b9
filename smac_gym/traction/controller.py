"""Wheel speeds from contact angles: every wheel of a side moving as the rigid suspension allows.

Iagnemma & Dubowsky's traction control sets the wheel speeds so that the wheels
do not fight: on each rigid link, the velocities of the two wheel centres (each
along its ground tangent, at the contact angle γ) must agree along the link.
For one side, with the bogie carrying the front and middle wheels and a second
link (the rocker, or the CRAB's body) from the bogie pivot to the rear wheel
(`smac_gym.rover.kinematics.SideLinks`), in the world-aligned x–z plane:

1. the middle wheel's rim speed is the reference, s_m;
2. the bogie (unit vector u from the middle to the front centre):
   s_f·(t_f·u) = s_m·(t_m·u), and the bogie turns at Ω = (v_f − v_m)·n / L,
   n being u turned 90° upward;
3. the pivot moves at v_p = v_m + Ω·n(p_p − p_m), and the rear link (unit
   vector w from the rear centre to the pivot): s_r·(t_r·w) = v_p·w;
4. the speeds are scaled so that the wheel centres advance at the nominal speed
   on average, and each motor's command is its rim speed over r less the turn
   of its carrier (the motor turns relative to the bogie or rocker).

numpy-free: plain floats, one side at a time.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from smac_gym.rover.geometry import WHEEL_POSITIONS
from smac_gym.rover.kinematics import PlanarKinematics

Triple = tuple[float, float, float]
#: The cosine below which a wheel's tangent is taken as square to its link (a
#: contact angle 85° off the link): the constraint no longer sets its speed.
MIN_COSINE = math.cos(math.radians(85.0))


def _unit(x: float, z: float) -> tuple[float, float, float]:
    length = math.hypot(x, z) or 1e-12
    return x / length, z / length, length


def side_wheel_speeds(
    kinematics: PlanarKinematics, pitch: float, angles: Sequence[float],
    contact_angles: Sequence[float], side: str, speed: float,
) -> tuple[Triple, Triple]:
    """Rim speeds (m/s) of one side's wheels (front, middle, rear), and their carriers' pitch rates.

    Args:
        kinematics: the rover's suspension kinematics.
        pitch: body pitch, rad (positive nose down).
        angles: suspension angles, rad, in ``geometry.suspension_joints`` order.
        contact_angles: (front, middle, rear) contact angles, rad (positive: the
            ground rises ahead).
        side: "left" or "right".
        speed: the nominal forward speed of the wheel centres, m/s.

    Returns:
        ``((s_f, s_m, s_r), (carrier rates))``: rim speeds, m/s, and the pitch
        rates (rad/s, positive nose down) of the links the wheels turn on.
    """
    front, middle, rear = (kinematics.wheel_centre(pitch, angles, side, p)
                           for p in WHEEL_POSITIONS)
    tangent = [(math.cos(g), math.sin(g)) for g in contact_angles]
    link = kinematics.links[side]
    # the bogie, middle → front
    ux, uz, length = _unit(front[0] - middle[0], front[1] - middle[1])
    nx, nz = -uz, ux
    along, normal = link.pivot
    pivot = (middle[0] + along * ux + normal * nx, middle[1] + along * uz + normal * nz)
    s_m = 1.0
    v_m = (s_m * tangent[1][0], s_m * tangent[1][1])
    cos_f = tangent[0][0] * ux + tangent[0][1] * uz
    s_f = (v_m[0] * ux + v_m[1] * uz) / cos_f if abs(cos_f) > MIN_COSINE else s_m
    v_f = (s_f * tangent[0][0], s_f * tangent[0][1])
    bogie_rate = ((v_f[0] - v_m[0]) * nx + (v_f[1] - v_m[1]) * nz) / length  # CCW in x–z
    # the pivot, and the rear link rear → pivot
    rx, rz = pivot[0] - middle[0], pivot[1] - middle[1]
    v_p = (v_m[0] - bogie_rate * rz, v_m[1] + bogie_rate * rx)
    wx, wz, rear_length = _unit(pivot[0] - rear[0], pivot[1] - rear[1])
    cos_r = tangent[2][0] * wx + tangent[2][1] * wz
    s_r = (v_p[0] * wx + v_p[1] * wz) / cos_r if abs(cos_r) > MIN_COSINE else s_m
    v_r = (s_r * tangent[2][0], s_r * tangent[2][1])
    rear_rate = ((v_p[0] - v_r[0]) * -wz + (v_p[1] - v_r[1]) * wx) / rear_length
    # scale: the wheel centres advance at the nominal speed on average
    advance = (v_f[0] + v_m[0] + v_r[0]) / 3.0
    scale = speed / advance if advance > 1e-6 else 0.0
    rims = (s_f * scale, s_m * scale, s_r * scale)
    # a counter-clockwise turn in x–z (x forward, z up) is nose up: pitch rate −Ω
    carriers = (-bogie_rate * scale, -bogie_rate * scale, -rear_rate * scale)
    return rims, carriers
