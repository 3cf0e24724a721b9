"""Baseline evaluation: policies × terrains × frictions × seeds, as a table.

    python baselines/evaluate.py --policies uniform smac oracle --terrains step hill --episodes 10

Metrics (see `smac_gym.metrics`): success rate, slip per metre, energy per
metre, mean return, and for SMAC the terrain-profile and localization RMSE (cm);
mean ± 95 % confidence interval over the seeds.  JSON/CSV outputs, worker
processes and the paper's figures come with the evaluation issue.
"""

from __future__ import annotations

import argparse
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import smac_gym  # noqa: F401  (registers the environments)
from smac_gym import metrics
from smac_gym.geometry import SIDES, WHEEL_ORDER
from smac_gym.ground import GROUND_PRESETS
from smac_gym.policies import OracleSpeedPolicy, SMACPolicy, UniformSpeedPolicy
from smac_gym.terrain import PRESETS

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


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--policies", nargs="+", default=["uniform", "smac", "oracle"],
                        help=f"policies, from: {', '.join(POLICIES)}")
    parser.add_argument("--terrains", nargs="+", default=["step", "hill", "smooth_step"],
                        help=f"courses, from: {', '.join(PRESETS)}")
    parser.add_argument("--frictions", nargs="+", default=["high"],
                        help=f"grounds, from: {', '.join(GROUND_PRESETS)}")
    parser.add_argument("--episodes", type=int, default=3, help="seeds per combination")
    parser.add_argument("--seed", type=int, default=0, help="first seed")
    args = parser.parse_args(argv)
    for kind, names, valid in (("policy", args.policies, POLICIES), ("terrain", args.terrains,
                               PRESETS), ("friction", args.frictions, GROUND_PRESETS)):
        for name in names:
            if name not in valid:
                parser.error(f"unknown {kind} {name!r}; valid: {', '.join(valid)}")
    combos = [(p, t, f) for t in args.terrains for f in args.frictions for p in args.policies]
    with tqdm(total=len(combos) * args.episodes, desc="episodes") as progress:
        rows = [evaluate(p, t, f, args.episodes, args.seed, progress) for p, t, f in combos]
    print("\n" + format_table(rows))


if __name__ == "__main__":
    main()
