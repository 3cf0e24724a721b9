"""Evaluation of a policy on a course over seeds: summary rows and their Markdown table.

`evaluate` runs the seeds of one policy on one course with one rover and
aggregates them into a row (means, 95 % confidence intervals, ``None`` where a
metric does not apply); `format_table` prints rows as Markdown.  Results do
not depend on how the work is split between processes.  The command line is
``baselines/evaluate.py``.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from smac_gym.evaluation import metrics
from smac_gym.evaluation.episode import Trace, run_episode
from smac_gym.policies.registry import make_policy, policy_sensors
from smac_gym.rover.ground import GROUND_PRESETS, Ground

#: Rover names of the evaluation and their environment ids.
ROVERS = {"rocker_bogie": "smac_gym/RockerBogie-v0", "crab": "smac_gym/Crab-v0"}
#: The paper's indoor obstacles, at high friction.
INDOOR_SUITE: tuple[tuple[str, str], ...] = (
    ("step", "high"), ("hill", "high"), ("smooth_step", "high"))
#: The indoor obstacles, and on dry sand the stand-ins for the sand pool used before it was
#: built (an 8 cm rigid ledge, a hill of sand, rigid rocks): ``--courses paper``.
PAPER_SUITE: tuple[tuple[str, str], ...] = (
    *INDOOR_SUITE, ("step", "sand"), ("hill", "sand"), ("rocks", "sand"),
)
#: The paper's sand pool on the soil model: its brick step, wooden hill and stones (rigid,
#: lying on the sand) on the sand smoothed and on the slack sand.
POOL_SUITE: tuple[tuple[str, str], ...] = tuple(
    (terrain, sand) for sand in ("sand_smoothed", "sand_slack")
    for terrain in ("brick_step", "wooden_hill", "stones"))
#: The paper's experiments, the evaluation's default: its indoor obstacles and its sand pool.
DEFAULT_SUITE: tuple[tuple[str, str], ...] = (*INDOOR_SUITE, *POOL_SUITE)
#: Per-episode metrics, in table order.
METRICS = ("success_rate", "slip_per_meter", "energy_per_meter", "time_to_goal", "mean_reward",
           "peak_wheel_torque", "peak_normal_force", "cost_of_transport",
           "deceleration_share", "peak_sinkage_mm", "mean_sinkage_mm", "dug_in_share",
           "terrain_rmse_cm", "rut_rmse_cm", "localization_rmse_cm", "contact_angle_rmse_deg")
#: An episode's expected cost on soil, in rigid-ground episodes (the soil model runs at
#: every physics step, and soil episodes are longer): for ordering work and for ETAs.
SOIL_COST = 3.0
#: Metrics a table shows a column for only if some row has them: one estimator's, the soil's,
#: and those that runs before them (an ``episodes.csv`` without their column) do not have.
OPTIONAL_METRICS = ("contact_angle_rmse_deg", "cost_of_transport", "deceleration_share",
                    "peak_sinkage_mm", "mean_sinkage_mm", "dug_in_share", "rut_rmse_cm")


def ground_spec(friction: str) -> str | float:
    """A ground named on a command line as ``gym.make`` takes it: a `GROUND_PRESETS` name as
    it is, a number (``"0.5"``) as the friction coefficient μ.

    Raises:
        ValueError: neither (listing the valid names).
    """
    if friction in GROUND_PRESETS:
        return friction
    try:
        mu = float(friction)
    except ValueError:
        raise ValueError(f"unknown friction {friction!r}; valid: {', '.join(GROUND_PRESETS)} "
                         "or a friction coefficient μ") from None
    return Ground.make(mu).friction


def episode_cost(friction: str) -> float:
    """An episode's expected cost on the ground ``friction`` (a `GROUND_PRESETS` name or a μ),
    in rigid-ground episodes."""
    return SOIL_COST if Ground.make(ground_spec(friction)).soil is not None else 1.0


def _mean(values: list[float]) -> float | None:
    finite = [v for v in values if not math.isnan(v)]
    return float(np.mean(finite)) if finite else None


def _ci(values: list[float]) -> float | None:
    finite = [v for v in values if not math.isnan(v)]
    return metrics.ci95(finite) if finite else None


def run_seeds(
    policy_name: str, terrain: str, friction: str, seeds: Sequence[int], trace: bool = False,
    rover: str = "rocker_bogie", model: str | Path | None = None, gravity: str | float = "earth",
    sensor_noise: float = 1.0,
) -> tuple[list[dict[str, Any]], Trace | None]:
    """Episodes of one policy on one course with one rover, one per seed, in one env
    (``gravity`` and ``sensor_noise`` as ``gym.make`` takes them; a seed's ground is the
    same at every noise).

    Returns each episode's ``seed`` and metrics, in the order of ``seeds``, and with
    ``trace`` the trace of the first.  An episode depends only on its (policy,
    course, seed), so the seeds of a course may be split between calls (processes,
    machines) and `summarize`'d together.
    """
    env = gym.make(ROVERS[rover], terrain=terrain, friction=ground_spec(friction),
                   gravity=gravity, sensor_noise=sensor_noise,
                   extra_sensors=policy_sensors(policy_name))
    policy = make_policy(policy_name, env, model)
    recorded = Trace(policy_name, terrain, friction, env.unwrapped.dt) if trace else None
    results = [{"seed": seed, **run_episode(env, policy, seed, recorded if k == 0 else None)}
               for k, seed in enumerate(seeds)]
    env.close()
    return results, recorded


def summarize(policy_name: str, terrain: str, friction: str, rover: str,
              per_episode: list[dict[str, Any]]) -> dict[str, Any]:
    """The summary row of episodes (`run_seeds`' results, in seed order): each metric's mean
    over the episodes where it applies and its 95 % CI as ``<metric>_ci95`` (``None``
    where it never applies), and ``per_episode``."""
    row: dict[str, Any] = {"rover": rover, "policy": policy_name, "terrain": terrain,
                           "friction": friction, "episodes": len(per_episode)}
    for key in METRICS:  # an episode of an older run may lack a metric added since
        values = [r.get(key, math.nan) for r in per_episode]
        row[key] = _mean(values)
        row[f"{key}_ci95"] = _ci(values)
    row["per_episode"] = per_episode
    return row


def evaluate(
    policy_name: str, terrain: str, friction: str, episodes: int, seed: int = 0,
    trace: bool = False, rover: str = "rocker_bogie", model: str | Path | None = None,
) -> tuple[dict[str, Any], Trace | None]:
    """One policy on one course, with one rover, over seeds ``seed … seed + episodes − 1``.

    ``model``: the model folder of a learned policy (see `make_policy`).
    Returns the summary row (`summarize`) and, with ``trace``, the trace of the
    first episode.
    """
    results, recorded = run_seeds(policy_name, terrain, friction,
                                  range(seed, seed + episodes), trace, rover, model)
    return summarize(policy_name, terrain, friction, rover, results), recorded


def format_table(rows: list[dict[str, Any]]) -> str:
    """The rows as a Markdown table, mean ± 95 % CI ("—" where a metric does not apply;
    "(n = 1)" in place of the CI for a row of one episode, which has none; the columns of
    `OPTIONAL_METRICS` only where some row has them)."""
    columns = [("slip_per_meter", "slip per m", 3), ("energy_per_meter", "energy per m (J)", 1),
               ("time_to_goal", "time to goal (s)", 1), ("mean_reward", "return", 1),
               ("cost_of_transport", "cost of transport", 3),
               ("deceleration_share", "deceleration share", 2),
               ("peak_sinkage_mm", "peak sinkage (mm)", 1),
               ("mean_sinkage_mm", "mean sinkage (mm)", 1),
               ("dug_in_share", "dug in (share of time)", 2),
               ("terrain_rmse_cm", "terrain RMSE (cm)", 2),
               ("rut_rmse_cm", "RMSE to the rut (cm)", 2),
               ("localization_rmse_cm", "localization RMSE (cm)", 2),
               ("contact_angle_rmse_deg", "contact-angle RMSE (°)", 2)]
    columns = [c for c in columns if c[0] not in OPTIONAL_METRICS
               or any(row.get(c[0]) is not None for row in rows)]
    rovers = len({row["rover"] for row in rows}) > 1
    header = ("| rover " if rovers else "") + "| policy | terrain | friction | success | " + \
        " | ".join(c[1] for c in columns)
    lines = [header + " |", "|---" * (4 + rovers + len(columns)) + "|"]
    for row in rows:
        cells = []
        for key, _, digits in columns:
            mean, ci = row[key], row[f"{key}_ci95"]
            if mean is None:
                cells.append("—")
            elif row["episodes"] < 2:
                cells.append(f"{mean:.{digits}f} (n = 1)")
            else:
                cells.append(f"{mean:.{digits}f} ± {ci:.{digits}f}")
        lines.append((f"| {row['rover']} " if rovers else "") +
                     f"| {row['policy']} | {row['terrain']} | {row['friction']} | "
                     f"{row['success_rate']:.0%} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def read_episodes(path: str | Path) -> list[dict[str, Any]]:
    """The episodes of an ``episodes.csv`` (``baselines/evaluate.py`` writes it): per row its
    rover, policy, terrain, friction, ``seed`` (int) and metrics (floats, NaN where none)."""
    with open(path, newline="") as f:
        return [{k: v if k in ("rover", "policy", "terrain", "friction") else
                 int(v) if k == "seed" else float(v) for k, v in row.items()}
                for row in csv.DictReader(f)]


def table_from_episodes(path: str | Path) -> str:
    """`format_table` of the episodes of an ``episodes.csv``, summarized again: the run
    folder's ``summary.md`` follows from its episodes."""
    cells: dict[tuple[str, str, str, str], list[dict[str, Any]]] = {}
    for episode in read_episodes(path):
        key = (episode["rover"], episode["policy"], episode["terrain"], episode["friction"])
        cells.setdefault(key, []).append({k: v for k, v in episode.items() if k not in key})
    return format_table([summarize(policy, terrain, friction, rover, episodes)
                         for (rover, policy, terrain, friction), episodes in cells.items()])
