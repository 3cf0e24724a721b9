"""The learning curve of a training run against uniform speed, SMAC and the oracle.

    python agents/plot_curve.py agents/trained/ppo_rocker_bogie --out docs/learning_curve.png

Reads ``evaluations.json`` (written by the evaluation callback of
``agents/train.py``) and ``config.yml`` from the run folder, runs the
classical policies on the same courses with the same seeds (cached in
``<run>/baselines.json``), and plots, per course, the evaluation return and the
slip per metre against env steps with the classical policies as horizontal lines.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import smac_gym  # noqa: E402,F401
from smac_gym.evaluation.episode import run_episode  # noqa: E402
from smac_gym.policies.learned import load_config  # noqa: E402
from smac_gym.policies.registry import POLICIES, learned_name  # noqa: E402

COLOURS = {"uniform": "tab:gray", "smac": "tab:orange", "oracle": "tab:blue"}
METRICS = (("return", "mean_reward", "return"), ("slip_per_meter", "slip_per_meter",
                                                  "slip per m"))


def baselines(run: Path, config: dict[str, Any]) -> dict[str, dict[str, dict[str, float]]]:
    """Mean return and slip per metre of each classical policy per eval course (cached)."""
    evaluation = config["eval"]
    setting = {"courses": evaluation["courses"], "episodes": evaluation["episodes"],
               "seed": evaluation["seed"], "env_id": config["env_id"]}
    cache = run / "baselines.json"
    if cache.is_file():
        stored = json.loads(cache.read_text())
        if stored.get("key") == setting:
            return stored["values"]
    extra = {k: v for k, v in config["env_kwargs"].items() if k not in ("terrain", "friction")}
    values: dict[str, dict[str, dict[str, float]]] = {}
    for terrain, friction in evaluation["courses"]:
        env = gym.make(config["env_id"], terrain=terrain, friction=friction, **extra)
        course = values[f"{terrain}/{friction}"] = {}
        for name, policy_class in POLICIES.items():
            policy = policy_class(env)
            results = [run_episode(env, policy, evaluation["seed"] + k)
                       for k in range(evaluation["episodes"])]
            course[name] = {metric: float(np.mean([r[key] for r in results]))
                            for metric, key, _ in METRICS}
        env.close()
    cache.write_text(json.dumps({"key": setting, "values": values}, indent=1))
    return values


def plot(run: Path, out: Path) -> Path:
    """Write the learning-curve figure of ``run`` to ``out``."""
    config = load_config(run)
    history = json.loads((run / "evaluations.json").read_text())
    reference = baselines(run, config)
    courses = list(reference)
    steps = np.array([entry["timesteps"] for entry in history])
    learner = learned_name(config).upper()
    fig, axes = plt.subplots(2, len(courses), figsize=(4.2 * len(courses), 5.8), squeeze=False,
                             sharex=True)
    for column, course in enumerate(courses):
        for row, (metric, _, label) in enumerate(METRICS):
            ax = axes[row, column]
            values = [entry["courses"][course][metric] for entry in history]
            ax.plot(steps, values, color="k", marker=".", label=learner)
            for name, colour in COLOURS.items():
                ax.axhline(reference[course][name][metric], color=colour, ls="--", label=name)
            if metric == "slip_per_meter":
                ax.set_yscale("log")
                ax.set_xlabel("env steps")
            else:
                ax.set_title(course)
            if column == 0:
                ax.set_ylabel(label)
    axes[0, -1].legend(fontsize=8)
    seeds = config["eval"]
    start = ""
    if config.get("imitation") and (run / "imitation.json").is_file():
        imitation = json.loads((run / "imitation.json").read_text())
        start = (f"\nstep 0: after imitating the {config['imitation']['teacher']} "
                 f"(DAgger, {len(imitation)} iterations, {imitation[-1]['samples']} states)")
    fig.suptitle(f"{learner} on {config['env_id']}: evaluation every "
                 f"{seeds['freq']} steps, seeds {seeds['seed']}–"
                 f"{seeds['seed'] + seeds['episodes'] - 1}, deterministic{start}", fontsize=10)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("run", type=Path, help="a folder written by agents/train.py")
    parser.add_argument("--out", type=Path, help="PNG (default: <run>/learning_curve.png)")
    args = parser.parse_args(argv)
    print(f"wrote {plot(args.run, args.out or args.run / 'learning_curve.png')}")


if __name__ == "__main__":
    main()
