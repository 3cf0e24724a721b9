"""How well the contact-angle estimator knows the ground: its RMSE against the simulator's truth.

    python baselines/contact_angles.py [--rovers rocker_bogie crab] [--seeds 12]
                                       [--out docs/contact_angle]

For each rover, on ``hill``, ``smooth_step`` and ``step`` at high friction,
`ContactAnglePolicy` drives one episode per seed; the contact angles its
controller used are compared, at every observation, with the true ones
(``info["contact_angle"]``, every wheel in contact, both sides pooled):

* **driving**, with exact sensors (``sensor_noise=0``) and at the default noise;
* **standing still** (default noise): the rover drives until its middle wheels
  are `STOP_INTO` into the obstacle, then stops (zero speed command at once)
  and stands; from `SETTLE_TIME` after the stop, for `STILL_TIME`, the
  estimate is compared with the truth for the estimator that drove there
  (**warm**: it holds what it had once the wheels stopped turning) and for one
  started then (**cold**: the rover powered up on the obstacle; nothing moves,
  so it has only its level prior).  The paper's objection to the method,
  measured.

Writes into ``--out``: ``summary.md`` (the table, embedded in docs/traction.md),
``contact_angles.json`` (every episode's figures), ``contact_angles.png`` (seed
0's estimate against the truth over time, left side, with the stop on the
hill) and ``run.json``; prints the table.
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

import smac_gym  # noqa: F401  (registers the environments)
from smac_gym.evaluation import metrics, plots
from smac_gym.evaluation.docs import run_record
from smac_gym.evaluation.episode import run_episode
from smac_gym.evaluation.run_folder import RunFolder
from smac_gym.evaluation.summary import ROVERS
from smac_gym.policies import ContactAnglePolicy
from smac_gym.rover.geometry import WHEEL_ORDER
from smac_gym.rover.terrain import OBSTACLE_X

COURSES = ("hill", "smooth_step", "step")
#: Where the rover stops: its middle-left wheel centre this far past the obstacle's start, m.
STOP_INTO = 0.15
#: From the stop to the cold start, s (the rover comes to rest), and how long it is measured, s.
SETTLE_TIME, STILL_TIME = 1.0, 3.0
_MIDDLE = WHEEL_ORDER.index("middle_left")


def standing_still(env: gym.Env, seed: int, series: dict[str, list] | None = None
                   ) -> dict[str, float]:
    """Drive onto the obstacle, stand, and return the warm and cold estimators' RMSE (deg)
    while standing; ``series`` collects time, the estimates and the truth."""
    warm = ContactAnglePolicy(env)
    cold = ContactAnglePolicy(env)
    observation, info = env.reset(seed=seed)
    dt = env.unwrapped.dt
    settle, still = round(SETTLE_TIME / dt), round(STILL_TIME / dt)
    errors: dict[str, list] = {"warm": [], "cold": []}
    stopped_at = None
    for step in range(env.spec.max_episode_steps or 10**6):
        action, _ = warm.predict(observation, episode_start=step == 0)
        if stopped_at is None and info["wheel_centres"][_MIDDLE, 0] >= OBSTACLE_X + STOP_INTO:
            stopped_at = step
        if stopped_at is not None:
            action = np.zeros_like(action)
            if step >= stopped_at + settle:
                cold.predict(observation, episode_start=step == stopped_at + settle)
                errors["warm"].append(warm.contact_angles - info["contact_angle"])
                errors["cold"].append(cold.contact_angles - info["contact_angle"])
        if series is not None:
            series["time"].append(step * dt)
            series["estimate"].append(warm.contact_angles.copy())
            series["truth"].append(info["contact_angle"].copy())
        if stopped_at is not None and step >= stopped_at + settle + still:
            break
        observation, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            raise RuntimeError(f"seed {seed}: the episode ended before the rover stood still")
    if series is not None:
        series["stopped_at"] = stopped_at * dt
    return {key: float(np.degrees(metrics.rmse(metrics.finite(np.concatenate(value)))))
            for key, value in errors.items()}


def measure(rover: str, seeds: int, figure: Path | None) -> list[dict[str, Any]]:
    """Every figure of one rover: per course, driving at both noise levels and standing."""
    rows = []
    for course in COURSES:
        row: dict[str, Any] = {"rover": rover, "course": course}
        for noise, key in ((0.0, "exact"), (1.0, "noisy")):
            env = gym.make(ROVERS[rover], terrain=course, friction="high", sensor_noise=noise)
            policy = ContactAnglePolicy(env)
            row[key] = [run_episode(env, policy, seed)["contact_angle_rmse_deg"]
                        for seed in range(seeds)]
            env.close()
        env = gym.make(ROVERS[rover], terrain=course, friction="high")
        series: dict[str, list] = {"time": [], "estimate": [], "truth": []}
        still = [standing_still(env, seed, series if seed == 0 and course == "hill" else None)
                 for seed in range(seeds)]
        env.close()
        row["still_warm"] = [s["warm"] for s in still]
        row["still_cold"] = [s["cold"] for s in still]
        rows.append(row)
        if figure is not None and course == "hill":
            plots.contact_angles(series, figure.with_name(f"{figure.stem}_{rover}.png"),
                                 title=f"{rover} on the hill, seed 0: estimate against truth, "
                                       f"stopped at t = {series['stopped_at']:.1f} s")
        print(f"  {rover} {course}: done", file=sys.stderr)
    return rows


def summary(rows: list[dict[str, Any]], seeds: int) -> str:
    """The table: RMSE in degrees, mean ± 95 % CI over the seeds."""
    def cell(values: list[float]) -> str:
        return f"{np.mean(values):.2f} ± {metrics.ci95(values):.2f}"
    lines = [f"Contact-angle RMSE (°) against the simulator's truth, high friction, {seeds} "
             "seeds (mean ± 95 % CI).", "",
             "| rover | course | driving, exact sensors | driving, default noise | "
             "standing still, warm | standing still, cold start |", "|---|---|---|---|---|---|"]
    for row in rows:
        lines.append(f"| {row['rover']} | {row['course']} | {cell(row['exact'])} | "
                     f"{cell(row['noisy'])} | {cell(row['still_warm'])} | "
                     f"{cell(row['still_cold'])} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rovers", nargs="+", default=list(ROVERS),
                        help=f"rovers, from: {', '.join(ROVERS)}")
    parser.add_argument("--seeds", type=int, default=12, help="episodes per figure")
    parser.add_argument("--out", type=Path, default=Path("runs/contact_angle"))
    args = parser.parse_args(argv)
    for rover in args.rovers:
        if rover not in ROVERS:
            parser.error(f"unknown rover {rover!r}; valid: {', '.join(ROVERS)}")
    if args.seeds < 1:
        parser.error("--seeds must be at least 1")
    started = time.perf_counter()
    with RunFolder(args.out) as folder:
        rows = [row for rover in args.rovers
                for row in measure(rover, args.seeds, folder / "contact_angles.png")]
        table = summary(rows, args.seeds)
        (folder / "summary.md").write_text(table)
        (folder / "contact_angles.json").write_text(json.dumps(rows, indent=1) + "\n")
        (folder / "run.json").write_text(json.dumps(run_record(
            [Path(sys.executable).name, *sys.argv], started,
            ("smac_gym", "pybullet", "numpy", "numba")), indent=2) + "\n")
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
