"""Train one recipe with several seeds, evaluate every seed's model, and aggregate.

    python agents/sweep.py --seeds 0 1 2 --out runs/ppo_seeds
    python agents/sweep.py --seeds 0 1 2 3 4 --backend ray --address auto --out runs/ppo_seeds

Each seed is one ``agents/train.py`` run (``--out <out>/seed_<s>``; the recipe's
options ``--algo``, ``--env-id``, ``--timesteps``, ``--n-envs``, ``--hyperparams``
and ``--no-imitation`` are passed on), then its final model is evaluated on
``--courses`` (default: the paper's indoor obstacles at high friction) over
``--episodes`` seeds (1000, 1001, …: never trained on), beside the classical
``--references`` (default SMAC and the oracle) on the same episodes.  With
``--backend ray`` every training is a Ray task holding as many CPUs as the
recipe has envs, and every evaluation a one-CPU task (``--address`` for a
running cluster, else a local Ray with this machine's cores); ``local`` runs
them one after another here.

``--evaluate-only`` trains nothing and evaluates the models already in the
seed folders (another course list, more episodes).

Writes into ``--out``: the seed folders, ``sweep.json`` (per seed and course the
slip per metre, return and success rate, and across seeds their interquartile mean with a
stratified bootstrap 95 % CI, Agarwal et al. 2021), ``summary.md`` (the table),
``learning_curves.png`` (the evaluation callback's curves, median and range
across seeds) and ``run.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from smac_gym.evaluation import metrics  # noqa: E402
from smac_gym.evaluation.docs import run_record  # noqa: E402
from smac_gym.evaluation.run_folder import RunFolder  # noqa: E402
from smac_gym.evaluation.summary import ROVERS, run_seeds  # noqa: E402
from smac_gym.policies.learned import ALGOS  # noqa: E402

TRAIN = Path(__file__).resolve().parent / "train.py"
#: The evaluation's first episode seed (training and its callback never use these).
EVAL_SEED = 1000
#: The classical references evaluated beside the learned seeds (``--references``'s default).
REFERENCES = ("smac", "oracle")
#: The per-seed scores (key, label, digits); the learning curves draw the first two.
SCORES = (("slip_per_meter", "slip per m", 4), ("mean_reward", "return", 2),
          ("success_rate", "success", 2))


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", required=True, help="training seeds")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--algo", choices=list(ALGOS), default="ppo")
    parser.add_argument("--env-id", default=ROVERS["rocker_bogie"])
    parser.add_argument("--timesteps", type=int)
    parser.add_argument("--n-envs", type=int)
    parser.add_argument("--hyperparams", type=Path)
    parser.add_argument("--no-imitation", action="store_true")
    parser.add_argument("--courses", nargs="+", default=["step:high", "hill:high",
                                                         "smooth_step:high"],
                        help="terrain:friction pairs of the evaluation")
    parser.add_argument("--episodes", type=int, default=12, help="evaluation episodes per course")
    parser.add_argument("--references", nargs="*", choices=("uniform", "smac", "oracle"),
                        default=list(REFERENCES),
                        help="classical policies evaluated beside the seeds (none: no option "
                             "values)")
    parser.add_argument("--backend", choices=("local", "ray"), default="local")
    parser.add_argument("--address", help="with --backend ray: a running cluster's address")
    parser.add_argument("--evaluate-only", action="store_true",
                        help="train nothing: evaluate the models already in --out/seed_<s>")
    args = parser.parse_args(argv)
    if len(set(args.seeds)) != len(args.seeds):
        parser.error("--seeds: each seed once")
    if args.env_id not in ROVERS.values():
        parser.error(f"--env-id: one of {', '.join(ROVERS.values())}")
    if args.address is not None and args.backend != "ray":
        parser.error("--address needs --backend ray")
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    if args.evaluate_only:
        missing = [str(args.out / f"seed_{s}" / "model.zip") for s in args.seeds
                   if not (args.out / f"seed_{s}" / "model.zip").is_file()]
        if missing:
            parser.error(f"--evaluate-only: no trained model at {', '.join(missing)}")
    args.references = list(dict.fromkeys(args.references))  # each once
    args.courses = [tuple(c.split(":")) for c in args.courses]
    if any(len(c) != 2 for c in args.courses):
        parser.error("--courses: terrain:friction pairs, e.g. step:high")
    return args


def train_command(args: argparse.Namespace, seed: int) -> list[str]:
    """The ``agents/train.py`` command line of one seed."""
    command = [sys.executable, str(TRAIN), "--algo", args.algo, "--env-id", args.env_id,
               "--seed", str(seed), "--out", str(args.out / f"seed_{seed}"), "--no-progress"]
    for option in ("timesteps", "n_envs", "hyperparams"):
        if getattr(args, option) is not None:
            command += [f"--{option.replace('_', '-')}", str(getattr(args, option))]
    return command + (["--no-imitation"] if args.no_imitation else [])


def train_seed(command: list[str]) -> tuple[int, str]:
    """Run one training; its exit status and the end of its output."""
    result = subprocess.run(command, capture_output=True, text=True)
    return result.returncode, (result.stdout + result.stderr)[-2000:]


def evaluate_seed(policy: str, course: tuple[str, str], episodes: int, rover: str,
                  model: str | None) -> dict[str, float]:
    """Mean slip per metre and return of one policy on one course over the evaluation seeds."""
    results, _ = run_seeds(policy, *course, range(EVAL_SEED, EVAL_SEED + episodes), rover=rover,
                           model=model)
    return {key: float(np.mean([r[key] for r in results])) for key, _, _ in SCORES}


def n_envs(args: argparse.Namespace) -> int:
    """The envs (CPUs) one training uses: --n-envs or the recipe's."""
    if args.n_envs is not None:
        return args.n_envs
    from smac_gym.rl.training import load_hyperparams

    path = args.hyperparams or TRAIN.parent / "hyperparams" / f"{args.algo}.yml"
    return int(load_hyperparams(path, args.env_id, args.algo).get("n_envs", 1))


def run_all(args: argparse.Namespace) -> tuple[dict[int, tuple[int, str]], dict[tuple, Any]]:
    """Train every seed, then evaluate every seed's model and the references."""
    rover = next(name for name, env_id in ROVERS.items() if env_id == args.env_id)
    commands = ({} if args.evaluate_only  # the models are there (parse_args checked)
                else {seed: train_command(args, seed) for seed in args.seeds})
    before = {seed: (0, "") for seed in args.seeds if seed not in commands}
    jobs = [(seed, course) for seed in args.seeds for course in args.courses]
    jobs += [(name, course) for name in args.references for course in args.courses]

    def evaluation(job: tuple) -> tuple:
        who, course = job
        if isinstance(who, int):
            return (args.algo, course, args.episodes, rover, str(args.out / f"seed_{who}"))
        return (who, course, args.episodes, rover, None)

    if args.backend == "local":
        trained = {**before, **{seed: train_seed(command) for seed, command in commands.items()}}
        return trained, {job: evaluate_seed(*evaluation(job)) for job in jobs
                         if not isinstance(job[0], int) or trained[job[0]][0] == 0}
    import ray  # the ray extra

    ray.init(**({"address": args.address} if args.address
                else {"address": "local", "num_cpus": os.cpu_count()}),
             include_dashboard=False, log_to_driver=False, configure_logging=False)
    try:
        train_task = ray.remote(num_cpus=n_envs(args), max_retries=0)(train_seed)
        refs = {seed: train_task.remote(command) for seed, command in commands.items()}
        trained = {**before, **dict(zip(refs, ray.get(list(refs.values())), strict=True))}
        eval_task = ray.remote(num_cpus=1, max_retries=0)(evaluate_seed)
        jobs = [job for job in jobs if not isinstance(job[0], int) or trained[job[0]][0] == 0]
        scores = dict(zip(jobs, ray.get([eval_task.remote(*evaluation(job)) for job in jobs]),
                          strict=True))
    finally:
        ray.shutdown()
    return trained, scores


def aggregate(args: argparse.Namespace, scores: dict[tuple, Any], seeds: list[int]
              ) -> dict[str, Any]:
    """Per seed and course, and across seeds: IQM and stratified bootstrap 95 % CI."""
    names = [f"{c[0]}/{c[1]}" for c in args.courses]
    result: dict[str, Any] = {"seeds": seeds, "courses": names, "per_seed": {}, "across_seeds": {},
                              "references": {}}
    for seed in seeds:
        result["per_seed"][str(seed)] = {n: scores[(seed, c)] for n, c in
                                         zip(names, args.courses, strict=True)}
    for name in args.references:
        result["references"][name] = {n: scores[(name, c)] for n, c in
                                      zip(names, args.courses, strict=True)}
    for key, _, _ in SCORES:
        table = np.array([[scores[(seed, c)][key] for c in args.courses] for seed in seeds])
        per_course = {}
        for n, column in zip(names, table.T, strict=True):
            low, high = metrics.stratified_bootstrap_ci(column)
            per_course[n] = {"iqm": metrics.iqm(column), "ci95": [low, high],
                             "min": float(column.min()), "max": float(column.max())}
        low, high = metrics.stratified_bootstrap_ci(table)
        result["across_seeds"][key] = {"courses": per_course, "all": {
            "iqm": metrics.iqm(table), "ci95": [low, high]}}
    return result


def summary(result: dict[str, Any], algo: str) -> str:
    """The table: per course, each seed, the IQM across seeds with its CI, and the references."""
    seeds, references = result["seeds"], list(result["references"])
    header = ("| course | metric | " + " | ".join(f"seed {s}" for s in seeds)
              + f" | {algo} IQM [95 % CI] |" + "".join(f" {r} |" for r in references))
    lines = [header, "|---" * (3 + len(seeds) + len(references)) + "|"]
    for course in result["courses"]:
        for key, label, digits in SCORES:
            cells = [f"{result['per_seed'][str(s)][course][key]:.{digits}f}" for s in seeds]
            agg = result["across_seeds"][key]["courses"][course]
            low, high = agg["ci95"]
            refs = [f"{result['references'][r][course][key]:.{digits}f}" for r in references]
            iqm = f"{agg['iqm']:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"
            lines.append("| " + " | ".join([course, label, *cells, iqm, *refs]) + " |")
    return "\n".join(lines) + "\n"


def plot_curves(out: Path, seeds: list[int], path: Path) -> Path:
    """The evaluation callback's curves of every seed: median and range across seeds."""
    histories = [json.loads((out / f"seed_{s}" / "evaluations.json").read_text()) for s in seeds]
    courses = list(histories[0][-1]["courses"])
    fig, axes = plt.subplots(2, len(courses), figsize=(4.2 * len(courses), 5.6), squeeze=False,
                             sharex=True)
    for column, course in enumerate(courses):
        for row, (key, label, _) in enumerate(SCORES[:2]):
            metric = "return" if key == "mean_reward" else key
            length = min(len(h) for h in histories)
            steps = np.array([e["timesteps"] for e in histories[0][:length]])
            values = np.array([[e["courses"][course][metric] for e in h[:length]]
                               for h in histories])
            ax = axes[row, column]
            ax.fill_between(steps, values.min(0), values.max(0), alpha=0.3, label="range")
            ax.plot(steps, np.median(values, 0), color="k", label="median")
            ax.set_ylabel(label if column == 0 else "")
            if key == "slip_per_meter" and (values > 0).all():
                ax.set_yscale("log")  # the slopes' slips are a hundredth of the step's
            if row == 0:
                ax.set_title(course)
            else:
                ax.set_xlabel("env steps")
    axes[0, -1].legend(fontsize=8)
    fig.suptitle(f"Evaluation callback across {len(seeds)} training seeds")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    started = time.perf_counter()
    args.out.mkdir(parents=True, exist_ok=True)
    trained, scores = run_all(args)
    failed = {seed: tail for seed, (status, tail) in trained.items() if status != 0}
    for seed, tail in failed.items():
        print(f"sweep.py: training seed {seed} failed:\n{tail}", file=sys.stderr)
    seeds = [seed for seed in args.seeds if seed not in failed]
    if not seeds:
        return 1
    result = aggregate(args, scores, seeds)
    table = summary(result, args.algo)
    with RunFolder(args.out) as folder:  # the seeds' training folders stay as they are
        (folder / "sweep.json").write_text(json.dumps(result, indent=1) + "\n")
        (folder / "summary.md").write_text(table)
        plot_curves(args.out, seeds, folder / "learning_curves.png")
        record = run_record([Path(sys.executable).name, *(sys.argv if argv is None else
                                                           ["agents/sweep.py", *argv])], started)
        (folder / "run.json").write_text(json.dumps({**record, "backend": args.backend,
                                                     "failed_seeds": sorted(failed)}, indent=2))
    print(table)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
