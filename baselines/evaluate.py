"""Baseline evaluation: policies × terrains × frictions × seeds, as a table.

    python baselines/evaluate.py --terrains step hill smooth_step --episodes 10

Today this runs the uniform-speed baseline; SMAC, the oracle, learned policies,
CSV/JSON outputs and the paper's figures join it as they land (see the issues).
Slip per metre is Σ over wheels of ∫|slip_velocity| dt divided by the distance
travelled; energy per metre is the motor energy Σ ∫|τ·ω| dt over the same.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import smac_gym  # noqa: F401  (registers the environments)
from smac_gym.ground import GROUND_PRESETS
from smac_gym.policies import UniformSpeedPolicy
from smac_gym.terrain import PRESETS

POLICIES = {"uniform": UniformSpeedPolicy}


def run_episode(env: gym.Env, policy, seed: int) -> dict[str, float]:
    """One episode; returns its success, slip per metre, energy per metre and return."""
    observation, _ = env.reset(seed=seed)
    slip = energy = total = 0.0
    while True:
        action, _ = policy.predict(observation, deterministic=True)
        observation, reward, terminated, truncated, info = env.step(action)
        slip += float(np.abs(info["slip_velocity"]).sum()) * env.unwrapped.dt
        energy += info["energy"]
        total += reward
        if terminated or truncated:
            distance = max(info["distance_travelled"], 1e-6)
            return {"success": float(info["is_success"]), "slip_per_meter": slip / distance,
                    "energy_per_meter": energy / distance, "return": total}


def ci95(values: list[float]) -> float:
    """Half-width of the normal-approximation 95 % confidence interval of the mean."""
    return 1.96 * float(np.std(values, ddof=1)) / np.sqrt(len(values)) if len(values) > 1 else 0.0


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--policies", nargs="+", default=["uniform"], choices=sorted(POLICIES),
                        help="policies to evaluate")
    parser.add_argument("--terrains", nargs="+", default=["step", "hill", "smooth_step"],
                        help=f"courses, from: {', '.join(PRESETS)}")
    parser.add_argument("--frictions", nargs="+", default=["high"],
                        help=f"grounds, from: {', '.join(GROUND_PRESETS)}")
    parser.add_argument("--episodes", type=int, default=5, help="seeds per combination")
    parser.add_argument("--seed", type=int, default=0, help="first seed")
    args = parser.parse_args(argv)
    for name in args.terrains:
        if name not in PRESETS:
            parser.error(f"unknown terrain {name!r}; valid: {', '.join(PRESETS)}")
    for name in args.frictions:
        if name not in GROUND_PRESETS:
            parser.error(f"unknown friction {name!r}; valid: {', '.join(GROUND_PRESETS)}")

    combos = [(p, t, f) for p in args.policies for t in args.terrains for f in args.frictions]
    rows = []
    with tqdm(total=len(combos) * args.episodes, desc="episodes") as bar:
        for policy_name, terrain, friction in combos:
            env = gym.make("smac_gym/RockerBogie-v0", terrain=terrain, friction=friction)
            policy = POLICIES[policy_name](env)
            results = []
            for k in range(args.episodes):
                results.append(run_episode(env, policy, seed=args.seed + k))
                bar.update()
            env.close()
            rows.append((policy_name, terrain, friction, results))

    print("\n| policy | terrain | friction | success | slip per m | energy per m (J) | return |")
    print("|---|---|---|---|---|---|---|")
    for policy_name, terrain, friction, results in rows:
        col = {key: [r[key] for r in results] for key in results[0]}
        cells = [f"{np.mean(col[k]):.3f} ± {ci95(col[k]):.3f}"
                 for k in ("slip_per_meter", "energy_per_meter", "return")]
        print(f"| {policy_name} | {terrain} | {friction} | {np.mean(col['success']):.0%} | "
              + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
