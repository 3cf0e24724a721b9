"""A single-wheel test rig in PyBullet: one wheel under a fixed load, at a fixed slip, on soil.

Like a terramechanics lab's single-wheel testbed (Ding et al. 2011's): a
carriage moves the wheel along the soil bin at a set forward speed v while a
motor turns it at a set speed ω, so the slip s = 1 − v/(r·ω) is imposed; the
carriage leaves the wheel free to move vertically under a dead load.  The
carriage's motor force is the drawbar pull (the soil pushes the wheel forward by
it), the wheel motor's torque the driving torque, and the wheel's sinkage comes
from the soil model's contact.  The soil forces go through the simulator's own
path (`smac_gym.rover.soil_coupling.apply_soil_forces` and `smac_gym.rover.soil_track`),
so the rig checks the model *and* its coupling to PyBullet.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from smac_gym.rover.console import quiet
from smac_gym.rover.sim import SIM_HZ
from smac_gym.rover.soil import Soil, wheel_soil_forces
from smac_gym.rover.soil_coupling import apply_soil_forces
from smac_gym.rover.soil_track import SoilTracks
from smac_gym.rover.state import GRAVITY
from smac_gym.rover.terrain import Terrain

with quiet(2):
    import pybullet
    from pybullet_utils.bullet_client import BulletClient

#: Mass of the wheel itself, kg (the rest of the load is the carriage's).
WHEEL_MASS = 1.0
#: Rim speed r·ω of the driven wheel, m/s.
RIM_SPEED = 0.2
#: The wheel settles under its load for this long before driving, s.
SETTLE_TIME = 1.0
#: Then drives for this long, s; the figures are means over the last half.
DRIVE_TIME = 3.0


@dataclass(frozen=True)
class RigResult:
    """Steady-state figures of one run (means over the second half of the drive)."""

    slip: float
    """Imposed slip ratio s = 1 − v/(r·ω)."""
    drawbar_pull: float
    """N, the carriage force that holds the wheel at its speed."""
    sinkage: float
    """m, below the undisturbed soil surface."""
    driving_torque: float
    """N·m, the wheel motor's torque."""
    model_drawbar_pull: float
    """N, the soil model's own figure at the rig's sinkage and slip."""
    model_torque: float
    """N·m, likewise."""


def run_rig(soil: Soil, radius: float, width: float, load: float, slip: float,
            sim_hz: float = SIM_HZ) -> RigResult:
    """Drive one wheel at ``slip`` under ``load`` N over flat ``soil``; the steady figures.

    Args:
        soil: the soil.
        radius, width: the wheel's, m.
        load: vertical load on the wheel, N (wheel and carriage weight).
        slip: slip ratio in [0, 1).
        sim_hz: physics rate, Hz (the environment's default).

    Raises:
        ValueError: a load below the wheel's own weight, or a slip outside [0, 1).
    """
    if not WHEEL_MASS * GRAVITY < load < 1e5:
        raise ValueError(f"load must exceed the wheel's own weight ({WHEEL_MASS * GRAVITY:.1f} "
                         f"N), got {load}")
    if not 0.0 <= slip < 1.0:
        raise ValueError(f"slip must lie in [0, 1), got {slip}")
    dt = 1.0 / sim_hz
    with quiet(1):
        client = BulletClient(pybullet.DIRECT)
    try:
        client.setGravity(0.0, 0.0, -GRAVITY)
        client.setPhysicsEngineParameter(fixedTimeStep=dt)
        inertia = 0.5 * WHEEL_MASS * radius * radius
        # fixed base → x carriage (prismatic x) → z carriage (prismatic z) → wheel (about y)
        body = client.createMultiBody(
            baseMass=0.0, basePosition=[0.0, 0.0, radius],
            linkMasses=[1.0, load / GRAVITY - WHEEL_MASS, WHEEL_MASS],
            linkCollisionShapeIndices=[-1, -1, -1], linkVisualShapeIndices=[-1, -1, -1],
            linkPositions=[[0, 0, 0]] * 3, linkOrientations=[[0, 0, 0, 1]] * 3,
            linkInertialFramePositions=[[0, 0, 0]] * 3,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * 3,
            linkParentIndices=[0, 1, 2],
            linkJointTypes=[pybullet.JOINT_PRISMATIC, pybullet.JOINT_PRISMATIC,
                            pybullet.JOINT_REVOLUTE],
            linkJointAxis=[[1, 0, 0], [0, 0, 1], [0, 1, 0]],
        )
        client.changeDynamics(body, 2, localInertiaDiagonal=[inertia, 2 * inertia, inertia])
        for joint in range(3):
            client.changeDynamics(body, joint, linearDamping=0.0, angularDamping=0.0,
                                  jointDamping=0.0)
        client.setJointMotorControl2(body, 1, pybullet.VELOCITY_CONTROL, force=0.0)
        track = SoilTracks(Terrain.preset("flat"), soil, radius, width, [0], dt)
        omega = RIM_SPEED / radius

        def drive(seconds: float, v: float, w: float) -> list[tuple[float, float, float]]:
            client.setJointMotorControl2(body, 0, pybullet.VELOCITY_CONTROL, targetVelocity=v,
                                         force=1e4)
            client.setJointMotorControl2(body, 2, pybullet.VELOCITY_CONTROL, targetVelocity=w,
                                         force=1e4)
            samples = []
            link_states, apply_force = client.getLinkStates, client.applyExternalForce
            for _ in range(int(round(seconds / dt))):
                contact = apply_soil_forces(link_states, apply_force, body, [2], track)
                client.stepSimulation()
                (_, _, _, pull), (_, _, _, torque) = client.getJointStates(body, [0, 2])
                samples.append((-pull, float(contact.sinkage[0]), torque))
            return samples

        drive(SETTLE_TIME, 0.0, 0.0)
        samples = np.array(drive(DRIVE_TIME, RIM_SPEED * (1.0 - slip), omega))
        pull, sinkage, torque = samples[len(samples) // 2:].mean(axis=0)
    finally:
        client.disconnect()
    model = wheel_soil_forces(soil, radius, width, sinkage, slip)
    return RigResult(float(slip), float(pull), float(sinkage), float(torque),
                     float(model.drawbar_pull), float(model.resistive_torque))
