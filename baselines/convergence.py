"""Convergence study of the contact physics: do the figures stay put as the solver refines?

    python baselines/convergence.py                       # writes runs/convergence
    python baselines/convergence.py --out docs/convergence
    python baselines/convergence.py --configs 240/20 240/100 --reference 960/400 --seeds 2

Every policy (uniform speed, SMAC, the oracle) drives every course of the paper's
suite (rigid and sand) with both rovers, over ``--seeds`` seeds, once per physics
configuration ``RATE/ITERATIONS`` (``gym.make(..., sim_hz=RATE,
solver_iterations=ITERATIONS)``) and once at ``--reference``, which must be at
least four times finer than every configuration in both.  For each configuration,
course, policy and rover it reports the slip and energy per metre, their deviation
from the reference, and whether that lies within the tolerance: 5 % of the
reference's mean or the 95 % confidence interval of the difference of the two
means (the two half-widths added in quadrature), whichever is wider.  The cost of
a configuration is its mean wall time per env step, measured in this run (compare
configurations as ratios: the workers share the machine; ``python -m
smac_gym.bench`` measures the default's step against another's, alternated).

Writes to ``--out``: ``episodes.csv`` (every episode), ``summary.csv`` (every
configuration × course × policy × rover: means, CIs, deviations, within),
``summary.md`` (the table: deviation from the reference per cell and
configuration, ✗ past the tolerance), ``run.json`` (command, configurations,
versions, wall time) and ``convergence.png`` (each metric's deviation against the
cost of an env step).  The method and the reading: ``docs/environment.md``.
"""

from __future__ import annotations

import argparse
import csv
import json
import multiprocessing
import os
import platform
import sys
import time
from importlib import metadata
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import smac_gym  # noqa: F401  (registers the environments)
from smac_gym.evaluation import metrics
from smac_gym.evaluation.episode import run_episode
from smac_gym.evaluation.run_folder import RunFolder
from smac_gym.evaluation.summary import PAPER_SUITE, ROVERS, episode_cost
from smac_gym.policies.registry import make_policy
from smac_gym.rover.ground import GROUND_PRESETS
from smac_gym.rover.sim import SIM_HZ, SOLVER_ITERATIONS

#: The configurations studied by default, (physics rate Hz, solver iterations).
CONFIGS = ((240, 20), (480, 10), (480, 20))
#: The reference: four times the default's rate and iterations.
REFERENCE = (1920, 80)
#: The metrics compared, and the relative tolerance.
COMPARED = ("slip_per_meter", "energy_per_meter")
TOLERANCE = 0.05

Config = tuple[int, int]
Task = tuple[Config, str, str, str, str, int]  # config, rover, terrain, friction, policy, seed


def config(text: str) -> Config:
    """``RATE/ITERATIONS`` (e.g. ``240/100``) as a pair of ints."""
    try:
        rate, iterations = (int(part) for part in text.split("/"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected RATE/ITERATIONS, e.g. 240/100") from None
    if rate < 20 or rate % 20 or iterations < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: the rate must be a multiple of the 20 Hz "
                                         "control rate, the iterations at least 1")
    return rate, iterations


def label(c: Config) -> str:
    return f"{c[0]}/{c[1]}"


class StepCounter(gym.Wrapper):
    """Counts the env steps taken through it (for the wall time per step)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.steps = 0

    def step(self, action: Any) -> Any:
        self.steps += 1
        return super().step(action)


def run_one(task: Task) -> dict[str, Any]:
    """One episode of the study, with its wall time per env step."""
    (rate, iterations), rover, terrain, friction, policy, seed = task
    env = gym.make(ROVERS[rover], terrain=terrain, friction=friction, sim_hz=rate,
                   solver_iterations=iterations)
    agent = make_policy(policy, env)
    counted = StepCounter(env)
    started = time.perf_counter()
    result = run_episode(counted, agent, seed)
    wall = time.perf_counter() - started
    steps = counted.steps
    env.close()
    return {"config": label((rate, iterations)), "rover": rover, "terrain": terrain,
            "friction": friction, "policy": policy, "seed": seed,
            "slip_per_meter": result["slip_per_meter"],
            "energy_per_meter": result["energy_per_meter"],
            "success_rate": result["success_rate"], "env_steps": steps,
            "step_ms": 1e3 * wall / max(steps, 1)}


def expected_cost(task: Task) -> float:
    """A task's relative cost for ordering and the progress bar: physics steps times
    (a fixed part plus the solver's iterations), times its ground's `episode_cost`."""
    (rate, iterations), _, _, friction, _, _ = task
    return rate * (40 + iterations) * episode_cost(friction)


def summarize(episodes: list[dict[str, Any]], reference: str) -> list[dict[str, Any]]:
    """Per configuration, rover, course and policy: means, CIs and the deviation from
    the reference with its tolerance."""
    cells: dict[tuple, list[dict[str, Any]]] = {}
    for e in episodes:
        cells.setdefault((e["config"], e["rover"], e["terrain"], e["friction"], e["policy"]),
                         []).append(e)
    rows = []
    for (cfg, *cell), group in cells.items():
        row: dict[str, Any] = dict(zip(("config", "rover", "terrain", "friction", "policy"),
                                       (cfg, *cell), strict=True))
        row["episodes"] = len(group)
        row["step_ms"] = float(np.mean([e["step_ms"] for e in group]))
        row["success_rate"] = float(np.mean([e["success_rate"] for e in group]))
        ref = cells[(reference, *cell)]
        for m in COMPARED:
            values, ref_values = [e[m] for e in group], [e[m] for e in ref]
            row[m], row[f"{m}_ci95"] = float(np.mean(values)), metrics.ci95(values)
            row[f"{m}_deviation"], row[f"{m}_within"] = metrics.deviation(values, ref_values,
                                                                           TOLERANCE)
        rows.append(row)
    return rows


def table(rows: list[dict[str, Any]], configs: list[str], reference: str) -> str:
    """Markdown: per rover, course and policy, each configuration's deviation of slip and
    energy per metre from the reference (✗ past the tolerance), and the reference's values."""
    by = {(r["config"], r["rover"], r["terrain"], r["friction"], r["policy"]): r for r in rows}
    cells = sorted({k[1:] for k in by}, key=lambda k: (k[0], k[2], k[1], k[3]))
    head = "| rover | course | policy | " + " | ".join(
        f"{c} slip | {c} energy" for c in configs) + f" | {reference} slip per m | " \
        f"{reference} energy per m (J) |"
    lines = [head, "|---" * (3 + 2 * len(configs) + 2) + "|"]

    def dev(row: dict[str, Any], m: str) -> str:
        mark = "" if row[f"{m}_within"] else " ✗"
        return f"{100 * row[f'{m}_deviation']:+.1f} %{mark}"

    for rover, terrain, friction, policy in cells:
        ref = by[(reference, rover, terrain, friction, policy)]
        parts = [dev(by[(c, rover, terrain, friction, policy)], m) for c in configs
                 for m in COMPARED]
        lines.append(f"| {rover} | {terrain}/{friction} | {policy} | " + " | ".join(parts) +
                     f" | {ref['slip_per_meter']:.4f} ± {ref['slip_per_meter_ci95']:.4f} | "
                     f"{ref['energy_per_meter']:.1f} ± {ref['energy_per_meter_ci95']:.1f} |")
    lines += ["", "| configuration | env step (ms) | cells within tolerance (slip, energy) | "
              "largest deviation (slip, energy) |", "|---|---|---|---|"]
    for c in [*configs, reference]:
        mine = [r for r in rows if r["config"] == c]
        within = [sum(r[f"{m}_within"] for r in mine) for m in COMPARED]
        worst = [max(abs(r[f"{m}_deviation"]) for r in mine) for m in COMPARED]
        lines.append(f"| {c} | {np.mean([r['step_ms'] for r in mine]):.2f} | "
                     f"{within[0]}/{len(mine)}, {within[1]}/{len(mine)} | "
                     f"{100 * worst[0]:.1f} %, {100 * worst[1]:.1f} % |")
    return "\n".join(lines)


def table_from_episodes(folder: Path) -> str:
    """`table` of a run folder's ``episodes.csv``, summarized again with its ``run.json``'s
    configurations and reference: the folder's ``summary.md`` follows from its episodes."""
    run = json.loads((folder / "run.json").read_text())
    with open(folder / "episodes.csv", newline="") as f:
        episodes = [{k: v if k in ("config", "rover", "terrain", "friction", "policy") else
                     float(v) for k, v in row.items()} for row in csv.DictReader(f)]
    return table(summarize(episodes, run["reference"]), run["configs"], run["reference"])


def plot(rows: list[dict[str, Any]], configs: list[str], out: Path) -> Path:
    """Each metric's deviation from the reference (every cell a dot, the median a line)
    against the configuration's cost per env step."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(COMPARED), figsize=(11, 4.2), sharey=True)
    costs = [float(np.mean([r["step_ms"] for r in rows if r["config"] == c])) for c in configs]
    for ax, m in zip(axes, COMPARED, strict=True):
        colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        for c, colour in zip(configs, colours[: len(configs)], strict=True):
            mine = [r for r in rows if r["config"] == c]
            cost = float(np.mean([r["step_ms"] for r in mine]))
            devs = [100 * abs(r[f"{m}_deviation"]) for r in mine]
            for soil, marker in ((False, "o"), (True, "^")):
                some = [d for r, d in zip(mine, devs, strict=True)
                        if (GROUND_PRESETS[r["friction"]].soil is not None) == soil]
                ax.scatter([cost] * len(some), some, s=14, alpha=0.5, color=colour,
                           marker=marker, label=("soil" if soil else "rigid")
                           if c == configs[0] else None)
            ax.plot([cost * 0.97, cost * 1.03], [np.median(devs)] * 2, "k-", lw=2)
            ax.annotate(c, (cost, max(devs)), textcoords="offset points", xytext=(3, 3),
                        fontsize=8)
        ax.axhline(100 * TOLERANCE, color="grey", ls="--", lw=1,
                   label="5 %" if m == COMPARED[0] else None)
        ax.set_xscale("log")
        ax.set_xlim(min(costs) / 1.3, max(costs) * 1.3)
        ax.set_yscale("symlog", linthresh=1.0)
        ax.set_xlabel("wall time per env step (ms)")
        ax.set_title(m.replace("_", " ") + ": |deviation| from the reference")
    axes[0].set_ylabel("% (each rover × course × policy; bar: median)")
    axes[0].legend(loc="upper right")
    fig.tight_layout()
    path = out / "convergence.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--configs", nargs="+", type=config,
                        default=[label(c) for c in CONFIGS], help="RATE/ITERATIONS studied")
    parser.add_argument("--reference", type=config, default=label(REFERENCE),
                        help="RATE/ITERATIONS of the reference")
    parser.add_argument("--rovers", nargs="+", default=list(ROVERS), choices=list(ROVERS))
    parser.add_argument("--policies", nargs="+", default=["uniform", "smac", "oracle"])
    parser.add_argument("--courses", nargs="+", default=[f"{t}/{f}" for t, f in PAPER_SUITE],
                        help="TERRAIN/FRICTION pairs")
    parser.add_argument("--seeds", type=int, default=3, help="seeds 0 … N-1 per cell")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--out", type=Path, default=Path("runs/convergence"))
    args = parser.parse_args(argv)
    args.configs = [c if isinstance(c, tuple) else config(c) for c in args.configs]
    args.reference = args.reference if isinstance(args.reference, tuple) else config(
        args.reference)
    coarse = [label(c) for c in args.configs
              if args.reference[0] < 4 * c[0] or args.reference[1] < 4 * c[1]]
    if coarse:
        parser.error(f"--reference {label(args.reference)} is not 4x finer in rate and "
                     f"iterations than {', '.join(coarse)}")
    if args.seeds < 2 or args.workers < 1:
        parser.error("--seeds must be at least 2 (a CI needs two), --workers at least 1")
    args.courses = [tuple(c.split("/")) for c in args.courses]
    return args


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    configs = [*args.configs, args.reference]
    tasks: list[Task] = [(c, rover, terrain, friction, policy, seed) for c in configs
                         for rover in args.rovers for terrain, friction in args.courses
                         for policy in args.policies for seed in range(args.seeds)]
    tasks.sort(key=expected_cost, reverse=True)  # the long ones first: the pool ends together
    started = time.perf_counter()
    episodes = []
    with tqdm(total=sum(map(expected_cost, tasks)), desc="study", unit="cost",
              bar_format="{l_bar}{bar}| {percentage:3.0f}% [{elapsed}<{remaining}]") as bar, \
            multiprocessing.Pool(min(args.workers, len(tasks))) as pool:
        for task, episode in zip(tasks, pool.imap(run_one, tasks), strict=True):
            episodes.append(episode)
            bar.update(expected_cost(task))
    reference = label(args.reference)
    rows = summarize(episodes, reference)
    studied = [label(c) for c in args.configs]
    run = {"command": [sys.executable, *sys.argv] if argv is None else ["convergence.py", *argv],
           "configs": studied, "reference": reference,
           "default": label((int(SIM_HZ), SOLVER_ITERATIONS)), "seeds": args.seeds,
           "tolerance": TOLERANCE, "wall_time_s": round(time.perf_counter() - started, 1),
           "workers": args.workers,
           "versions": {n: metadata.version(n) for n in ("smac_gym", "pybullet", "numpy")},
           "python": platform.python_version(),
           "machine": f"{platform.machine()}, {os.cpu_count()} cores"}
    with RunFolder(args.out) as folder:
        with open(folder / "episodes.csv", "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(episodes[0]))
            writer.writeheader()
            writer.writerows(sorted(episodes, key=lambda e: tuple(str(v) for v in e.values())))
        with open(folder / "summary.csv", "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        text = table(rows, studied, reference)
        (folder / "summary.md").write_text(text + "\n")
        plot(rows, studied, folder)
        (folder / "run.json").write_text(json.dumps(run, indent=2))
    print(text)
    print(f"\nwrote {args.out}/episodes.csv, summary.csv, summary.md, convergence.png, run.json "
          f"({run['wall_time_s']} s)")


if __name__ == "__main__":
    main()
