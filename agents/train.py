"""Train a learned wheel-speed policy with stable-baselines3 (PPO or SAC).

    python agents/train.py --algo ppo --env-id smac_gym/RockerBogie-v0 --out runs/ppo
    python agents/train.py --algo ppo --out runs/ppo \
        --resume runs/ppo/checkpoints/ppo_200000_steps.zip

Hyperparameters come from ``agents/hyperparams/<algo>.yml``, keyed by env id;
``--timesteps``, ``--n-envs`` and ``--seed`` override them.  Training courses
are drawn from the presets and ``random`` terrain at every reset (the
``env_kwargs.terrain`` list), from each env's seeded RNG.  With an
``imitation`` entry (PPO), the actor first imitates a teacher by DAgger
(`smac_gym.rl.imitation`) and PPO goes on from it, its first
``imitation.critic_warmup`` steps training the critic only.  PPO's rollouts
are collected in the env processes, each running the policy
(`smac_gym.rl.rollouts`).  The output folder receives::

    model.zip, vecnormalize.pkl   the final model and its observation statistics
    config.yml                    the resolved configuration
    run.json                      command line, versions, hardware, wall time, steps, fps
    evaluations.json              the evaluation callback's curve (paper's obstacles)
    imitation.json                the DAgger iterations, with an ``imitation`` entry
    checkpoints/                  periodic checkpoints (model + statistics), for --resume
    tb/                           TensorBoard logs (tensorboard --logdir <out>/tb)

`smac_gym.policies.learned.LearnedPolicy.load` (and ``baselines/evaluate.py --policies
ppo --model <out>``) loads the folder.  The recipe and its reasons: ``docs/training.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import sys
import time
from importlib import metadata
from pathlib import Path
from typing import Any

import torch
import yaml
from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback

from smac_gym.evaluation.summary import PAPER_SUITE, ROVERS
from smac_gym.policies.learned import ALGOS
from smac_gym.rl.imitation import imitate
from smac_gym.rl.models import algorithm
from smac_gym.rl.rollouts import RolloutPPO
from smac_gym.rl.training import (
    CourseEvalCallback,
    CriticWarmup,
    course_kwargs,
    load_hyperparams,
    make_env,
    make_vec_env,
    policy_kwargs,
)

ROOT = Path(__file__).resolve().parents[1]
HYPERPARAMS = ROOT / "agents" / "hyperparams"


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--algo", choices=list(ALGOS), default="ppo")
    parser.add_argument("--env-id", default=ROVERS["rocker_bogie"])
    parser.add_argument("--timesteps", type=int, help="env steps in all (default: the YAML's)")
    parser.add_argument("--n-envs", type=int, help="subprocess envs (default: the YAML's)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=None, help="output folder "
                        "(default: runs/<algo>_<rover>_seed<seed>)")
    parser.add_argument("--hyperparams", type=Path, help="YAML file (default: "
                        "agents/hyperparams/<algo>.yml)")
    parser.add_argument("--resume", type=Path, help="a checkpoint .zip to continue from; its "
                        "vecnormalize .pkl is found beside it")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--no-imitation", action="store_true", help="skip the YAML's imitation "
                        "phase (RL from a fresh policy)")
    args = parser.parse_args(argv)
    if args.out is None:
        rover = args.env_id.split("/")[-1].split("-")[0].lower()
        args.out = Path("runs") / f"{args.algo}_{rover}_seed{args.seed}"
    for name in ("timesteps", "n_envs"):
        value = getattr(args, name)
        if value is not None and value < 1:
            parser.error(f"--{name.replace('_', '-')} must be at least 1")
    if args.resume is not None and not args.resume.is_file():
        parser.error(f"--resume: no checkpoint {args.resume}")
    return args


def resolve_config(args: argparse.Namespace) -> dict[str, Any]:
    """The YAML's entry for the env id with the command line's overrides applied."""
    path = args.hyperparams or HYPERPARAMS / f"{args.algo}.yml"
    config = load_hyperparams(path, args.env_id, args.algo)
    if args.timesteps is not None:
        config["n_timesteps"] = args.timesteps
    if args.n_envs is not None:
        config["n_envs"] = args.n_envs
    if args.no_imitation:
        config.pop("imitation", None)
    config.setdefault("frame_stack", 1)
    config.setdefault("n_envs", 1)
    if args.algo == "sac" and config["frame_stack"] > 1:
        # off-policy SB3 stores VecNormalize's original observations in its replay buffer,
        # which sit below the frame stack here: unstacked, the wrong shape
        raise ValueError(f"{path}: frame_stack > 1 is not supported with SAC")
    shown = path.resolve()
    if shown.is_relative_to(ROOT):
        shown = shown.relative_to(ROOT)
    return {"algo": args.algo, "env_id": args.env_id, "seed": args.seed,
            "hyperparams_file": str(shown), **config}


def checkpoint_statistics(checkpoint: Path) -> Path:
    """The vecnormalize .pkl that CheckpointCallback saved with a checkpoint .zip."""
    match = re.fullmatch(r"(.*)_(\d+)_steps\.zip", checkpoint.name)
    if match is None:
        raise ValueError(f"{checkpoint} is not a checkpoint name <prefix>_<steps>_steps.zip")
    path = checkpoint.with_name(f"{match[1]}_vecnormalize_{match[2]}_steps.pkl")
    if not path.is_file():
        raise FileNotFoundError(f"no normalisation statistics {path} beside {checkpoint}")
    return path


def machine() -> str:
    """CPU model and core count, for the run record."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores"


def run_imitation(model: Any, config: dict[str, Any], out: Path) -> dict[str, Any]:
    """DAgger from the config's ``imitation.teacher`` into the model's actor, before RL.

    Runs in this process on one env of the training courses; writes
    ``imitation.json`` (one record per iteration) and returns a summary.
    """
    settings = {k: v for k, v in config["imitation"].items() if k != "critic_warmup"}
    if config.get("algo") != "ppo":
        raise ValueError("imitation is supported for PPO only")
    env = make_env(config["env_id"], **course_kwargs(config["env_kwargs"]))
    started = time.perf_counter()
    try:
        history = imitate(model, env, frame_stack=config["frame_stack"],
                          residual=config.get("residual"), verbose=1, **settings)
    finally:
        env.close()
    (out / "imitation.json").write_text(json.dumps(history, indent=1))
    return {"teacher": settings["teacher"], "iterations": len(history),
            "samples": history[-1]["samples"],
            "wall_time_s": round(time.perf_counter() - started, 1)}


def command_line(args: argparse.Namespace) -> list[str]:
    """The arguments this run was given (``main``'s argv, else the process's)."""
    argv = getattr(args, "argv", None)
    return list(sys.argv[1:] if argv is None else argv)


def train(args: argparse.Namespace) -> dict[str, Any]:
    """Train as configured; writes the output folder and returns the run record."""
    config = resolve_config(args)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.yml").write_text(yaml.safe_dump(config, sort_keys=False))
    torch.set_num_threads(1)  # the cores belong to the subprocess envs
    # the policy's Normal distribution checks its arguments at every step otherwise (~40 µs)
    torch.distributions.Distribution.set_default_validate_args(False)

    rollouts = args.algo == "ppo"  # PPO collects its rollouts in the env processes
    stats = checkpoint_statistics(args.resume) if args.resume else None
    env = make_vec_env(config["env_id"], config["n_envs"], args.seed, config["env_kwargs"],
                       config.get("normalize"), config["frame_stack"], vec_normalize=stats,
                       residual=config.get("residual"), rollouts=rollouts)
    algo = RolloutPPO if rollouts else algorithm(args.algo)
    if args.resume:
        model = algo.load(args.resume, env=env, device="cpu", tensorboard_log=str(out / "tb"))
    else:
        model = algo(config.get("policy", "MlpPolicy"), env, seed=args.seed, device="cpu",
                     policy_kwargs=policy_kwargs(config), tensorboard_log=str(out / "tb"),
                     verbose=0, **(config.get("algo_kwargs") or {}))
    imitation = None
    if config.get("imitation") and not args.resume:
        imitation = run_imitation(model, config, out)
    evaluation = config.get("eval") or {}
    callbacks = [CourseEvalCallback(
        config["env_id"], evaluation.get("courses", [c for c in PAPER_SUITE if c[1] == "high"]),
        evaluation.get("episodes", 2), evaluation.get("seed", 1000),
        max(evaluation.get("freq", 20_000), 1), config["frame_stack"], out / "evaluations.json",
        {k: v for k, v in config["env_kwargs"].items() if k not in ("terrain", "friction")},
        config.get("residual"), verbose=1)]
    warmup = (config.get("imitation") or {}).get("critic_warmup", 0)
    if warmup:
        callbacks.append(CriticWarmup(warmup))
    if config.get("checkpoint_freq"):
        callbacks.append(CheckpointCallback(
            max(config["checkpoint_freq"] // config["n_envs"], 1), str(out / "checkpoints"),
            name_prefix=args.algo, save_vecnormalize=True))

    started = time.perf_counter()
    done_before = model.num_timesteps
    remaining = max(config["n_timesteps"] - done_before, 0)
    model.learn(remaining, callback=CallbackList(callbacks), tb_log_name=args.algo,
                reset_num_timesteps=args.resume is None, progress_bar=not args.no_progress)
    wall = time.perf_counter() - started
    model.save(out / "model.zip")
    model.get_vec_normalize_env().save(str(out / "vecnormalize.pkl"))
    env.close()

    eval_time = callbacks[0].seconds
    steps = model.num_timesteps - done_before
    run = {
        "command": ["python", "agents/train.py", *command_line(args)],
        "timesteps": int(model.num_timesteps),
        "timesteps_this_run": int(steps),
        "resumed_from": str(args.resume) if args.resume else None,
        "wall_time_s": round(wall, 1),
        "evaluation_time_s": round(eval_time, 1),
        "imitation": imitation,
        "fps": round(steps / wall, 1),
        "fps_excluding_evaluation": round(steps / max(wall - eval_time, 1e-9), 1),
        "machine": machine(),
        "torch_threads": torch.get_num_threads(),
        "rollouts": "in the env processes" if rollouts else "SB3's loop",
        "versions": {name: metadata.version(name) for name in
                     ("smac_gym", "stable_baselines3", "torch", "gymnasium", "pybullet",
                      "numpy")},
        "python": platform.python_version(),
    }
    (out / "run.json").write_text(json.dumps(run, indent=2))
    final = callbacks[0].history[-1]
    print(f"{steps} steps in {wall:.0f} s ({run['fps']} steps/s, "
          f"{run['fps_excluding_evaluation']} without evaluations); final evaluation: "
          f"return {final['return']:.2f}, slip/m {final['slip_per_meter']:.3f}, "
          f"success {final['success_rate']:.0%}; wrote {out}")
    return run


def main(argv: list[str] | None = None) -> dict[str, Any]:
    args = parse_args(argv)
    args.argv = argv
    return train(args)


if __name__ == "__main__":
    main()
