"""Evaluation library: run policies on courses, summarise the metrics, keep traces for plots.

`run_episode` plays one seeded episode and returns its metrics (see
`smac_gym.metrics`) and, on request, a `Trace` of it for the paper's figures;
`evaluate` runs the seeds of one policy on one course and aggregates them into
a row (means, 95 % confidence intervals, ``None`` where a metric does not
apply); `format_table` prints rows as Markdown.  Every episode depends only on
its (policy, course, seed), so results do not depend on how the work is split
between processes.  The command line is ``baselines/evaluate.py``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from smac_gym import metrics
from smac_gym.geometry import SIDES, WHEEL_ORDER
from smac_gym.learned import ALGOS
from smac_gym.policies import OracleSpeedPolicy, SMACPolicy, UniformSpeedPolicy

POLICIES = {"uniform": UniformSpeedPolicy, "smac": SMACPolicy, "oracle": OracleSpeedPolicy}
#: Learned policies, a model folder written by ``agents/train.py`` (`smac_gym.learned`):
#: ``ppo`` commands speeds itself (in practice corrections to uniform speed),
#: ``smac+ppo`` corrects SMAC's (see `learned_name`).
LEARNED: tuple[str, ...] = (*ALGOS, *(f"smac+{algo}" for algo in ALGOS))
#: Rover names of the evaluation and their environment ids.
ROVERS = {"rocker_bogie": "smac_gym/RockerBogie-v0", "crab": "smac_gym/Crab-v0"}
#: The paper's suite: its indoor obstacles at high friction, and the sand pool.
PAPER_SUITE: tuple[tuple[str, str], ...] = (
    ("step", "high"), ("hill", "high"), ("smooth_step", "high"),
    ("step", "sand"), ("hill", "sand"), ("rocks", "sand"),
)
#: Per-episode metrics, in table order.
METRICS = ("success_rate", "slip_per_meter", "energy_per_meter", "time_to_goal", "mean_reward",
           "peak_wheel_torque", "peak_normal_force", "terrain_rmse_cm", "localization_rmse_cm")
#: Belief snapshots kept per traced episode.
BELIEF_SNAPSHOTS = 6


@dataclass
class Trace:
    """One episode, step by step, for plots (left side; SI units).

    ``true_centres`` (n, 3, 2): x, z of the left front, middle and rear wheel
    centres; ``estimated_centres`` the same from SMAC's estimate (NaN for other
    policies); ``commands`` and ``ideal`` (n, 3): the wheel speeds commanded and
    the oracle's at the same state, rad/s; ``beliefs``: (time, grid, belief,
    true middle x) snapshots; ``profile`` and ``true_path``: SMAC's final
    profile and the true wheel-centre path, (x, z).
    """

    policy: str
    terrain: str
    friction: str
    dt: float
    true_centres: list[NDArray] = field(default_factory=list)
    estimated_centres: list[NDArray] = field(default_factory=list)
    commands: list[NDArray] = field(default_factory=list)
    ideal: list[NDArray] = field(default_factory=list)
    beliefs: list[tuple[float, NDArray, NDArray, float]] = field(default_factory=list)
    profile: tuple[NDArray, NDArray] | None = None
    true_path: tuple[NDArray, NDArray] | None = None


_LEFT = [WHEEL_ORDER.index(f"{p}_left") for p in ("front", "middle", "rear")]


def _record(trace: Trace, policy: Any, oracle: OracleSpeedPolicy, observation: NDArray,
            info: dict[str, Any], step: int, action: NDArray) -> None:
    rover = oracle.rover
    trace.true_centres.append(info["wheel_centres"][_LEFT][:, [0, 2]].copy())
    trace.commands.append(action[:3] * rover.max_wheel_speed)
    trace.ideal.append(oracle.predict(observation)[0][:3] * rover.max_wheel_speed)
    estimate = np.full((3, 2), np.nan)
    if isinstance(policy, SMACPolicy):
        estimator = policy.estimator
        x = estimator.position("left")
        z = estimator.profiles["left"].height(x)
        (fx, fz), (bx, bz) = estimator.offsets["left"]
        estimate = np.array([[x + fx, z + fz], [x, z], [x + bx, z + bz]])
        if step % 25 == 0 and len(trace.beliefs) < BELIEF_SNAPSHOTS:
            grid, belief = policy.belief("left")
            trace.beliefs.append((step * rover.dt, grid, belief, float(info["wheel_centres"][
                _LEFT[1], 0])))
    trace.estimated_centres.append(estimate)


def run_episode(
    env: gym.Env, policy: Any, seed: int, trace: Trace | None = None
) -> dict[str, float]:
    """One episode; returns its metrics (NaN where one does not apply) and fills ``trace``."""
    rover = env.unwrapped
    observation, info = env.reset(seed=seed)
    fronts = [info["wheel_centres"][WHEEL_ORDER.index(f"front_{s}"), 0] for s in SIDES]
    middles = [WHEEL_ORDER.index(f"middle_{s}") for s in SIDES]
    estimating = isinstance(policy, SMACPolicy)
    oracle = OracleSpeedPolicy(env) if trace is not None else None
    infos, location_errors, total = [], [], 0.0
    while True:
        action, _ = policy.predict(observation, deterministic=True)
        if estimating:  # the estimate from this observation vs the truth when it was taken
            location_errors += [policy.position_estimate(s) - info["wheel_centres"][k, 0]
                                for s, k in zip(SIDES, middles, strict=True)]
        if trace is not None and oracle is not None:
            _record(trace, policy, oracle, observation, info, len(infos), np.asarray(action))
        observation, reward, terminated, truncated, info = env.step(action)
        infos.append(info)
        total += reward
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
        "terrain_rmse_cm": nan,
        "localization_rmse_cm": nan,
    }
    if estimating:
        radius = rover.geometry.wheel_radius
        paths = [rover.terrain.wheel_centre_path(radius, s) for s in SIDES]
        result["terrain_rmse_cm"] = 100 * metrics.profile_rmse(
            [policy.estimated_profile(s) for s in SIDES], paths, fronts)
        result["localization_rmse_cm"] = 100 * metrics.rmse(location_errors)
        if trace is not None:
            trace.profile = policy.estimated_profile("left")
            trace.true_path = paths[0]
    return result


def _mean(values: list[float]) -> float | None:
    finite = [v for v in values if not math.isnan(v)]
    return float(np.mean(finite)) if finite else None


def _ci(values: list[float]) -> float | None:
    finite = [v for v in values if not math.isnan(v)]
    return metrics.ci95(finite) if finite else None


def learned_name(config: dict[str, Any]) -> str:
    """The `LEARNED` name of a model from its saved config: ``smac+<algo>`` for a
    residual on SMAC's speeds, else ``<algo>``."""
    base = (config.get("residual") or {}).get("base")
    return f"smac+{config['algo']}" if base == "smac" else config["algo"]


def make_policy(name: str, env: gym.Env, model: str | Path | None = None) -> Any:
    """The policy called ``name`` (`POLICIES` or `LEARNED`) for ``env``.

    A learned policy loads the model folder ``model``; its config.yml must name
    the policy's algorithm, and a residual on SMAC exactly for ``smac+…`` names.
    """
    if name in POLICIES:
        return POLICIES[name](env)
    if name not in LEARNED:
        raise ValueError(f"unknown policy {name!r}; valid: {', '.join([*POLICIES, *LEARNED])}")
    if model is None:
        raise ValueError(f"policy {name!r} needs a model folder (agents/train.py writes one)")
    from smac_gym.learned import LearnedPolicy, load_config

    held = learned_name(load_config(model))
    if held != name:
        raise ValueError(f"{model} holds a {held} model, not {name}")
    return LearnedPolicy.load(env, model)


def evaluate(
    policy_name: str, terrain: str, friction: str, episodes: int, seed: int = 0,
    trace: bool = False, rover: str = "rocker_bogie", model: str | Path | None = None,
) -> tuple[dict[str, Any], Trace | None]:
    """One policy on one course, with one rover, over seeds ``seed … seed + episodes − 1``.

    ``model``: the model folder of a learned policy (see `make_policy`).
    Returns the summary row (each metric's mean over the episodes where it
    applies, and its 95 % CI as ``<metric>_ci95``; ``None`` where it never
    applies; ``per_episode``: each episode's ``seed`` and metrics) and, with
    ``trace``, the trace of the first episode.
    """
    env = gym.make(ROVERS[rover], terrain=terrain, friction=friction)
    policy = make_policy(policy_name, env, model)
    recorded = Trace(policy_name, terrain, friction, env.unwrapped.dt) if trace else None
    results = [run_episode(env, policy, seed + k, recorded if k == 0 else None)
               for k in range(episodes)]
    env.close()
    row: dict[str, Any] = {"rover": rover, "policy": policy_name, "terrain": terrain,
                           "friction": friction, "episodes": episodes}
    for key in METRICS:
        values = [r[key] for r in results]
        row[key] = _mean(values)
        row[f"{key}_ci95"] = _ci(values)
    row["per_episode"] = [{"seed": seed + k, **r} for k, r in enumerate(results)]
    return row, recorded


def format_table(rows: list[dict[str, Any]]) -> str:
    """The rows as a Markdown table, mean ± 95 % CI ("—" where a metric does not apply)."""
    columns = [("slip_per_meter", "slip per m", 3), ("energy_per_meter", "energy per m (J)", 1),
               ("time_to_goal", "time to goal (s)", 1), ("mean_reward", "return", 1),
               ("terrain_rmse_cm", "terrain RMSE (cm)", 2),
               ("localization_rmse_cm", "localization RMSE (cm)", 2)]
    rovers = len({row["rover"] for row in rows}) > 1
    header = ("| rover " if rovers else "") + "| policy | terrain | friction | success | " + \
        " | ".join(c[1] for c in columns)
    lines = [header + " |", "|---" * (4 + rovers + len(columns)) + "|"]
    for row in rows:
        cells = []
        for key, _, digits in columns:
            mean, ci = row[key], row[f"{key}_ci95"]
            cells.append("—" if mean is None else f"{mean:.{digits}f} ± {ci:.{digits}f}")
        lines.append((f"| {row['rover']} " if rovers else "") +
                     f"| {row['policy']} | {row['terrain']} | {row['friction']} | "
                     f"{row['success_rate']:.0%} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
