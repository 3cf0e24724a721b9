"""The soil under the rover's wheels: its surface, the ruts wheels leave, and the contact forces.

`SoilTracks` holds, for each side of the track, the undisturbed soil surface on
the course grid (`smac_gym.rover.terrain`) and the plastic depth of the rut
wheels have pressed into it.  At every physics step `SoilTracks.contact` turns
the wheels' poses and velocities into the soil's forces on them (the model of
`smac_gym.rover.soil`, through its `SoilTable`), and records each wheel's rut.
It runs one wheel at a time on Python floats (for six wheels, cheaper than
numpy's small-array calls: ``docs/performance.md``) and knows nothing of PyBullet:
`smac_gym.rover.soil_coupling` reads the wheels and applies the forces.

Geometry, per wheel, in the vertical plane of its heading:

* the soil surface is the line through the undisturbed surface under the wheel
  centre, sloped as the surface is half a radius behind and ahead of it;
* the sinkage is the depth of the rim's lowest point below that line, measured
  along its normal: z = r − (distance from the centre to the line);
* the rut depth the wheel meets is read one grid cell ahead of its centre, in
  its direction of travel; a wheel writes its rut (its sinkage minus the
  elastic part, peak stress / E) into the cells its centre leaves behind.

Where the course is rigid (`Terrain.rigid_left` / ``rigid_right``), there is no
soil: PyBullet's contact with the heightfield carries the wheel there, and the
soil surface under a rigid run is the line between the soil on either side (a
board lies on the sand), so a wheel on the board is above it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from smac_gym.rover.soil import (
    MAX_SINKAGE,
    REST_SPEED,
    STALL_MASS,
    STALL_RAMP,
    Soil,
    soil_table,
)
from smac_gym.rover.terrain import RESOLUTION, Terrain


@dataclass
class SoilContact:
    """The soil's action on each wheel at one physics step (world frame, SI units, per wheel)."""

    force: list[tuple[float, float, float]]
    """N, the resultant force."""
    point: list[tuple[float, float, float]]
    """m, where it acts: on the contact, placed so that its moment about the
    axle is the soil's resistive torque."""
    sinkage: list[float]
    """m, along the soil surface's normal."""
    normal_force: list[float]
    """N, along the soil surface's normal (damping included)."""
    drawbar_pull: list[float]
    """N, along the direction of travel."""
    resistive_torque: list[float]
    """N·m, against the wheel's rotation in its direction of travel."""


def _soil_surface(z: NDArray[np.float64], rigid: NDArray[np.bool_]) -> NDArray[np.float64]:
    """``z`` with each rigid run replaced by the line between the soil on either side."""
    if not rigid.any():
        return z.copy()
    soil = ~rigid
    if not soil.any():
        return np.full_like(z, -np.inf)  # no soil anywhere
    index = np.arange(len(z))
    return np.interp(index, index[soil], z[soil])


def explicit_rates(soil: Soil, radius: float, width: float, load: float) -> tuple[float, float]:
    """The rates at which the soil's forces change with a wheel's speed, N·s/m, at their
    largest: (the damping's, on the whole front arc; the shear's rest ramp, about twice the
    arc's shear strength under ``load`` N over `REST_SPEED`).

    Integrated explicitly, each is stable below 2·mass / time step for the mass it acts on
    (`RoverSim` refuses a soil past that).
    """
    arc = width * radius * 0.5 * math.pi  # the front quarter of the rim, m²
    damping = soil.damping * arc
    strength = soil.cohesion * arc + load * math.tan(math.radians(soil.friction_angle))
    return damping, 2.0 * strength / REST_SPEED


class SoilTracks:
    """The soil of a course under the wheels of both sides, with their ruts.

    Args:
        terrain: the course (its profiles and where it is rigid).
        soil: the soil's parameters.
        radius: wheel radius, m.
        width: wheel width, m.
        sides: for each wheel, 0 if it runs on the left profile, 1 on the right.
        time_step: the physics time step, s (an embedded wheel's stall, `STALL_MASS`).
        grouser_height, grousers: the wheels' grousers, m and a count
            (`smac_gym.rover.wheel.Wheel`; 0, 0: smooth).
    """

    def __init__(self, terrain: Terrain, soil: Soil, radius: float, width: float,
                 sides: list[int], time_step: float, *, grouser_height: float = 0.0,
                 grousers: int = 0) -> None:
        self.soil, self.radius, self.width = soil, float(radius), float(width)
        self.table = soil_table(soil, self.radius, self.width, grouser_height=grouser_height,
                                grousers=grousers)
        #: a grousered wheel's smooth rim, for its forces near rest (`contact`)
        self.rim_table = (soil_table(soil, self.radius, self.width) if grousers else None)
        #: the sinkage past which a wheel is embedded and stalls, m
        self.embedded = MAX_SINKAGE * self.radius
        #: an embedded wheel's stall rate, N·s/m
        self.stall = STALL_MASS / float(time_step)
        self.sides = [int(side) for side in sides]
        self.x0 = float(terrain.x[0])
        self.cells = len(terrain.x)
        # plain lists: the inner loop reads a few cells per wheel, one at a time
        self.rigid = [terrain.rigid_left.tolist(), terrain.rigid_right.tolist()]
        self.surface = [_soil_surface(terrain.z_left, terrain.rigid_left).tolist(),
                        _soil_surface(terrain.z_right, terrain.rigid_right).tolist()]
        self.rut = [[0.0] * self.cells, [0.0] * self.cells]
        self._last_cell: list[int | None] = [None] * len(self.sides)

    def reset(self) -> None:
        """Fresh soil: every rut smoothed away."""
        self.rut = [[0.0] * self.cells, [0.0] * self.cells]
        self._last_cell = [None] * len(self.sides)

    def _height(self, row: list[float], x: float) -> float:
        """``row`` (a side's soil surface) interpolated at ``x`` m, clamped to the course."""
        u = (x - self.x0) / RESOLUTION
        u = 0.0 if u < 0.0 else (u if u < self.cells - 1.000001 else self.cells - 1.000001)
        i = int(u)
        return row[i] + (u - i) * (row[i + 1] - row[i])

    def _slope(self, row: list[float], x: float, heading_x: float) -> float:
        """The soil surface's slope under a wheel centre at ``x`` m, along the heading.

        The surface's line under the wheel passes through the surface under the
        centre, sloped as the surface is half a radius behind and ahead;
        ``heading_x`` is the heading's x component (its sign: forwards or back).
        """
        r = self.radius
        rise = self._height(row, x + 0.5 * r) - self._height(row, x - 0.5 * r)
        return rise * math.copysign(1.0, heading_x) / r

    def surface_angle(self, wheel: int, x: float) -> float:
        """The soil surface's slope angle under ``wheel`` (`WHEEL_ORDER` index) at ``x`` m,
        rad, positive rising towards +x (the courses' forward direction)."""
        return math.atan(self._slope(self.surface[self.sides[wheel]], x, 1.0))

    def contact(self, wheels: list[tuple]) -> SoilContact:
        """The soil's forces on the wheels now, and the ruts they leave.

        Args:
            wheels: per wheel, (centre (m), orientation quaternion x y z w,
                velocity (m/s), angular velocity (rad/s)), world frame; the
                wheel spins about its +y axis (a positive spin rolls it
                forward, as the URDF's joint axes do).
        """
        r, table, soil = self.radius, self.table, self.soil
        out = SoilContact([], [], [], [], [], [])
        height = self._height
        for k, ((cx, cy, cz), (qx, qy, qz, qw), v, w) in enumerate(wheels):
            side = self.sides[k]
            # the spin axis, and the heading in the horizontal plane: axle × up
            ax, ay = 2 * (qx * qy - qz * qw), 1 - 2 * (qx * qx + qz * qz)
            az = 2 * (qy * qz + qx * qw)
            norm = math.hypot(ax, ay) or 1e-12
            fx, fy = ay / norm, -ax / norm
            row = self.surface[side]
            slope = self._slope(row, cx, fx)
            cos_a = 1.0 / math.sqrt(1.0 + slope * slope)
            sin_a = slope * cos_a
            tx, ty, tz = cos_a * fx, cos_a * fy, sin_a  # tangent, along the heading
            nx, ny, nz = -sin_a * fx, -sin_a * fy, cos_a  # normal, out of the soil
            sinkage = r - (cz - height(row, cx)) * cos_a
            cell = int((cx - self.x0) / RESOLUTION)
            cell = 0 if cell < 0 else (cell if cell < self.cells - 2 else self.cells - 2)
            if sinkage <= 0.0 or self.rigid[side][cell]:
                self._last_cell[k] = cell
                out.force.append((0.0, 0.0, 0.0))
                out.point.append((cx, cy, cz))
                for values in (out.sinkage, out.normal_force, out.drawbar_pull,
                               out.resistive_torque):
                    values.append(0.0)
                continue
            v_t = v[0] * tx + v[1] * ty + v[2] * tz
            v_n = v[0] * nx + v[1] * ny + v[2] * nz
            v_lat = v[0] * ax + v[1] * ay + v[2] * az
            rim = r * (w[0] * ax + w[1] * ay + w[2] * az)
            travel = math.copysign(1.0, v_t) if v_t else math.copysign(1.0, rim)
            speed = max(abs(v_t), abs(rim))
            slip = travel * (rim - v_t) / (speed if speed > REST_SPEED else REST_SPEED)
            # the rut ahead of the wheel, in its direction of travel, one cell on (a
            # wheel writes only the cells it has left, so it never reads its own)
            rut = height(self.rut[side], cx + math.copysign(RESOLUTION, travel * fx)) * cos_a
            along = abs(v_t)
            args = (sinkage, slip, rut, v_lat / (along if along > REST_SPEED else REST_SPEED),
                    speed / REST_SPEED if speed < REST_SPEED else 1.0,
                    along / REST_SPEED if along < REST_SPEED else 1.0)
            normal, pull, torque, lateral, peak, theta_e = table.forces(*args)
            if self.rim_table is not None and speed < REST_SPEED:
                # grousers: their tips outrun the rim only while the wheel turns; near rest
                # the rest ramp's slip would read a creeping, unturning wheel as one rolling,
                # and the tips' lead would push it along its creep (negative damping), so the
                # forces fade to the smooth rim's as the rim speed goes to zero
                q = abs(rim) / REST_SPEED
                smooth = self.rim_table.forces(*args)
                normal = q * normal + (1.0 - q) * smooth[0]
                pull = q * pull + (1.0 - q) * smooth[1]
                torque = q * torque + (1.0 - q) * smooth[2]
                lateral = q * lateral + (1.0 - q) * smooth[3]
            if v_n < 0.0:  # sinking: the soil's damping
                normal -= soil.damping * self.width * r * theta_e * v_n
            pull *= travel
            if sinkage > self.embedded:  # the soil closed over the rim: the wheel stalls
                hold = self.stall * min((sinkage - self.embedded) / (STALL_RAMP * r), 1.0)
                pull -= hold * v_t
                lateral -= hold * v_lat
            moment = -travel * torque  # the soil's torque about the axle
            # a point on the contact whose moment about the axle is the soil's torque:
            # with the offset o = o_t·t + o_n·n, the moment is o_n·F_t − o_t·F_n
            o_n = -(r - 0.5 * sinkage)
            o_t = min(max((o_n * pull - moment) / max(normal, 1e-9), -r), r)
            out.force.append((normal * nx + pull * tx + lateral * ax,
                              normal * ny + pull * ty + lateral * ay,
                              normal * nz + pull * tz + lateral * az))
            out.point.append((cx + o_t * tx + o_n * nx, cy + o_t * ty + o_n * ny,
                              cz + o_t * tz + o_n * nz))
            out.sinkage.append(sinkage)
            out.normal_force.append(normal)
            out.drawbar_pull.append(pull)
            out.resistive_torque.append(travel * torque)
            if along >= REST_SPEED:  # a wheel at rest (rocking, settling) leaves no rut
                self._record_rut(k, side, cell, (sinkage - peak / soil.elastic_modulus) / cos_a)
        return out

    def _record_rut(self, wheel: int, side: int, cell: int, depth: float) -> None:
        """The plastic ``depth`` (vertical, m) into the cells the wheel's centre has left behind.

        Called while the wheel travels (at `REST_SPEED` or faster); the cells it
        passed more slowly since are written when it does.  A cell is written
        once the centre is two cells past it: a wheel reads the rut one cell
        ahead, so it does not read its own fresh rut, and a wheel that reverses
        over more than that runs back into its own rut.
        """
        last = self._last_cell[wheel]
        self._last_cell[wheel] = cell
        if last is None or last == cell:
            return
        if cell > last:  # forwards: the cells now two or more behind, not written before
            low, high = last - 1, cell - 1
        else:  # backwards
            low, high = cell + 2, last + 2
        row = self.rut[side]
        for i in range(max(low, 0), min(high, self.cells)):
            if depth > row[i]:
                row[i] = depth
