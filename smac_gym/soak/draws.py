"""What a soak episode drives: rovers, courses, grounds and actions, drawn from its seed.

Everything a careful user might hand the env: every preset course and ground, a
random friction coefficient, random `Soil` parameters inside and at the edges of
the ranges `Soil` accepts, courses from `Terrain.from_profile` with random rigid
parts, random sensor noise, reward weights and rates, and actions that are
random, extreme or invalid; now and then another planet's gravity or any the env accepts.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from smac_gym.rover.ground import GROUND_PRESETS
from smac_gym.rover.reward import MAX_WEIGHT
from smac_gym.rover.sensors import MAX_NOISE_SCALE, MAX_NOISE_STD, NoiseModel
from smac_gym.rover.soil import Soil
from smac_gym.rover.state import GRAVITIES, MAX_GRAVITY
from smac_gym.rover.terrain import FLAT_START_END, PRESETS, Terrain, course_grid

ENV_IDS = ("smac_gym/RockerBogie-v0", "smac_gym/Crab-v0")
MODES = ("uniform", "bang_bang", "sticky", "reverse", "spin")
#: Random soil parameters: log-uniform ranges (the soil presets lie inside them), and the
#: largest value `Soil` accepts, drawn now and then.
SOIL_RANGES = {"n": (0.3, 2.0), "k_c": (1e2, 1e6), "k_phi": (1e4, 1e8), "cohesion": (10.0, 1e5),
               "shear_modulus": (1e-3, 0.1), "elastic_modulus": (1e6, 1e10),
               "damping": (1e2, 1e6)}
SOIL_EDGE = 1e15
#: A random compacted bed's pressure, Pa, and the largest `Soil` accepts.
PRECONSOLIDATION_RANGE, PRECONSOLIDATION_EDGE = (10.0, 1e6), 1e9
#: The name of a random soil.
FUZZED = "fuzzed"
#: Bad actions and the error each must raise.
BAD_ACTIONS: dict[str, tuple[Any, type[Exception]]] = {
    "nan": (np.array([0.5, np.nan, 0.5, 0.5, 0.5, 0.5], np.float32), ValueError),
    "inf": (np.array([0.5, 0.5, np.inf, 0.5, 0.5, 0.5], np.float32), ValueError),
    "minus_inf": (np.full(6, -np.inf, np.float32), ValueError),
    "short": (np.zeros(5, np.float32), ValueError),
    "matrix": (np.zeros((2, 6), np.float32), ValueError),
    "text": (np.array(["a"] * 6), TypeError),
}
#: Finite but out of range: clipped to ±1, not refused.
HUGE_ACTION = np.array([1e30, -1e30, 3.0, -3.0, 1e-30, 0.0])


def draw_env_id(rng: np.random.Generator) -> str:
    return ENV_IDS[int(rng.integers(len(ENV_IDS)))]


def draw_course(rng: np.random.Generator) -> tuple[str, str | Terrain]:
    """(its kind, the course): a preset (``random`` included) or a random profile."""
    if rng.random() < 0.25:
        return "profile", random_profile(rng)
    return "preset", str(rng.choice(list(PRESETS)))


def random_profile(rng: np.random.Generator) -> Terrain:
    """A course from `Terrain.from_profile`: a random walk of heights with steps and dips in
    it, the right side a little off the left, and random stretches rigid (on a soil ground:
    boards and rocks lying in the soil)."""
    x = course_grid()
    end = float(rng.uniform(2.0, 6.0))  # the features end here (the goal line follows)
    features = (x > FLAT_START_END) & (x < end)
    knots = np.arange(FLAT_START_END, end, float(rng.uniform(0.1, 1.0)))
    heights = np.cumsum(rng.normal(0.0, float(rng.uniform(0.005, 0.06)), len(knots)))
    z = np.interp(x, knots, heights - heights[0], left=0.0)
    for _ in range(int(rng.integers(0, 4))):  # steps, up or down
        z[x > rng.uniform(FLAT_START_END, end)] += rng.uniform(-0.1, 0.1)
    if rng.random() < 0.2:  # a deep dip (below the soil bed's range)
        start = rng.uniform(FLAT_START_END, end - 0.5)
        z[(x > start) & (x < start + rng.uniform(0.1, 0.5))] -= rng.uniform(0.2, 0.6)
    z = np.clip(np.where(x < end, z, z[np.searchsorted(x, end) - 1]), -0.45, 0.9)
    right = z + np.where(features, rng.uniform(-0.02, 0.02), 0.0)
    rigid = np.zeros_like(x, dtype=bool)
    for _ in range(int(rng.integers(0, 5))):
        start = rng.uniform(x[0], end)
        rigid[(x >= start) & (x < start + rng.uniform(0.05, 2.0))] = True
    other = rigid if rng.random() < 0.5 else np.roll(rigid, int(rng.integers(-50, 50)))
    return Terrain.from_profile(x, z, right=(x, right), rigid=rigid, right_rigid=other)


def draw_ground(rng: np.random.Generator) -> tuple[str, str | float | Soil]:
    """(its kind, the ground): a preset, a random μ, or random soil parameters."""
    u = rng.random()
    if u < 0.15:
        return "friction", float(rng.uniform(0.1, 1.5))
    if u < 0.4:
        return "random_soil", random_soil(rng)
    # a rigid preset one time in three, whatever the number of soils
    rigid = [name for name, ground in GROUND_PRESETS.items() if ground.soil is None]
    soils = [name for name, ground in GROUND_PRESETS.items() if ground.soil is not None]
    return "preset", str(rng.choice(rigid if rng.random() < 1 / 3 else soils))


def random_soil(rng: np.random.Generator) -> Soil:
    """A `Soil` `Soil` accepts: log-uniform in `SOIL_RANGES`, now and then 0 where 0 is
    allowed or the largest accepted value, φ in (0°, 90°)."""
    values: dict[str, float] = {}
    for name, (low, high) in SOIL_RANGES.items():
        u = rng.random()
        if u < 0.05:
            values[name] = SOIL_EDGE
        elif u < 0.12 and name in ("k_c", "cohesion", "damping"):
            values[name] = 0.0
        else:
            values[name] = float(np.exp(rng.uniform(np.log(low), np.log(high))))
    angle = float(rng.uniform(5.0, 60.0)) if rng.random() < 0.9 else float(
        rng.choice([1e-6, 89.999]))
    u = rng.random()  # a loose soil half the time, else a compacted bed, now and then at 1 GPa
    values["preconsolidation"] = 0.0 if u < 0.5 else (
        PRECONSOLIDATION_EDGE if u < 0.55 else _log_uniform(rng, *PRECONSOLIDATION_RANGE))
    return Soil(FUZZED, friction_angle=angle, **values)


def draw_settings(rng: np.random.Generator) -> tuple[str, dict[str, Any]]:
    """(its kind, keyword arguments of ``gym.make``): the defaults, or now and then random
    sensor noise (a scale and a `NoiseModel`), reward weights and control and physics rates
    within the ranges the env accepts."""
    if rng.random() < 0.7:
        return "default", {}
    settings: dict[str, Any] = {
        "sensor_noise": 0.0 if rng.random() < 0.2 else _log_uniform(rng, 1e-3, MAX_NOISE_SCALE),
        **{name: float(rng.choice([-1.0, 1.0]) * _log_uniform(rng, 1e-3, MAX_WEIGHT))
           for name in ("progress_weight", "slip_weight", "energy_weight", "success_reward",
                        "failure_penalty") if rng.random() < 0.5},
    }
    if rng.random() < 0.3:
        settings["noise_model"] = NoiseModel(**{
            f.name: _log_uniform(rng, 1e-6, 2 * np.pi if f.name.endswith("resolution")
                                 else MAX_NOISE_STD) for f in fields(NoiseModel)})
    if rng.random() < 0.3:  # another planet's, or any gravity the env accepts
        settings["gravity"] = (str(rng.choice(list(GRAVITIES))) if rng.random() < 0.5
                               else _log_uniform(rng, 0.1, MAX_GRAVITY))
    if rng.random() < 0.3:
        control_hz = float(rng.choice([5.0, 10.0, 20.0, 40.0, 60.0]))
        settings |= {"control_hz": control_hz,
                     "sim_hz": control_hz * int(np.ceil(480.0 / control_hz) + rng.integers(3))}
    return "random", settings


def _log_uniform(rng: np.random.Generator, low: float, high: float) -> float:
    return float(np.exp(rng.uniform(np.log(low), np.log(high))))


def draw_mode(rng: np.random.Generator) -> str:
    return MODES[int(rng.integers(len(MODES)))]


def actions(mode: str, rng: np.random.Generator) -> Iterator[NDArray[np.float64]]:
    """An endless supply of actions for ``mode``."""
    sticky = rng.uniform(-1, 1, 6)
    for step in itertools.count():
        if mode == "uniform":
            yield rng.uniform(-1, 1, 6)
        elif mode == "bang_bang":
            yield rng.choice([-1.0, 1.0], 6)
        elif mode == "sticky":
            if step % 10 == 0:
                sticky = rng.uniform(-1, 1, 6)
            yield sticky
        elif mode == "reverse":
            yield np.full(6, -1.0)
        else:  # spin: left forward, right back
            yield np.array([1.0, 1.0, 1.0, -1.0, -1.0, -1.0])
