"""Training throughput benchmark: PPO env steps per second, against the envs alone.

    python agents/bench_train.py                 # 20 480 steps per run, 2 repeats
    python agents/bench_train.py --steps 40960 --repeats 3 --json

Each repeat measures, one after the other:

- ``envs only``: the training vector env of ``agents/train.py`` (the same
  subprocess envs, courses and residual wrapper) stepped with zero actions
  (uniform speed) by a process that does nothing else, no learner: the
  ceiling of what training can reach on this machine at this minute;
- ``training``: a real ``agents/train.py`` run in a fresh process (the
  recipe's configuration, its rollouts collected in the env processes, the
  learner and the evaluation callback; without the imitation phase, which runs
  before RL in one process, ``--no-imitation``), written to a temporary
  folder.  Its figure is ``fps_excluding_evaluation`` (env steps over the
  training wall time less the evaluation callback's).

Training is reported as a fraction of the ceiling of its own repeat, which
takes the shared machine's drift out of the figure.  With ``--json`` the last
line printed is one JSON object.  Measurements: ``docs/performance.md``.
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

from smac_gym.evaluation.summary import ROVERS
from smac_gym.rl.training import load_hyperparams, make_vec_env

ROOT = Path(__file__).resolve().parents[1]
ENV_ID = ROVERS["rocker_bogie"]  # train.py's default
PPO_YML = ROOT / "agents" / "hyperparams" / "ppo.yml"


def training_run(steps: int, hyperparams: Path | None) -> dict[str, Any]:
    """One ``agents/train.py`` run of ``steps`` env steps; its run.json."""
    with tempfile.TemporaryDirectory() as folder:
        command = [sys.executable, str(ROOT / "agents" / "train.py"), "--timesteps", str(steps),
                   "--out", folder, "--no-progress", "--no-imitation"]
        if hyperparams is not None:
            command += ["--hyperparams", str(hyperparams)]
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL, cwd=ROOT)
        return json.loads((Path(folder) / "run.json").read_text())


def envs_only(steps: int, hyperparams: Path | None) -> float:
    """Env steps/s of train.py's vector env alone, stepped ``steps`` times with zero actions."""
    config = load_hyperparams(hyperparams or PPO_YML, ENV_ID)
    n_envs = config["n_envs"]
    venv = make_vec_env(ENV_ID, n_envs, 0, config["env_kwargs"],
                        residual=config.get("residual")).unwrapped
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
    """Alternate the ceiling and a training run; the figures of every repeat."""
    ceiling, training, machine = [], [], ""
    for repeat in range(repeats):
        ceiling.append(envs_only(steps, hyperparams))
        record = training_run(steps, hyperparams)
        training.append(record["fps_excluding_evaluation"])
        machine = record["machine"]
        print(f"repeat {repeat + 1}/{repeats}: envs only {ceiling[-1]}, training "
              f"{training[-1]} env steps/s ({training[-1] / ceiling[-1]:.2f} of the envs)",
              flush=True)
    fractions = [round(t / c, 3) for t, c in zip(training, ceiling, strict=True)]
    return {"steps_per_run": steps, "repeats": repeats, "machine": machine,
            "envs_only": ceiling, "training": training, "of_envs_only": fractions,
            "median_of_envs_only": round(statistics.median(fractions), 3)}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--steps", type=int, default=20480, help="env steps per run")
    parser.add_argument("--repeats", type=int, default=2, help="repeats of the pair")
    parser.add_argument("--hyperparams", type=Path, help="recipe (default: train.py's)")
    parser.add_argument("--json", action="store_true", help="print one JSON object last")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.repeats < 1:
        parser.error("--steps and --repeats must be at least 1")
    summary = run(args.steps, args.repeats, args.hyperparams)
    print(f"\nPPO training throughput, {summary['machine']}, {args.steps} steps per run")
    print("| repeat | envs only (env steps/s) | training (env steps/s) | fraction |")
    print("|---|---|---|---|")
    for k, (c, t, f) in enumerate(zip(summary["envs_only"], summary["training"],
                                      summary["of_envs_only"], strict=True)):
        print(f"| {k + 1} | {c} | {t} | {f} |")
    print(f"median fraction of the envs alone: {summary['median_of_envs_only']}")
    if args.json:
        print(json.dumps(summary))
    return summary


if __name__ == "__main__":
    main()
