"""The physics: one PyBullet client holding the terrain and the rover.

`RoverSim` owns a `BulletClient` (never the global client), builds the world
once, swaps terrains in place, restores the settled start state on reset, runs
the wheel motors and reads the ground truth.  Bodies and joints are addressed by
their URDF names.

Collision representation (measured, ``docs/environment.md``): the course
is one PyBullet heightfield on the 1 cm grid of `smac_gym.rover.terrain`, eight
columns across the track (left profile for y > 0, right for y < 0).  Its two
far corners are pinned at the ends of `HEIGHT_RANGE`, so the heightfield's
vertical origin never moves and a new course is written into it in place
(``replaceHeightfieldIndex``) in about a millisecond.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from smac_gym.rover.console import quiet
from smac_gym.rover.geometry import WHEEL_ORDER, RoverGeometry, wheel_joint, wheel_link
from smac_gym.rover.ground import Ground
from smac_gym.rover.soil_track import SoilContact, SoilTracks
from smac_gym.rover.terrain import COURSE_X, HEIGHT_RANGE, RESOLUTION, Terrain

with quiet(2):  # PyBullet prints its build time on stderr when imported
    import pybullet
    from pybullet_utils.bullet_client import BulletClient

GRAVITY = 9.81
#: Heightfield columns across the track and their spacing, m.
TRACK_COLUMNS = 8
TRACK_COLUMN_SPACING = 0.25
#: Half-width of the simulated track, m.
TRACK_HALF_WIDTH = 0.5 * (TRACK_COLUMNS - 1) * TRACK_COLUMN_SPACING
#: Wheel tyre friction; PyBullet multiplies it with the ground's.
WHEEL_FRICTION = 1.0
#: Physics rate and constraint-solver iterations of the environment's default,
#: chosen by the convergence study (``baselines/convergence.py``,
#: ``docs/environment.md``): slip and energy per metre within its tolerance of a
#: reference four times finer in both.
SIM_HZ = 480.0
SOLVER_ITERATIONS = 20
#: How long the rover settles on its wheels when the world is built, s.
SETTLE_TIME = 1.0
#: The largest servo step K·Δt/J allowed (the explicit servo diverges at 2; at 1.5 its
#: speed error shrinks by half each physics step even on a wheel in the air).
MAX_SERVO_STEP = 1.5
#: On a soil ground, the rigid heightfield lies this far below the soil surface
#: (bedrock, m): the soil model carries the wheels, PyBullet's contact only the
#: rigid obstacles and a wheel that digs this deep.
SOIL_DEPTH = 0.2
#: The soil ground truth `RoverSim.run` reports, per wheel.
SOIL_READINGS = ("sinkage", "drawbar_pull", "soil_normal_force", "soil_resistive_torque")


@dataclass
class RoverState:
    """Ground truth read from the simulator at one instant (SI units, world frame)."""

    base_position: NDArray[np.float64]
    """(3,) m."""
    base_orientation: NDArray[np.float64]
    """(4,) quaternion x, y, z, w."""
    rotation: NDArray[np.float64]
    """(3, 3) body-to-world rotation matrix of the orientation."""
    base_linear_velocity: NDArray[np.float64]
    """(3,) m/s."""
    base_angular_velocity: NDArray[np.float64]
    """(3,) rad/s, world frame."""
    suspension_angles: NDArray[np.float64]
    """Passive joint angles, rad, in `RoverGeometry.suspension_joints` order."""
    wheel_angles: NDArray[np.float64]
    """(6,) rad, unwrapped, in `WHEEL_ORDER`."""
    wheel_speeds: NDArray[np.float64]
    """(6,) rad/s."""
    wheel_centres: NDArray[np.float64]
    """(6, 3) m."""
    carrier_pitch: NDArray[np.float64]
    """(6,) rad: pitch (positive nose down) of the link each wheel turns on (bogie,
    rocker or body).  A wheel's rotation relative to the ground is its joint
    angle plus this."""
    contact_forces: NDArray[np.float64]
    """(6,) N, summed normal force of each wheel's contacts with the ground (on
    soil, the soil's normal force, mean over the last `RoverSim.run`, plus any
    rigid contact)."""
    contact_angles: NDArray[np.float64]
    """(6,) rad: each wheel's contact angle, the slope of the ground under it
    (positive rising towards +x, the course's direction), NaN for a wheel that
    touches nothing.  On rigid ground, for a wheel PyBullet has in contact, the
    slope of the wheel centre's path (`Terrain.wheel_centre_path`) under its
    centre: a disc's contact normal points at its centre, square to that path
    (PyBullet's own contact normals wobble by about 2° on flat ground as its
    cylinder rolls, an artefact of its collision shape).  On soil, the soil
    surface's slope under the wheel, combined with any rigid contact's by
    their normal forces."""


def apply_soil_forces(link_states: Callable[..., Any], apply_force: Callable[..., Any],
                      body: int, wheel_links: list[int], soil: SoilTracks) -> SoilContact:
    """The soil's forces on ``body``'s wheel links, from their state now, applied for one step.

    ``link_states`` and ``apply_force`` are a client's ``getLinkStates`` and
    ``applyExternalForce``, bound once by the caller (a `BulletClient` builds a
    new wrapper at every attribute access, and this runs at every physics step).
    PyBullet clears external forces after every ``stepSimulation``, so this
    runs before each one.  The wheels' spin axes are their links' +y axes.
    """
    links = link_states(body, wheel_links, computeLinkVelocity=1, computeForwardKinematics=1)
    # (link frame position, its orientation, linear and angular velocity)
    contact = soil.contact([(link[4], link[5], link[6], link[7]) for link in links])
    for link, force, point, load in zip(wheel_links, contact.force, contact.point,
                                        contact.normal_force, strict=True):
        if load > 0.0:
            apply_force(body, link, force, point, pybullet.WORLD_FRAME)
    return contact


def _pitch(q: tuple[float, float, float, float]) -> float:
    """Pitch (rad, positive nose down) of a frame's x-axis, from its quaternion (x, y, z, w)."""
    x, y, z, w = q
    forward = (1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w))
    return math.atan2(-forward[2], math.hypot(forward[0], forward[1]))


class RoverSim:
    """A rover on a heightfield course, in its own PyBullet client.

    Args:
        geometry: the rover model (its URDF is loaded).
        terrain: the first course.
        ground: contact parameters of the course surface.
        sim_dt: physics time step, s.
        solver_iterations: PyBullet's constraint-solver iterations per physics step.
        gui: open PyBullet's GUI instead of a headless (DIRECT) client.
    """

    def __init__(
        self,
        geometry: RoverGeometry,
        terrain: Terrain,
        ground: Ground,
        sim_dt: float,
        solver_iterations: int = SOLVER_ITERATIONS,
        gui: bool = False,
    ) -> None:
        self.geometry = geometry
        self.sim_dt = sim_dt
        self.solver_iterations = solver_iterations
        with quiet(1):  # PyBullet's C code prints "argv[0]=" on connect
            self.client = BulletClient(pybullet.GUI if gui else pybullet.DIRECT)
        # bound once: BulletClient builds a new wrapper on every attribute access
        c = self.client
        self._step_simulation = c.stepSimulation
        self._joint_states = c.getJointStates
        self._base_pose = c.getBasePositionAndOrientation
        self._base_velocity = c.getBaseVelocity
        self._link_states = c.getLinkStates
        self._contact_points = c.getContactPoints
        self._rotation_matrix = c.getMatrixFromQuaternion
        self._apply_force = c.applyExternalForce
        self._motor_torques = c.setJointMotorControlArray
        self._terrain_shape = -1
        try:
            self._build(terrain, ground)
        except BaseException:
            self.close()  # a world that cannot be built leaves no client behind
            raise

    def _build(self, terrain: Terrain, ground: Ground) -> None:
        """The world from scratch: physics settings, the course on its ground, the rover settled."""
        self.client.setGravity(0.0, 0.0, -GRAVITY)
        self.client.setPhysicsEngineParameter(
            fixedTimeStep=self.sim_dt, numSolverIterations=self.solver_iterations
        )
        self.ground = ground
        self.terrain = terrain
        self.terrain_id = self._create_terrain(terrain)
        self._centre_path_angles = self._path_angles(terrain)
        self.client.changeDynamics(self.terrain_id, -1, lateralFriction=ground.friction)
        self._load_rover()
        self.soil = self._soil_tracks(terrain)
        self.soil_readings = {key: np.zeros(len(WHEEL_ORDER)) for key in SOIL_READINGS}
        self._start_state = self._settle()

    # ------------------------------------------------------------- building
    def _heightfield(self, terrain: Terrain) -> list[float]:
        y = (np.arange(TRACK_COLUMNS) - 0.5 * (TRACK_COLUMNS - 1)) * TRACK_COLUMN_SPACING
        left, right = terrain.z_left, terrain.z_right
        if self.ground.soil is not None:  # the rigid bed under the soil, and obstacles on it
            left = np.where(terrain.rigid_left, left, left - SOIL_DEPTH)
            right = np.where(terrain.rigid_right, right, right - SOIL_DEPTH)
        heights = np.where(y[None, :] > 0, left[:, None], right[:, None])
        heights[0, 0], heights[0, -1] = HEIGHT_RANGE  # pin the vertical origin
        # PyBullet reads row-major by column: sample (i = x index, j = y index) at i + j·rows.
        return heights.T.ravel().tolist()

    def _create_terrain(self, terrain: Terrain) -> int:
        rows = len(terrain.x)
        self._terrain_shape = self.client.createCollisionShape(
            pybullet.GEOM_HEIGHTFIELD,
            meshScale=[RESOLUTION, TRACK_COLUMN_SPACING, 1.0],
            heightfieldData=self._heightfield(terrain),
            numHeightfieldRows=rows,
            numHeightfieldColumns=TRACK_COLUMNS,
        )
        centre = [0.5 * (COURSE_X[0] + COURSE_X[1]), 0.0, 0.5 * sum(HEIGHT_RANGE)]
        body = self.client.createMultiBody(0, self._terrain_shape, basePosition=centre)
        self.client.changeVisualShape(body, -1, rgbaColor=[0.76, 0.60, 0.42, 1.0])
        return body

    def set_terrain(self, terrain: Terrain) -> None:
        """Write a new course into the heightfield, in place (the rover is untouched)."""
        self.client.createCollisionShape(
            pybullet.GEOM_HEIGHTFIELD,
            meshScale=[RESOLUTION, TRACK_COLUMN_SPACING, 1.0],
            heightfieldData=self._heightfield(terrain),
            numHeightfieldRows=len(terrain.x),
            numHeightfieldColumns=TRACK_COLUMNS,
            replaceHeightfieldIndex=self._terrain_shape,
        )
        self.terrain = terrain
        self._centre_path_angles = self._path_angles(terrain)
        self.soil = self._soil_tracks(terrain)

    def _path_angles(self, terrain: Terrain) -> list[list[float]]:
        """Per side (0 left, 1 right), the slope angle (rad) of a wheel centre's path on its
        uniform grid (`_path_grid`: first x, spacing, last index), as plain floats."""
        paths = []
        for side in ("left", "right"):
            x, z = terrain.wheel_centre_path(self.geometry.wheel_radius, side)
            paths.append(np.arctan(np.gradient(z, x)).tolist())
        self._path_grid = (float(x[0]), float(x[1] - x[0]), float(len(x) - 1))
        return paths

    def _soil_tracks(self, terrain: Terrain) -> SoilTracks | None:
        if self.ground.soil is None:
            return None
        return SoilTracks(terrain, self.ground.soil, self.geometry.wheel_radius,
                          self.geometry.wheel_width, self._wheel_side)

    def set_ground(self, ground: Ground) -> None:
        """Put the course on a new ground, completely: the world is rebuilt and the rover settled.

        The start state settles on the ground (centimetres deeper on soil, whose
        heightfield is the rigid bed under it), so a new ground needs a new
        world.  A world rebuilt on ``ground`` is the world a new env on it
        builds.  Nothing happens when the ground does not change.
        """
        if ground == self.ground:
            return
        self.client.resetSimulation()
        self._build(self.terrain, ground)

    def _load_rover(self) -> None:
        g = self.geometry
        self.rover_id = rover = self.client.loadURDF(
            str(g.urdf_path),
            basePosition=[0.0, 0.0, self._start_height()],
            flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
        )
        self.joint_index = {
            self.client.getJointInfo(rover, i)[1].decode(): i
            for i in range(self.client.getNumJoints(rover))
        }
        self.link_index = {
            self.client.getJointInfo(rover, i)[12].decode(): i
            for i in range(self.client.getNumJoints(rover))
        }
        self._wheels = [self.joint_index[wheel_joint(w)] for w in WHEEL_ORDER]
        self._wheel_links = [self.link_index[wheel_link(w)] for w in WHEEL_ORDER]
        self._gain, self._torque_limit = g.drive_speed_gain, g.max_wheel_torque
        # the wheels are torque-driven (`run`): PyBullet's default velocity motor is switched off
        self.client.setJointMotorControlArray(rover, self._wheels, pybullet.VELOCITY_CONTROL,
                                              forces=[0.0] * len(self._wheels))
        self._suspension = [self.joint_index[j] for j in g.suspension_joints]
        self._wheel_of_link = {link: k for k, link in enumerate(self._wheel_links)}
        self._wheel_side = [0 if w.endswith("left") else 1 for w in WHEEL_ORDER]
        carriers = [g.joints[wheel_joint(w)].parent for w in WHEEL_ORDER]
        self._carrier_links = sorted({self.link_index[c] for c in carriers if c != g.base_link})
        self._carrier_of_wheel = [self._carrier_links.index(self.link_index[c])
                                  if c != g.base_link else -1 for c in carriers]  # -1: body
        self._state_links = self._wheel_links + self._carrier_links  # one look-up for both
        for link in self._wheel_links:
            ixx, iyy, izz = self.client.getDynamicsInfo(rover, link)[2]
            # the drive train turns with the wheel about its spin axis (y); set here, since
            # a URDF inertia tensor must be one rigid body's (PyBullet zeroes it otherwise)
            self.client.changeDynamics(rover, link, lateralFriction=WHEEL_FRICTION,
                                       localInertiaDiagonal=[ixx, iyy + g.drive_inertia, izz])
            inertia = iyy + g.drive_inertia
            if g.drive_speed_gain * self.sim_dt > MAX_SERVO_STEP * inertia:
                lowest = g.drive_speed_gain / (MAX_SERVO_STEP * inertia)
                raise ValueError(f"sim_hz {1 / self.sim_dt:g} is too low for the wheel servos "
                                 f"(stiffness {g.drive_speed_gain:g} N·m·s/rad on "
                                 f"{inertia:.4f} kg·m²): at least {lowest:.0f} Hz")
        for name, index in zip(g.suspension_joints, self._suspension, strict=True):
            # Passive joints: a zero-speed motor whose force limit is the joint's friction.
            self.client.setJointMotorControl2(
                rover, index, pybullet.VELOCITY_CONTROL, targetVelocity=0.0,
                force=g.joints[name].friction,
            )
        if g.differential is not None:
            left, right = (self.joint_index[j] for j in g.differential)
            # Gear ratio 1 on links of one multibody: q_left + q_right = 0.
            gear = self.client.createConstraint(
                rover, left, rover, right, pybullet.JOINT_GEAR, [0, 1, 0], [0, 0, 0], [0, 0, 0]
            )
            self.client.changeConstraint(gear, gearRatio=1.0, maxForce=1e4, erp=0.2)
        self.command_wheel_speeds(np.zeros(len(WHEEL_ORDER)))

    def _start_height(self) -> float:
        """Body height that puts the wheels just on the flat start (z = 0), m."""
        lowest = min(self.geometry.wheel_position(w, {})[2] for w in WHEEL_ORDER)
        return -lowest + self.geometry.wheel_radius + 0.002

    def _settle(self) -> int:
        self.run(int(round(SETTLE_TIME / self.sim_dt)))
        if self.soil is not None:
            self.soil.reset()
        #: the soil readings of the settled start (static sinkage), restored at reset
        self._start_readings = {key: value.copy() for key, value in self.soil_readings.items()}
        return self.client.saveState()

    # ---------------------------------------------------------------- running
    def reset(self, x_offset: float = 0.0) -> None:
        """Restore the settled start state, moved ``x_offset`` m along the track."""
        self.client.restoreState(self._start_state)
        if self.soil is not None:
            self.soil.reset()
        self.soil_readings = {key: value.copy() for key, value in self._start_readings.items()}
        if x_offset:
            position, orientation = self.client.getBasePositionAndOrientation(self.rover_id)
            self.client.resetBasePositionAndOrientation(
                self.rover_id, [position[0] + x_offset, position[1], position[2]], orientation
            )
        self.command_wheel_speeds(np.zeros(len(WHEEL_ORDER)))

    def command_wheel_speeds(self, omega: NDArray[np.float64]) -> None:
        """Speed targets of the six wheel motors, rad/s (`run` drives them)."""
        self._target = [float(w) for w in omega]

    def run(self, steps: int) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
        """Advance ``steps`` physics steps, driving the wheel motors towards their targets.

        Each wheel motor is a speed servo of finite stiffness: before every
        physics step it applies τ = K·(ω* − ω), clipped to ±τ_max (K the URDF's
        ``<drive speed_gain>``, τ_max its ``<limit effort>``), from the wheel's
        speed ω after the step before.  A servo of unbounded stiffness (a
        velocity constraint) has no converged answer on six wheels over rigid
        ground: how hard the wheels fight is then set by the constraint solver's
        residual, and the figures move with its iterations and rate
        (``docs/environment.md``).

        Returns, per wheel, the mean motor torque τ̄ (N·m) and mean mechanical
        power τ·ω (W) over the steps, and the motor energy Σ_wheels |τ̄·ω̄|·t
        (J, no regeneration) of the mean torque and speed over the steps'
        duration t.  On soil, the wheels' soil forces are applied before every
        physics step (PyBullet clears external forces after each) and
        `soil_readings` is updated.
        """
        step_simulation, joint_states, apply_torque = (self._step_simulation, self._joint_states,
                                                       self._motor_torques)
        rover, wheels, gain, limit = self.rover_id, self._wheels, self._gain, self._torque_limit
        target = self._target
        torque = [0.0] * len(wheels)
        power = [0.0] * len(wheels)
        speed = [0.0] * len(wheels)
        omega = [state[1] for state in joint_states(rover, wheels)]
        soil = self.soil
        if soil is not None:
            pull, load, resisting = [0.0] * len(wheels), [0.0] * len(wheels), [0.0] * len(wheels)
        for _ in range(steps):
            if soil is not None:
                contact = self._apply_soil(soil)
                pull = [a + b for a, b in zip(pull, contact.drawbar_pull, strict=True)]
                load = [a + b for a, b in zip(load, contact.normal_force, strict=True)]
                resisting = [a + b for a, b in zip(resisting, contact.resistive_torque,
                                                   strict=True)]
            tau = [min(max(gain * (w_star - w), -limit), limit)
                   for w_star, w in zip(target, omega, strict=True)]
            apply_torque(rover, wheels, pybullet.TORQUE_CONTROL, forces=tau)
            step_simulation()
            # joint state: (angle, speed, reaction forces, applied motor torque)
            omega = [state[1] for state in joint_states(rover, wheels)]
            for k in range(len(wheels)):
                torque[k] += tau[k]
                power[k] += tau[k] * omega[k]
                speed[k] += omega[k]
        if soil is not None:
            self.soil_readings = dict(zip(SOIL_READINGS, (
                np.array(contact.sinkage), np.array(pull) / steps, np.array(load) / steps,
                np.array(resisting) / steps), strict=True))
        mean_torque, mean_speed = np.array(torque) / steps, np.array(speed) / steps
        energy = float(np.abs(mean_torque * mean_speed).sum()) * steps * self.sim_dt
        return mean_torque, np.array(power) / steps, energy

    #: The soil ground truth of the last `run`, per wheel in `WHEEL_ORDER`: sinkage
    #: (m, at the end), drawbar pull (N), normal force (N) and resistive torque
    #: (N·m), means over the physics steps; zeros on rigid ground.
    soil_readings: dict[str, NDArray[np.float64]]

    def _apply_soil(self, soil: SoilTracks) -> SoilContact:
        """Compute the soil's forces on the wheels from their state now and apply them."""
        return apply_soil_forces(self._link_states, self._apply_force, self.rover_id,
                                 self._wheel_links, soil)

    def state(self) -> RoverState:
        """Read the ground truth now."""
        rover = self.rover_id
        position, orientation = self._base_pose(rover)
        linear, angular = self._base_velocity(rover)
        suspension = self._joint_states(rover, self._suspension)
        wheels = self._joint_states(rover, self._wheels)
        # forward kinematics recomputed: the cached link poses lag one physics step
        # (the wheels' centres, then their carriers' orientations)
        links = self._link_states(rover, self._state_links, computeForwardKinematics=True)
        centres = links[: len(self._wheel_links)]
        pitches = [_pitch(c[5]) for c in links[len(self._wheel_links) :]] + [_pitch(orientation)]
        rotation = np.array(self._rotation_matrix(orientation)).reshape(3, 3)
        forces = np.zeros(len(WHEEL_ORDER))
        for contact in self._contact_points(rover, self.terrain_id):
            wheel = self._wheel_of_link.get(contact[3])
            if wheel is not None:
                forces[wheel] += contact[9]
        angles = np.full(len(WHEEL_ORDER), np.nan)
        start, spacing, last = self._path_grid
        for k, link in enumerate(centres):
            if forces[k] > 0.0:  # the path's angle, linearly interpolated on its uniform grid
                u = min(max((link[4][0] - start) / spacing, 0.0), last)
                i = min(int(u), int(last) - 1)
                row = self._centre_path_angles[self._wheel_side[k]]
                angles[k] = row[i] + (u - i) * (row[i + 1] - row[i])
        if self.soil is not None:  # the soil's normal and the rigid one, weighted by their loads
            loads = self.soil_readings["soil_normal_force"]
            for k, load in enumerate(loads):
                if load > 0.0:
                    soil = self.soil.surface_angle(k, centres[k][4][0])
                    rigid = 0.0 if np.isnan(angles[k]) else angles[k]
                    angles[k] = math.atan2(load * math.sin(soil) + forces[k] * math.sin(rigid),
                                           load * math.cos(soil) + forces[k] * math.cos(rigid))
            forces += loads
        return RoverState(
            base_position=np.array(position),
            base_orientation=np.array(orientation),
            rotation=rotation,
            base_linear_velocity=np.array(linear),
            base_angular_velocity=np.array(angular),
            suspension_angles=np.array([s[0] for s in suspension]),
            wheel_angles=np.array([s[0] for s in wheels]),
            wheel_speeds=np.array([s[1] for s in wheels]),
            wheel_centres=np.array([s[4] for s in centres]),
            carrier_pitch=np.array([pitches[k] for k in self._carrier_of_wheel]),
            contact_forces=forces,
            contact_angles=angles,
        )

    def render_side_view(
        self, target: NDArray[np.float64], width: int = 480, height: int = 320
    ) -> NDArray[np.uint8]:
        """An RGB image (height, width, 3) of the rover seen from its right side, headless.

        The camera looks along +y from 1.6 m away, slightly from above, so +x
        (the driving direction) runs to the right of the image.
        """
        c = self.client
        eye = [target[0] + 0.2, target[1] - 1.6, target[2] + 0.25]
        view = c.computeViewMatrix(eye, [target[0] + 0.2, target[1], target[2] - 0.1], [0, 0, 1])
        projection = c.computeProjectionMatrixFOV(40.0, width / height, 0.05, 10.0)
        _, _, rgba, _, _ = c.getCameraImage(
            width, height, view, projection, renderer=pybullet.ER_TINY_RENDERER,
            lightDirection=[0.4, 1.0, 1.0], shadow=0,
        )
        return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()

    def close(self) -> None:
        """Disconnect the client."""
        if self.client is not None:
            self.client.disconnect()
            self.client = None  # type: ignore[assignment]
