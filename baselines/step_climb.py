"""How each policy's rover climbs the sharp step: do the two front wheels leave the floor together?

    python baselines/step_climb.py --policies uniform ppo --episodes 10
    python baselines/step_climb.py --policies ppo --model runs/ppo_rocker_bogie_seed0

Per seed (the evaluation's seeds, high friction), prints the slip per metre of
the episode, the control step at which each front wheel centre first rose
3 mm above its start height, the difference (right minus left; 0 = together)
and the body's yaw (degrees) the step before the first front wheel rose.
``docs/training.md`` ("Why imitation first") and docs/records.md read this table.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from evaluate import model_folder  # baselines/evaluate.py, beside this script

import smac_gym  # noqa: F401  (registers the environments)
from smac_gym.evaluation import metrics
from smac_gym.evaluation.summary import ROVERS
from smac_gym.policies.registry import LEARNED, POLICIES, make_policy
from smac_gym.rover.geometry import WHEEL_ORDER

#: A front wheel has left the floor when its centre is this much above its start height, m.
RISE = 0.003
_FRONTS = [WHEEL_ORDER.index("front_left"), WHEEL_ORDER.index("front_right")]


def _yaw_deg(q: np.ndarray) -> float:
    x, y, z, w = q
    return math.degrees(math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


def climb(env: gym.Env, policy: Any, seed: int) -> dict[str, float]:
    """One episode on the env's course; slip per metre, the front wheels' rise steps, yaw."""
    observation, info = env.reset(seed=seed)
    start = info["wheel_centres"][_FRONTS, 2]
    infos = []
    while True:
        action, _ = policy.predict(observation, episode_start=not infos, deterministic=True)
        observation, _, terminated, truncated, info = env.step(action)
        infos.append(info)
        if terminated or truncated:
            break
    heights = np.array([i["wheel_centres"][_FRONTS, 2] for i in infos])  # (steps, 2)
    risen = heights > start + RISE
    left, right = (float(np.argmax(col)) if col.any() else float("nan") for col in risen.T)
    first = int(np.nanmin([left, right])) if risen.any() else len(infos)
    yaw = _yaw_deg(infos[first - 1]["base_orientation"]) if first > 0 else float("nan")
    return {"slip_per_meter": metrics.slip_per_meter(infos, env.unwrapped.dt),
            "left_rises": left, "right_rises": right, "right_minus_left": right - left,
            "yaw_deg": yaw}


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--policies", nargs="+", default=["uniform", "ppo"],
                        choices=[*POLICIES, *LEARNED])
    parser.add_argument("--model", type=Path, help="model folder of the learned policy "
                        "(default: the shipped one)")
    parser.add_argument("--terrain", default="step")
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0, help="first seed")
    args = parser.parse_args(argv)
    env = gym.make(ROVERS["rocker_bogie"], terrain=args.terrain, friction="high")
    rows = []
    print("| policy | seed | slip per m | left front rises (step) | right front rises | "
          "right − left | yaw before (°) |")
    print("|---|---|---|---|---|---|---|")
    for name in args.policies:
        model = model_folder(args, name, "rocker_bogie") if name in LEARNED else None
        policy = make_policy(name, env, model)
        for seed in range(args.seed, args.seed + args.episodes):
            row = {"policy": name, "seed": seed, **climb(env, policy, seed)}
            rows.append(row)
            print(f"| {name} | {seed} | {row['slip_per_meter']:.3f} | {row['left_rises']:.0f} | "
                  f"{row['right_rises']:.0f} | {row['right_minus_left']:+.0f} | "
                  f"{row['yaw_deg']:+.2f} |", flush=True)
    env.close()
    return rows


if __name__ == "__main__":
    main()
