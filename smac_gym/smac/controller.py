"""SMAC's wheel-speed controller (paper §2.3): the speed each wheel needs so that none slips.

For one side, given a wheel-centre path T and the front wheel's position:

1. move the front wheel ``v·Δt`` along the path (a chord of that length; past
   the known end, the path is extrapolated linearly with its last slope);
2. place the middle wheel on the path at the bogie's front–middle distance
   behind the front wheel, then the rear wheel on the path at the rocker's
   pivot–rear distance from the bogie pivot (`SideLinks`);
3. each wheel's path length over Δt, divided by the wheel radius, is its
   angular-speed command (saturated at ω_max), less the turn of the bogie or
   rocker it is mounted on: the motor turns relative to that link, and pure
   rolling fixes the wheel's turn relative to the ground.

The same controller serves SMAC (fed its estimated profile) and the oracle (fed
the true path and the true front wheel position).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from smac_gym.rover.kinematics import SideLinks
from smac_gym.smac.terrain_profile import TerrainProfile

#: Iterations of the rigid-link placements (Newton, falling back to bisection) ...
NEWTON_STEPS = 12
#: ... until x moves less than this, m.
TOLERANCE = 1e-7


def _at_distance(
    profile: TerrainProfile, x_ref: float, z_ref: float, length: float, guess: float,
    ahead: bool,
) -> float:
    """The x where the path lies ``length`` from (x_ref, z_ref), ahead of or behind x_ref.

    Solves g(x) = |(x, T(x)) − (x_ref, z_ref)|² − length² = 0 by Newton's method
    from ``guess``, safeguarded by bisection: g < 0 at x_ref and g ≥ 0 at
    x_ref ± length bracket the root.
    """
    inside, outside = x_ref, x_ref + length if ahead else x_ref - length  # g < 0, g ≥ 0
    x = min(max(guess, min(inside, outside)), max(inside, outside))
    for _ in range(NEWTON_STEPS):
        z, slope = profile.height_slope(x)
        dx, dz = x - x_ref, z - z_ref
        g = dx * dx + dz * dz - length * length
        if abs(g) < 1e-12:
            break
        if g < 0:
            inside = x
        else:
            outside = x
        dg = 2.0 * dx + 2.0 * dz * slope
        step = x - g / dg if dg != 0.0 else inside
        lo, hi = min(inside, outside), max(inside, outside)
        new = step if lo < step < hi else 0.5 * (inside + outside)
        if abs(new - x) < TOLERANCE:
            return new
        x = new
    return x


class WheelSpeedController:
    """Per-side wheel speeds from a path and the front wheel position.

    Args:
        links: the rigid links of each side, from the kinematics.
        wheel_radius: m.
        max_wheel_speed: ω_max, rad/s.
    """

    def __init__(
        self, links: dict[str, SideLinks], wheel_radius: float, max_wheel_speed: float
    ) -> None:
        self.links = links
        self.wheel_radius = wheel_radius
        self.max_wheel_speed = max_wheel_speed
        # the last placement of each side: the next tick's starting guess
        self._previous: dict[str, tuple[float, float, float]] = {}

    def reset(self) -> None:
        """Forget the last placements (a new episode: nothing carries over)."""
        self._previous.clear()

    def place(
        self, profile: TerrainProfile, x_front: float, side: str,
        guess: tuple[float, float] | None = None,
    ) -> tuple[tuple[float, float, float], tuple[float, float]]:
        """Put one side's wheels on the path with the front wheel centre at ``x_front``.

        Returns:
            ``((x_front, x_middle, x_rear), (bogie_pitch, rocker_pitch))``: the
            wheel centres' x (m) and the pitch (rad, positive nose down, up to a
            constant) of the link carrying the front and middle wheels and of the
            link carrying the rear wheel and the pivot.
        """
        link = self.links[side]
        z_front = profile.height(x_front)
        middle_guess, rear_guess = guess or (x_front - link.front_middle, None)
        x_middle = _at_distance(profile, x_front, z_front, link.front_middle, middle_guess,
                                ahead=False)
        z_middle = profile.height(x_middle)
        ux, uz = (x_front - x_middle) / link.front_middle, (z_front - z_middle) / link.front_middle
        along, normal = link.pivot
        pivot_x = x_middle + along * ux - normal * uz
        pivot_z = z_middle + along * uz + normal * ux
        if rear_guess is None:
            rear_guess = pivot_x - link.pivot_rear
        x_rear = _at_distance(profile, pivot_x, pivot_z, link.pivot_rear, rear_guess, ahead=False)
        z_rear = profile.height(x_rear)
        bogie_pitch = -math.atan2(uz, ux)
        rocker_pitch = -math.atan2(pivot_z - z_rear, pivot_x - x_rear)
        return (x_front, x_middle, x_rear), (bogie_pitch, rocker_pitch)

    def wheel_speeds(
        self, profile: TerrainProfile, x_front: float, side: str, speed: float, dt: float
    ) -> tuple[float, float, float]:
        """Angular-speed commands (rad/s) of the front, middle and rear wheel of ``side``.

        A wheel's command is its path length over Δt divided by r, less the turn
        of the link it is mounted on (the motor turns relative to that link).

        Args:
            profile: the wheel-centre path of that side.
            x_front: the front wheel centre's x now, m.
            side: "left" or "right".
            speed: desired speed of the front wheel along its path, m/s.
            dt: the control period, s.
        """
        step = speed * dt
        slope = profile.slope(x_front)
        x_next = _at_distance(profile, x_front, profile.height(x_front), step,
                              x_front + step / math.sqrt(1.0 + slope * slope), ahead=True)
        previous = self._previous.get(side)
        guess = None if previous is None else (previous[1] + x_front - previous[0],
                                               previous[2] + x_front - previous[0])
        now, pitch_now = self.place(profile, x_front, side, guess=guess)
        later, pitch_later = self.place(profile, x_next, side, guess=(now[1] + x_next - x_front,
                                                                       now[2] + x_next - x_front))
        self._previous[side] = later
        carrier_turn = (pitch_later[0] - pitch_now[0],) * 2 + (pitch_later[1] - pitch_now[1],)
        height: Callable[[float], float] = profile.height
        commands = []
        for x0, x1, turn in zip(now, later, carrier_turn, strict=True):
            length = math.copysign(math.hypot(x1 - x0, height(x1) - height(x0)), x1 - x0)
            omega = (length / self.wheel_radius - turn) / dt
            commands.append(min(max(omega, -self.max_wheel_speed), self.max_wheel_speed))
        return commands[0], commands[1], commands[2]
