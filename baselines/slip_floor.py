"""Where rigid ground's slip comes from: the launch, the wheels' net slip, and their fight.

    python baselines/slip_floor.py [--rovers rocker_bogie crab] [--seeds 12]
                                   [--out docs/traction/floor]

Each policy drives each course (``flat``, ``hill``, ``smooth_step``) at high friction,
one episode per seed, and each episode's slip per metre (``slip_per_meter`` of
`smac_gym.evaluation.metrics`: Σ |slip velocity|·dt over the six wheels and the
ticks, over the distance travelled) is split three ways:

* **launch**: the first control tick's, when the wheels spin up from rest (what
  spin-up lasts past it counts below); every policy here commands the nominal speed
  on that tick;
* **net**: after it, the six wheels' slips summed with their signs, tick by tick
  (|Σ slip|·dt over the distance): the slip the wheels have in common.  On flat
  ground, where every centre moves with the body, turning every wheel faster or
  slower together changes the body's speed with them, and none of these policies
  moves it;
* **fight**: what is left, the wheels slipping against each other.

The question it helps answer (issue 32): how far below uniform speed's slip a
wheel-speed policy can go on this physics.  Writes ``summary.md`` (the table,
embedded in docs/traction.md), ``slip_floor.json`` (every episode's figures) and
``run.json`` into ``--out``; prints the table.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import smac_gym  # noqa: F401  (registers the environments)
from smac_gym.evaluation import metrics
from smac_gym.evaluation.docs import run_record
from smac_gym.evaluation.run_folder import RunFolder
from smac_gym.evaluation.summary import ROVERS
from smac_gym.policies.registry import make_policy

COURSES = ("flat", "hill", "smooth_step")
POLICIES = ("uniform", "oracle", "contact_angle", "contact_angle_oracle")
PARTS = ("total", "launch", "net", "fight")


def split_slip(slips: np.ndarray, dt: float, distance: float) -> dict[str, float]:
    """An episode's slip per metre (m/m), whole and in `PARTS`.

    Args:
        slips: (ticks, 6) each tick's slip velocity per wheel, m/s (``info["slip_velocity"]``).
        dt: the control tick, s.
        distance: the distance travelled, m.
    """
    scale = dt / max(distance, 1e-9)
    each, together = np.abs(slips).sum(axis=1), np.abs(slips.sum(axis=1))  # per tick
    # tick by tick, Σ|s| − |Σ s| ≥ 0 exactly (the same order of additions): no fight < 0
    return {"total": float(each.sum()) * scale, "launch": float(each[0]) * scale,
            "net": float(together[1:].sum()) * scale,
            "fight": float((each[1:] - together[1:]).sum()) * scale}


def episode(env: gym.Env, policy_name: str, seed: int) -> dict[str, float]:
    """One episode of ``policy_name`` from ``env.reset(seed=seed)``, split by `split_slip`."""
    policy = make_policy(policy_name, env)
    observation, info = env.reset(seed=seed)
    slips = []
    while True:
        action, _ = policy.predict(observation, episode_start=not slips, deterministic=True)
        observation, _, terminated, truncated, info = env.step(action)
        slips.append(info["slip_velocity"])
        if terminated or truncated:
            break
    return split_slip(np.array(slips), env.unwrapped.dt, info["distance_travelled"])


def measure(rovers: list[str], seeds: int) -> list[dict[str, Any]]:
    """Every (rover, course, policy) cell's episodes."""
    cells = [(rover, course, policy) for rover in rovers for course in COURSES
             for policy in POLICIES]
    rows = []
    with tqdm(total=len(cells) * seeds, desc="slip floor", unit="episode") as bar:
        for rover, course, policy in cells:
            env = gym.make(ROVERS[rover], terrain=course, friction="high")
            runs = []
            for seed in range(seeds):
                runs.append(episode(env, policy, seed))
                bar.update()
            env.close()
            rows.append({"rover": rover, "course": course, "policy": policy,
                         **{part: [run[part] for run in runs] for part in PARTS}})
    return rows


def summary(rows: list[dict[str, Any]], seeds: int) -> str:
    """The table: slip per metre and its parts, mean ± 95 % CI over the seeds."""
    def cell(values: list[float]) -> str:
        return f"{np.mean(values):.5f} ± {metrics.ci95(values):.5f}"
    lines = [f"Slip per metre on rigid ground, high friction, {seeds} seeds (mean ± 95 % CI), "
             "split into the first tick's (launch) and, after it, the six wheels' slips "
             "summed with their signs (net) and the rest (fight).", "",
             "| rover | course | policy | slip per m | launch | net | fight |",
             "|---|---|---|---|---|---|---|"]
    for row in rows:
        lines.append(f"| {row['rover']} | {row['course']} | {row['policy']} | "
                     + " | ".join(cell(row[part]) for part in PARTS) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rovers", nargs="+", default=list(ROVERS), choices=list(ROVERS))
    parser.add_argument("--seeds", type=int, default=12, help="episodes per cell")
    parser.add_argument("--out", type=Path, default=Path("runs/slip_floor"))
    args = parser.parse_args(argv)
    if args.seeds < 2:
        parser.error("--seeds must be at least 2 (a confidence interval needs two)")
    started = time.perf_counter()
    rows = measure(args.rovers, args.seeds)
    table = summary(rows, args.seeds)
    with RunFolder(args.out) as folder:
        (folder / "summary.md").write_text(table)
        (folder / "slip_floor.json").write_text(json.dumps(rows, indent=1) + "\n")
        (folder / "run.json").write_text(json.dumps(run_record(
            [Path(sys.executable).name, *sys.argv], started,
            ("smac_gym", "pybullet", "numpy", "numba")), indent=2) + "\n")
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
