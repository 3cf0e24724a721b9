"""One evaluation episode: its metrics, and on request a trace of it for the figures.

`run_episode` plays one seeded episode with any `smac_gym.policies.Policy` and
returns its metrics (`smac_gym.evaluation.metrics`).  A policy that offers
``estimates()`` (`smac_gym.policies.base.Estimating`) is scored on them too: the
terrain profile's and the localization's errors where it estimates the profile
and its wheel centres (SMAC), the contact-angle error where it estimates contact
angles.  An `OracleSpeedPolicy` rides along, reading the simulator's truth at each
of the policy's states without acting (the speeds the terrain asks for there: the
deceleration share, the traces' ideal speeds).  Every episode depends only on its
(policy, course, seed).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from smac_gym.evaluation import metrics
from smac_gym.policies.base import Estimates, Estimating, Policy, rover_env
from smac_gym.policies.classical import OracleSpeedPolicy
from smac_gym.rover.geometry import SIDES, WHEEL_ORDER, side_wheels

#: Belief snapshots kept per traced episode.
BELIEF_SNAPSHOTS = 6


@dataclass
class Trace:
    """One episode, step by step, for plots (left side; SI units).

    ``true_centres`` (n, 3, 2): x, z of the left front, middle and rear wheel
    centres; ``estimated_centres`` the same from SMAC's estimate (NaN for other
    policies); ``commands`` and ``ideal`` (n, 3): the wheel speeds commanded and
    the oracle's at the same state, rad/s; ``sinkage`` (n, 3): the three wheels'
    sinkage, m (zeros on rigid ground); ``beliefs``: (time, grid, belief, true
    middle x) snapshots; ``profile`` and ``true_path``: SMAC's final profile and
    the true wheel-centre path over the undisturbed ground, (x, z).
    """

    policy: str
    terrain: str
    friction: str
    dt: float
    true_centres: list[NDArray] = field(default_factory=list)
    estimated_centres: list[NDArray] = field(default_factory=list)
    commands: list[NDArray] = field(default_factory=list)
    ideal: list[NDArray] = field(default_factory=list)
    sinkage: list[NDArray] = field(default_factory=list)
    beliefs: list[tuple[float, NDArray, NDArray, float]] = field(default_factory=list)
    profile: tuple[NDArray, NDArray] | None = None
    true_path: tuple[NDArray, NDArray] | None = None


_LEFT = side_wheels("left")
#: The middle and rear wheels of both sides (`WHEEL_ORDER` indices): the wheels that must slow
#: down while a front wheel climbs.
_TRAILING = [WHEEL_ORDER.index(f"{position}_{side}") for position in ("middle", "rear")
             for side in SIDES]


def _record(trace: Trace, estimates: Estimates | None, rover: Any, ideal: NDArray,
            info: dict[str, Any], step: int, action: NDArray) -> None:
    trace.true_centres.append(info["wheel_centres"][_LEFT][:, [0, 2]].copy())
    trace.commands.append(action[:3] * rover.max_wheel_speed)
    trace.ideal.append(ideal[:3] * rover.max_wheel_speed)
    trace.sinkage.append(np.asarray(info["sinkage"], dtype=np.float64)[_LEFT].copy())
    estimate = np.full((3, 2), np.nan)
    if estimates is not None and estimates.wheel_centres is not None:
        estimate = estimates.wheel_centres[_LEFT]
    if (estimates is not None and estimates.beliefs is not None and step % 25 == 0
            and len(trace.beliefs) < BELIEF_SNAPSHOTS):
        grid, belief = estimates.beliefs["left"]
        trace.beliefs.append((step * rover.dt, grid, belief,
                              float(info["wheel_centres"][_LEFT[1], 0])))
    trace.estimated_centres.append(estimate)


def run_episode(
    env: gym.Env, policy: Policy, seed: int, trace: Trace | None = None
) -> dict[str, float]:
    """One episode from ``env.reset(seed=seed)``; returns its metrics (NaN where one does
    not apply) and fills ``trace``.  The policy is told the episode's start."""
    rover = rover_env(env)
    observation, info = env.reset(seed=seed)
    fronts = [info["wheel_centres"][WHEEL_ORDER.index(f"front_{s}"), 0] for s in SIDES]
    middles = [WHEEL_ORDER.index(f"middle_{s}") for s in SIDES]
    oracle = OracleSpeedPolicy(env)  # the speeds the terrain asks for, at every state
    infos: list[dict[str, Any]] = []
    commands: list[NDArray[np.float64]] = []
    ideals: list[NDArray[np.float64]] = []
    location_errors: list[float] = []
    angle_errors: list[NDArray[np.float64]] = []
    total = 0.0
    source = policy if isinstance(policy, Estimating) else None
    estimates: Estimates | None = None
    while True:
        action, _ = policy.predict(observation, episode_start=not infos, deterministic=True)
        # the estimates from this observation vs the truth when it was taken
        estimates = source.estimates() if source is not None else None
        if estimates is not None and estimates.wheel_centres is not None:
            location_errors += [estimates.wheel_centres[k, 0] - info["wheel_centres"][k, 0]
                                for k in middles]
        if estimates is not None and estimates.contact_angles is not None:
            angle_errors.append(estimates.contact_angles - info["contact_angle"])
        ideal = oracle.predict(observation, episode_start=not infos)[0]
        commands.append(np.asarray(action, dtype=np.float64))
        ideals.append(np.asarray(ideal, dtype=np.float64))
        if trace is not None:
            _record(trace, estimates, rover, ideal, info, len(infos), np.asarray(action))
        observation, reward, terminated, truncated, info = env.step(action)
        infos.append(info)
        total += float(reward)
        if terminated or truncated:
            break
    nan = float("nan")
    result = {
        "success_rate": float(info["is_success"]),
        "slip_per_meter": metrics.slip_per_meter(infos, rover.dt),
        "energy_per_meter": metrics.energy_per_meter(infos),
        "time_to_goal": metrics.time_to_goal(infos, rover.dt),
        "mean_reward": total,
        "peak_wheel_torque": metrics.peak_wheel_torque(infos),
        "peak_normal_force": metrics.peak_normal_force(infos),
        "cost_of_transport": metrics.cost_of_transport(infos, rover.geometry.mass,
                                                       rover.gravity),
        "deceleration_share": metrics.deceleration_share(
            np.array(commands), np.array(ideals), rover.target_speed
            / rover.geometry.wheel_radius / rover.max_wheel_speed, _TRAILING),
        "peak_sinkage_mm": nan,
        "mean_sinkage_mm": nan,
        "dug_in_share": nan,
        "terrain_rmse_cm": nan,
        "rut_rmse_cm": nan,
        "localization_rmse_cm": nan,
        "contact_angle_rmse_deg": nan,
    }
    if rover.ground.soil is not None:
        result["peak_sinkage_mm"] = 1000 * metrics.peak_sinkage(infos)
        result["mean_sinkage_mm"] = 1000 * metrics.mean_sinkage(infos)
        result["dug_in_share"] = metrics.dig_in_share(infos)
    if angle_errors:
        result["contact_angle_rmse_deg"] = float(np.degrees(metrics.rmse(
            metrics.finite(np.concatenate(angle_errors)))))
    if location_errors:
        result["localization_rmse_cm"] = 100 * metrics.rmse(location_errors)
    if estimates is not None and estimates.profiles is not None:
        radius = rover.geometry.wheel_radius
        paths = [rover.terrain.wheel_centre_path(radius, s) for s in SIDES]
        result["terrain_rmse_cm"] = 100 * metrics.profile_rmse(
            [estimates.profiles[s] for s in SIDES], paths, fronts)
        if rover.ground.soil is not None:  # the path the front wheels made: their rut
            ruts = [metrics.travelled_path(np.array([i["wheel_centres"][k] for i in infos]))
                    for k in (WHEEL_ORDER.index(f"front_{s}") for s in SIDES)]
            result["rut_rmse_cm"] = 100 * metrics.profile_rmse(
                [estimates.profiles[s] for s in SIDES], ruts, fronts)
        if trace is not None:
            trace.profile = estimates.profiles["left"]
            trace.true_path = paths[0]
    return result


