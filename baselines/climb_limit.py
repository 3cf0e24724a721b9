"""The climb limit: the tallest brick step each policy crosses, per rover and ground.

    python baselines/climb_limit.py [--policies uniform smac oracle contact_angle ppo]
                                    [--rovers rocker_bogie crab]
                                    [--grounds wood sand_smoothed sand_slack]
                                    [--grousers 0.005 18]
                                    [--seeds 6] [--workers 2] [--out docs/pool/climb_limit]

The course is the sand pool's brick step (`smac_gym.rover.terrain.brick_step`: a
row of bricks 0.665 m long, up and down, rigid even on soil) with its height on
a grid of `STEP` from `LOWEST` to `HIGHEST`.  A height is crossed when the body
reaches the goal line in at least half of the ``--seeds`` (each seed its own
start and sensor noise); the seeds stop once that is decided.  The tallest
crossed is found by bisection on the grid, which assumes a policy that crosses a
step crosses every lower one; the heights tried and their seeds are reported,
so a reader can see where that held.  Slip per metre rewards a policy for
driving gently; this statistic asks whether it gets over the obstacle at all.
``--grousers HEIGHT COUNT`` gives the wheels grousers (`smac_gym.Wheel`; they act
on soil only), the rows named so.

Writes into ``--out``: ``summary.md`` (the table, embedded in the docs),
``climb_limit.json`` (every height tried, every seed), ``climb_limit.png`` and
``run.json``; prints the table.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import smac_gym  # noqa: F401  (registers the environments)
from smac_gym.evaluation import plots
from smac_gym.evaluation.docs import run_record
from smac_gym.evaluation.run_folder import RunFolder
from smac_gym.evaluation.summary import ROVERS, ground_spec
from smac_gym.policies.registry import LEARNED, make_policy
from smac_gym.policies.registry import POLICIES as CLASSICAL
from smac_gym.rover.assets import urdf_path
from smac_gym.rover.geometry import RoverGeometry
from smac_gym.rover.ground import Ground
from smac_gym.rover.terrain import brick_step
from smac_gym.rover.wheel import Wheel

#: The step heights searched, m: from `LOWEST` to `HIGHEST` in increments of `STEP`.
LOWEST, STEP, HIGHEST = 0.02, 0.005, 0.36
POLICIES = ("uniform", "smac", "oracle", "contact_angle", "ppo")
GROUNDS = ("wood", "sand_smoothed", "sand_slack")
#: Where the shipped learned models are: ``agents/trained/<name>_<rover>``.
TRAINED = Path(__file__).resolve().parents[1] / "agents" / "trained"


def heights() -> list[float]:
    """The grid of step heights, m."""
    return [round(float(h), 4) for h in np.arange(LOWEST, HIGHEST + 1e-9, STEP)]


def label(policy_name: str, grousers: tuple[float, int] | None) -> str:
    """A row's name: the policy, and the wheels' grousers if any."""
    if grousers is None:
        return policy_name
    return f"{policy_name}, {1000 * grousers[0]:g} mm × {grousers[1]} grousers"


def crosses(env: gym.Env, policy: Any, seed: int, height: float) -> bool:
    """Whether one episode of ``policy`` from ``seed`` crosses a brick step ``height`` m high."""
    observation, _ = env.reset(seed=seed, options={"terrain": brick_step(height)})
    start = True
    while True:
        action, _ = policy.predict(observation, episode_start=start, deterministic=True)
        start = False
        observation, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return bool(info["is_success"])


def climb_limit(policy_name: str, rover: str, ground: str, seeds: int,
                grousers: tuple[float, int] | None = None) -> dict[str, Any]:
    """The bisection for one (policy, rover, ground; the wheels with ``grousers``, m and a
    count): every height tried, with the seeds that crossed it, and the tallest crossed (cm;
    ``None`` if not even the lowest)."""
    wheels = None
    if grousers is not None:
        geometry = RoverGeometry.from_urdf(urdf_path(rover))
        wheels = Wheel(geometry.wheel_radius, geometry.wheel_width, grousers[0], grousers[1])
    env = gym.make(ROVERS[rover], terrain="flat", friction=ground_spec(ground), wheels=wheels)
    model = (TRAINED / f"{policy_name.replace('+', '_')}_{rover}" if policy_name in LEARNED
             else None)
    policy = make_policy(policy_name, env, model)
    grid = heights()
    tried: dict[int, list[bool]] = {}
    need = (seeds + 1) // 2  # at least half of the seeds

    def held(k: int) -> bool:
        if k not in tried:
            results: list[bool] = []
            for seed in range(seeds):
                results.append(crosses(env, policy, seed, grid[k]))
                if sum(results) >= need or len(results) - sum(results) > seeds - need:
                    break  # decided
            tried[k] = results
        return sum(tried[k]) >= need

    low, high = 0, len(grid) - 1
    if not held(low):
        tallest = None
    elif held(high):
        tallest = grid[high]
    else:
        while high - low > 1:
            mid = (low + high) // 2
            low, high = (mid, high) if held(mid) else (low, mid)
        tallest = grid[low]
    env.close()
    return {"policy": label(policy_name, grousers), "rover": rover, "ground": ground,
            "tallest_cm": None if tallest is None else round(100 * tallest, 1),
            "tried": [{"height_cm": round(100 * grid[k], 1), "crossed": sum(tried[k]),
                       "seeds_run": len(tried[k])} for k in sorted(tried)]}


def _cell(job: tuple[str, str, str, int, tuple[float, int] | None]) -> dict[str, Any]:
    return climb_limit(*job)


def summary(cells: list[dict[str, Any]], seeds: int) -> str:
    """The tallest step crossed as a Markdown table: a row per policy, a column per rover and
    ground."""
    columns = list(dict.fromkeys((c["rover"], c["ground"]) for c in cells))
    policies = list(dict.fromkeys(c["policy"] for c in cells))
    found = {(c["policy"], c["rover"], c["ground"]): c["tallest_cm"] for c in cells}
    lines = [f"Tallest brick step crossed (cm, in ≥ {(seeds + 1) // 2} of {seeds} seeds; "
             f"grid {100 * STEP:g} cm from {100 * LOWEST:g} to {100 * HIGHEST:g} cm):", "",
             "| policy | " + " | ".join(f"{rover}, {ground}" for rover, ground in columns) + " |",
             "|---" * (len(columns) + 1) + "|"]
    for policy in policies:
        row = []
        for rover, ground in columns:
            value = found.get((policy, rover, ground), "—")
            row.append("none" if value is None else
                          (f"{value:.1f}" if isinstance(value, float) else str(value)))
        lines.append(f"| {policy} | " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--policies", nargs="+", default=list(POLICIES),
                        help=f"(default: {' '.join(POLICIES)})")
    parser.add_argument("--rovers", nargs="+", default=list(ROVERS),
                        help=f"(default: {' '.join(ROVERS)})")
    parser.add_argument("--grounds", nargs="+",
                        help="rigid or soil grounds of smac_gym.GROUND_PRESETS, or a μ "
                             f"(default: {' '.join(GROUNDS)}; with --grousers its soils)")
    parser.add_argument("--grousers", nargs=2, type=float, metavar=("HEIGHT", "COUNT"),
                        help="give the wheels grousers, m and a count (soil grounds only)")
    parser.add_argument("--seeds", type=int, default=6, help="seeds per height (default: 6)")
    parser.add_argument("--workers", type=int, default=2, help="processes (default: 2)")
    parser.add_argument("--out", type=Path, default=Path("runs/climb_limit"),
                        help="output folder (default: runs/climb_limit)")
    args = parser.parse_args(argv)
    for policy in args.policies:
        if policy not in (*CLASSICAL, *LEARNED):
            parser.error(f"unknown policy {policy!r}; valid: {', '.join([*CLASSICAL, *LEARNED])}")
    for rover in args.rovers:
        if rover not in ROVERS:
            parser.error(f"unknown rover {rover!r}; valid: {', '.join(ROVERS)}")
    if args.grounds is None:
        args.grounds = [g for g in GROUNDS
                        if args.grousers is None or Ground.make(g).soil is not None]
    for ground in args.grounds:
        try:
            ground_spec(ground)
        except ValueError as error:
            parser.error(f"--grounds: {error}")
    if args.seeds < 1 or args.workers < 1:
        parser.error("--seeds and --workers must be at least 1")
    if args.grousers is not None:
        height, count = args.grousers
        if count != int(count):
            parser.error("--grousers COUNT must be a whole number")
        try:
            Wheel(0.08, 0.06, height, int(count))
        except (TypeError, ValueError) as error:
            parser.error(f"--grousers: {error}")
        args.grousers = (height, int(count))
        rigid = [g for g in args.grounds if Ground.make(ground_spec(g)).soil is None]
        if rigid:
            parser.error(f"--grousers act on soil only; drop the rigid grounds {rigid}")
    for policy in (p for p in args.policies if p in LEARNED):
        for rover in args.rovers:
            if not (TRAINED / f"{policy.replace('+', '_')}_{rover}" / "model.zip").is_file():
                parser.error(f"no {policy} model for {rover} in {TRAINED}")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    jobs = [(policy, rover, ground, args.seeds, args.grousers) for policy in args.policies
            for rover in args.rovers for ground in args.grounds]
    done: dict[tuple[str, str, str], dict[str, Any]] = {}
    with tqdm(total=len(jobs), desc="climb limit", unit="cell") as bar:
        if args.workers == 1:
            results = map(_cell, jobs)
        else:
            pool = multiprocessing.Pool(min(args.workers, len(jobs)))
            results = pool.imap_unordered(_cell, jobs)
        for cell in results:
            done[(cell["policy"], cell["rover"], cell["ground"])] = cell
            bar.update()
            tqdm.write(f"{cell['policy']}, {cell['rover']}, {cell['ground']}: "
                       f"{cell['tallest_cm']} cm")
        if args.workers != 1:
            pool.close()
            pool.join()
    # in the order asked, whatever finished first
    cells = [done[(label(job[0], job[4]), job[1], job[2])] for job in jobs]
    table = summary(cells, args.seeds)
    print(table, end="")
    result = {"seeds": args.seeds, "grid_cm": [100 * LOWEST, 100 * STEP, 100 * HIGHEST],
              "cells": cells}
    command = ["python", "baselines/climb_limit.py", *(sys.argv[1:] if argv is None else argv)]
    with RunFolder(args.out) as folder:
        (folder / "climb_limit.json").write_text(json.dumps(result, indent=1) + "\n")
        (folder / "summary.md").write_text(table)
        figure = plots.climb_limits(cells, args.seeds, folder / "climb_limit.png")
        (folder / "run.json").write_text(json.dumps(run_record(command, started), indent=2)
                                         + "\n")
    print(f"wrote {args.out}/summary.md, climb_limit.json, run.json and {figure.name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
