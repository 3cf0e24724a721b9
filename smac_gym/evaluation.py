"""Evaluation library: run policies on courses and summarise the metrics.

`run_episode` plays one seeded episode and returns its metrics (see
`smac_gym.metrics`); `evaluate` aggregates seeds into a row with means and
95 % confidence intervals; `format_table` prints rows as Markdown.  The
command line is ``baselines/evaluate.py``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from smac_gym import metrics
from smac_gym.geometry import SIDES, WHEEL_ORDER
from smac_gym.policies import OracleSpeedPolicy, SMACPolicy, UniformSpeedPolicy

POLICIES = {"uniform": UniformSpeedPolicy, "smac": SMACPolicy, "oracle": OracleSpeedPolicy}
METRICS = ("success", "slip_per_meter", "energy_per_meter", "return", "terrain_rmse_cm",
           "localization_rmse_cm")


def run_episode(env: gym.Env, policy: Any, seed: int) -> dict[str, float]:
    """One episode; returns its metrics (RMSEs are NaN for non-estimating policies)."""
    rover = env.unwrapped
    observation, info = env.reset(seed=seed)
    fronts = [info["wheel_centres"][WHEEL_ORDER.index(f"front_{s}"), 0] for s in SIDES]
    middles = [WHEEL_ORDER.index(f"middle_{s}") for s in SIDES]
    estimating = isinstance(policy, SMACPolicy)
    infos, location_errors, total = [], [], 0.0
    while True:
        action, _ = policy.predict(observation, deterministic=True)
        if estimating:  # the estimate from this observation vs the truth when it was taken
            location_errors += [policy.position_estimate(s) - info["wheel_centres"][k, 0]
                                for s, k in zip(SIDES, middles, strict=True)]
        observation, reward, terminated, truncated, info = env.step(action)
        infos.append(info)
        total += reward
        if terminated or truncated:
            break
    result = {
        "success": float(info["is_success"]),
        "slip_per_meter": metrics.slip_per_meter(infos, rover.dt),
        "energy_per_meter": metrics.energy_per_meter(infos),
        "return": total,
        "terrain_rmse_cm": float("nan"),
        "localization_rmse_cm": float("nan"),
    }
    if estimating:
        radius = rover.geometry.wheel_radius
        result["terrain_rmse_cm"] = 100 * metrics.profile_rmse(
            [policy.estimated_profile(s) for s in SIDES],
            [rover.terrain.wheel_centre_path(radius, s) for s in SIDES], fronts)
        result["localization_rmse_cm"] = 100 * metrics.rmse(location_errors)
    return result


def evaluate(policy_name: str, terrain: str, friction: str, episodes: int, seed: int,
             progress: tqdm | None = None) -> dict[str, Any]:
    """Mean and 95 % CI of every metric for one policy on one course."""
    env = gym.make("smac_gym/RockerBogie-v0", terrain=terrain, friction=friction)
    policy = POLICIES[policy_name](env)
    results = []
    for k in range(episodes):
        results.append(run_episode(env, policy, seed=seed + k))
        if progress is not None:
            progress.update()
    env.close()
    row: dict[str, Any] = {"policy": policy_name, "terrain": terrain, "friction": friction,
                           "episodes": episodes}
    for key in METRICS:
        values = [r[key] for r in results]
        row[key] = float(np.mean(values))
        row[f"{key}_ci95"] = metrics.ci95(values)
    return row


def format_table(rows: list[dict[str, Any]]) -> str:
    """The rows as a Markdown table, mean ± 95 % CI."""
    lines = ["| policy | terrain | friction | success | slip per m | energy per m (J) | return |"
             " terrain RMSE (cm) | localization RMSE (cm) |", "|---" * 9 + "|"]
    for row in rows:
        cells = []
        for key in METRICS[1:]:
            mean, ci = row[key], row[f"{key}_ci95"]
            cells.append("—" if np.isnan(mean) else f"{mean:.3f} ± {ci:.3f}")
        lines.append(f"| {row['policy']} | {row['terrain']} | {row['friction']} | "
                     f"{row['success']:.0%} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
