"""Training throughput benchmark: PPO env steps per second, by how rollouts are collected.

    python agents/bench_train.py                 # 20 480 steps per run, 2 runs of each mode
    python agents/bench_train.py --steps 40960 --repeats 3 --json

Three modes: ``rollouts`` (train.py's default: each env process runs the
policy and collects its rollout itself, `smac_gym.rollouts`, the processes
left to the scheduler), ``rollouts_pinned`` (the same, each env on its own
CPU and the learner beside the last, ``--pin``) and ``lockstep`` (SB3's own
loop, the learner computing every step's actions, pinned and busy-waiting,
`smac_gym.vec_env`; ``--lockstep``, the default before 2026-12-16).  And,
before them in each repeat, the ceiling of the lockstep loop: ``envs only``,
the same vector env (pinned, busy-waiting) stepped with zero actions (uniform
speed) by a process that does nothing else, no learner.  Training's figures as
fractions of that ceiling measure the learner's cost apart from the machine's
speed of the day (rollouts in the env processes can pass it: their envs do
not wait for each other at every step).

Each run is a real ``agents/train.py`` run (the YAML's configuration, its
subprocess envs, learner and evaluation callback; without the imitation phase,
which runs before RL in one process, ``--no-imitation``) in a fresh process,
written to a temporary folder; the figure is its ``fps_excluding_evaluation`` (env
steps over the training wall time less the evaluation callback's, which in a
short run is mostly its evaluations at the start and the end).  The modes
alternate run by run, so a shared machine's drift falls on all of them;
compare them as ratios within one run of this script.  With ``--json`` the last line
printed is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from smac_gym.evaluation import ROVERS
from smac_gym.training import load_hyperparams, make_vec_env
from smac_gym.vec_env import cpu_plan, pinned

ROOT = Path(__file__).resolve().parents[1]
MODES = {"rollouts": [], "rollouts_pinned": ["--pin"], "lockstep": ["--lockstep"]}
ENV_ID = ROVERS["rocker_bogie"]  # train.py's default
PPO_YML = ROOT / "agents" / "hyperparams" / "ppo.yml"


def one_run(steps: int, extra: list[str], hyperparams: Path | None) -> dict[str, Any]:
    """One ``agents/train.py`` run of ``steps`` env steps; its run.json."""
    with tempfile.TemporaryDirectory() as folder:
        command = [sys.executable, str(ROOT / "agents" / "train.py"), "--timesteps", str(steps),
                   "--out", folder, "--no-progress", "--no-imitation", *extra]
        if hyperparams is not None:
            command += ["--hyperparams", str(hyperparams)]
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL, cwd=ROOT)
        return json.loads((Path(folder) / "run.json").read_text())


def envs_only(steps: int, hyperparams: Path | None) -> float:
    """Env steps/s of train.py's vector env alone, stepped ``steps`` times with zero actions."""
    config = load_hyperparams(hyperparams or PPO_YML, ENV_ID)
    n_envs = config["n_envs"]
    plan = cpu_plan(n_envs, pin=True) or {"envs": None, "learner": None}
    with pinned(plan["learner"]):
        venv = make_vec_env(ENV_ID, n_envs, 0, config["env_kwargs"],
                            residual=config.get("residual"), cpus=plan["envs"],
                            learner_cpu=plan["learner"]).unwrapped
        actions = np.zeros((n_envs, *venv.action_space.shape), venv.action_space.dtype)
        venv.reset()
        vector_steps = max(steps // n_envs, 1)
        start = time.perf_counter()
        for _ in range(vector_steps):
            venv.step(actions)
        elapsed = time.perf_counter() - start
        venv.close()
    return round(vector_steps * n_envs / elapsed, 1)


def run(steps: int, repeats: int, hyperparams: Path | None = None) -> dict[str, Any]:
    """Alternate the modes' runs; the figures per mode."""
    results: dict[str, list[dict[str, Any]]] = {mode: [] for mode in MODES}
    ceiling: list[float] = []
    for repeat in range(repeats):
        ceiling.append(envs_only(steps, hyperparams))
        print(f"run {repeat + 1}/{repeats} envs only: {ceiling[-1]} env steps/s", flush=True)
        for mode, extra in MODES.items():
            record = one_run(steps, extra, hyperparams)
            results[mode].append(record)
            print(f"run {repeat + 1}/{repeats} {mode}: {record['fps_excluding_evaluation']} "
                  "env steps/s", flush=True)
    summary: dict[str, Any] = {"steps_per_run": steps, "repeats": repeats,
                               "machine": results["lockstep"][0]["machine"]}
    for mode, records in results.items():
        summary[mode] = {
            "fps_excluding_evaluation": [r["fps_excluding_evaluation"] for r in records],
            "cpu_pinning": records[0]["cpu_pinning"],
            "busy_wait": records[0]["busy_wait"],
            "rollouts": records[0]["rollouts"],
        }
    medians = {mode: statistics.median(summary[mode]["fps_excluding_evaluation"])
               for mode in MODES}
    summary["over_lockstep"] = {mode: round(medians[mode] / medians["lockstep"], 3)
                                for mode in MODES if mode != "lockstep"}
    summary["envs_only"] = {"env_steps_per_s": ceiling}
    summary["of_envs_only"] = {mode: round(medians[mode] / statistics.median(ceiling), 3)
                               for mode in MODES}
    return summary


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=20480, help="env steps per run")
    parser.add_argument("--repeats", type=int, default=2, help="runs of each mode")
    parser.add_argument("--hyperparams", type=Path, help="YAML file (default: train.py's)")
    parser.add_argument("--json", action="store_true", help="print one JSON object last")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.repeats < 1:
        parser.error("--steps and --repeats must be at least 1")
    summary = run(args.steps, args.repeats, args.hyperparams)
    print(f"\nPPO training throughput, {summary['machine']}, {args.steps} steps per run")
    print("| mode | env steps/s (without evaluations), per run | median |")
    print("|---|---|---|")
    rows = {mode: summary[mode]["fps_excluding_evaluation"] for mode in MODES}
    rows["envs only (no learner)"] = summary["envs_only"]["env_steps_per_s"]
    for name, fps in rows.items():
        print(f"| {name} | {', '.join(map(str, fps))} | {round(statistics.median(fps), 1)} |")
    print("medians over lockstep's: " + ", ".join(f"{mode} {ratio}" for mode, ratio
                                                  in summary["over_lockstep"].items()))
    print("medians over envs only's: " + ", ".join(f"{mode} {ratio}" for mode, ratio
                                                   in summary["of_envs_only"].items()))
    if args.json:
        print(json.dumps(summary))
    return summary


if __name__ == "__main__":
    main()
