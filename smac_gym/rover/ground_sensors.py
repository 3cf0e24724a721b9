"""Optional sensors of the ground under the rover: a ground-speed sensor and sinkage sensors.

The paper's outlook (Strupler et al. 2012, section VII) names them: a ground-tracking
sensor near the wheels (an optical mouse sensor) would make slip observable, and a
sinkage sensor would let the profile follow the surface.  Both are off by default
(``gym.make(..., extra_sensors=("ground_speed", "sinkage"))`` turns them on), so the
``v0`` observation is unchanged without them; their noise is drawn from a stream of
their own, jumped ahead of the environment's ``np_random`` at each reset (which leaves
``np_random`` as it is), so turning them on leaves every other reading of a seeded
episode as it was.

**ground_speed**: a downward optical-flow sensor (an ADNS-3080-class mouse chip behind
a lens) on the body's underside, at the body origin's x and `MOUNT_Y` left of the
centreline, so that it looks at the left track's ground between the front and middle
wheels.  It is on the body because the body is the link SMAC's motion model needs (the
middle wheels hang from it by the suspension's kinematics), and off the centreline
because the course's two sides differ there.  It reads the velocity of its mount point
over the ground in the body's x (forward) and y (left), m/s, as the sensor does:

- its counts are the mount point's displacement parallel to the body's underside,
  scaled by h₀/h (a lens images ground motion at 1/h; the scale is calibrated at the
  height h₀ of the settled start, so a body pitched over a brick or sunk into sand
  reads wrong by −Δh/h), times a per-episode calibration error (σ `flow_scale_std`);
- quantized to `flow_resolution` per count (the datasheet's 400 counts per inch at
  1.1 counts per pixel, 30 pixels over an 11.6° field of view at 10 cm: 0.6 mm) and
  accumulated between reads, as the chip's delta registers do, so the quantization
  does not add up over distance;
- with white noise (σ `flow_white_std`, m/s; no measured figure was found: an
  assumption, stated as one);
- and dropouts: a frame the chip cannot track reads zero motion and loses that
  motion, with probability `flow_dropout_rigid` on rigid ground (textured boards,
  bricks, stones) and `flow_dropout_soil` on sand (low texture: the chips' surface
  quality falls there), and always when the ground is outside the lens's depth of
  field (h outside h₀·(1 ± `focus_range`)).  No measured dropout rate on sand was
  found either; both are assumptions.  ``ground_speed_quality`` reads 1 for a tracked
  frame and 0 for a dropout (the chip's surface-quality register, thresholded).

**sinkage**: per wheel, the depth of the wheel's lowest point below the undisturbed
surface (m; 0 on rigid ground), as a wheel-mounted range sensor or a camera on the
wheel–soil boundary would read it, with white noise of σ `sinkage_std` plus
`sinkage_relative_std` of the depth (vision-based measurements report about 10 %
relative error on sinkage above 5 mm).

``sensor_noise`` (the env's ``scale``) multiplies every σ and both dropout rates;
``scale = 0`` gives noise-free readings (the mount point's velocity as its lens
sees it, h₀/h included, which is the sensor's principle rather than its noise; the
true sinkage; no dropouts).  The sources and what they do and do not give are in
docs/environment.md ("Optional sensors").
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import NDArray

from smac_gym.rover.checks import real
from smac_gym.rover.sensors import MAX_NOISE_STD
from smac_gym.rover.state import RoverState, SoilReadings
from smac_gym.rover.terrain import Terrain

#: The optional sensors, and the observation entries each adds (name: size), in order.
EXTRA_SENSORS: dict[str, dict[str, int]] = {
    "ground_speed": {"ground_speed": 2, "ground_speed_quality": 1},
    "sinkage": {"sinkage": 6},
}
#: Where the ground-speed sensor sits: left of the body's centreline, m (body frame, at
#: the body origin's x and z).
MOUNT_Y = 0.05


@dataclass(frozen=True)
class GroundSensorNoise:
    """The optional sensors' noise at ``scale = 1`` (m, m/s, or fractions)."""

    flow_scale_std: float = 0.01
    """Per-episode calibration error of the ground-speed scale, a fraction."""
    flow_white_std: float = 0.002
    """White noise of a ground-speed reading, m/s (an assumption)."""
    flow_resolution: float = 0.6e-3
    """Ground distance per count at the calibration height, m."""
    flow_dropout_rigid: float = 0.01
    """Probability that a control period's frames are not tracked, on rigid ground."""
    flow_dropout_soil: float = 0.1
    """The same on soil (low texture)."""
    focus_range: float = 0.5
    """The lens's depth of field as a fraction of the calibration height."""
    sinkage_std: float = 1e-3
    """White noise of a sinkage reading, m."""
    sinkage_relative_std: float = 0.1
    """White noise of a sinkage reading as a fraction of the depth."""

    def __post_init__(self) -> None:
        for f in fields(self):
            high = 1.0 if f.name.startswith("flow_dropout") else MAX_NOISE_STD
            object.__setattr__(self, f.name, real(
                f"GroundSensorNoise.{f.name}", getattr(self, f.name), 0.0, high,
                low_open=f.name in ("flow_resolution", "focus_range")))


def check_extra_sensors(names: Sequence[str]) -> tuple[str, ...]:
    """``names`` as a tuple in `EXTRA_SENSORS` order, each once; an unknown one raises."""
    if isinstance(names, str):
        names = (names,)
    unknown = [name for name in names if name not in EXTRA_SENSORS]
    if unknown:
        raise ValueError(f"unknown extra sensors {unknown}; valid: {', '.join(EXTRA_SENSORS)}")
    return tuple(name for name in EXTRA_SENSORS if name in names)


class GroundSensors:
    """The optional ground sensors of one env: readings from the state and the course.

    Args:
        names: which sensors (`EXTRA_SENSORS` keys).
        dt: control period, s.
        scale: the env's ``sensor_noise``; 0 = exact readings.
        noise: the noise at scale 1.
    """

    def __init__(self, names: Sequence[str], dt: float, scale: float = 1.0,
                 noise: GroundSensorNoise | None = None) -> None:
        self.names = check_extra_sensors(names)
        self.dt = dt
        self.scale = float(scale)
        self.noise = noise or GroundSensorNoise()
        self._height0 = 1.0
        self._gain = 1.0
        self._travelled = np.zeros(2)
        self._counts = np.zeros(2)

    def reset(self, state: RoverState, terrain: Terrain, on_soil: bool, soil: SoilReadings,
              rng: np.random.Generator) -> dict[str, NDArray]:
        """Calibrate at the settled start and draw this episode's scale error; first readings."""
        if "ground_speed" in self.names:
            self._height0 = self._height(state, terrain, state.base_position + self._lever(state))
            self._gain = 1.0 + self.scale * self.noise.flow_scale_std * rng.standard_normal()
            self._travelled[:] = 0.0
            self._counts[:] = 0.0
        return self.read(state, terrain, on_soil, soil, rng, first=True)

    @staticmethod
    def _lever(state: RoverState) -> NDArray[np.float64]:
        """The sensor's position relative to the body origin, world frame, m."""
        return state.rotation[:, 1] * MOUNT_Y

    @staticmethod
    def _height(state: RoverState, terrain: Terrain, mount: NDArray[np.float64]) -> float:
        """The distance from the sensor at ``mount`` to the ground along the body's down
        axis, m."""
        ground = float(terrain.height(mount[0], "left"))
        return (mount[2] - ground) / max(state.rotation[2, 2], 1e-6)

    def read(self, state: RoverState, terrain: Terrain, on_soil: bool, soil: SoilReadings,
             rng: np.random.Generator, first: bool = False) -> dict[str, NDArray]:
        """The readings at the end of a control period, by observation name (SI units)."""
        readings: dict[str, NDArray] = {}
        if "ground_speed" in self.names:
            readings.update(self._ground_speed(state, terrain, on_soil, rng, first))
        if "sinkage" in self.names:
            depth = soil.sinkage
            sigma = self.scale * (self.noise.sinkage_std + self.noise.sinkage_relative_std
                                  * np.abs(depth))
            readings["sinkage"] = depth + sigma * rng.standard_normal(len(depth))
        return readings

    def _ground_speed(self, state: RoverState, terrain: Terrain, on_soil: bool,
                      rng: np.random.Generator, first: bool) -> dict[str, NDArray]:
        lever = self._lever(state)
        velocity = state.base_linear_velocity + np.cross(state.base_angular_velocity, lever)
        planar = (state.rotation.T @ velocity)[:2]  # parallel to the underside: body x, y
        n = self.noise
        mount = state.base_position + lever
        height = self._height(state, terrain, mount)
        if self.scale == 0.0:  # no noise; the lens's optics are the sensor's principle
            return {"ground_speed": planar * self._height0 / height,
                    "ground_speed_quality": np.ones(1)}
        white = rng.standard_normal(2) * self.scale * n.flow_white_std
        rigid = not on_soil or bool(np.interp(mount[0], terrain.x, terrain.rigid_left) > 0.5)
        dropout = min(1.0, self.scale * (n.flow_dropout_rigid if rigid else n.flow_dropout_soil))
        lost = rng.uniform() < dropout or not (
            abs(height - self._height0) <= n.focus_range * self._height0)
        if first or lost:  # no motion counted: the frame's displacement is lost
            return {"ground_speed": np.zeros(2), "ground_speed_quality": np.zeros(1)
                    if lost else np.ones(1)}
        self._travelled += planar * self.dt * self._gain * self._height0 / height
        counts = np.rint(self._travelled / n.flow_resolution)
        speed = (counts - self._counts) * n.flow_resolution / self.dt + white
        self._counts = counts
        return {"ground_speed": speed, "ground_speed_quality": np.ones(1)}


def observation_sizes(names: Sequence[str]) -> dict[str, int]:
    """The observation entries the sensors ``names`` add, name: size, in order."""
    sizes: dict[str, int] = {}
    for name in check_extra_sensors(names):
        sizes.update(EXTRA_SENSORS[name])
    return sizes


__all__ = ["EXTRA_SENSORS", "MOUNT_Y", "GroundSensorNoise", "GroundSensors",
           "check_extra_sensors", "observation_sizes"]
