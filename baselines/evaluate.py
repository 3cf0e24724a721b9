"""Baseline evaluation: policies × terrains × frictions × seeds, as a table.

    python baselines/evaluate.py --policies uniform smac oracle --terrains step hill --episodes 10

Metrics (see `smac_gym.metrics`): success rate, slip per metre, energy per
metre, mean return, and for SMAC the terrain-profile and localization RMSE (cm);
mean ± 95 % confidence interval over the seeds.  JSON/CSV outputs, worker
processes and the paper's figures come with the evaluation issue.
"""

from __future__ import annotations

import argparse

from tqdm import tqdm

import smac_gym  # noqa: F401  (registers the environments)
from smac_gym.evaluation import POLICIES, evaluate, format_table
from smac_gym.ground import GROUND_PRESETS
from smac_gym.terrain import PRESETS


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--policies", nargs="+", default=["uniform", "smac", "oracle"],
                        help=f"policies, from: {', '.join(POLICIES)}")
    parser.add_argument("--terrains", nargs="+", default=["step", "hill", "smooth_step"],
                        help=f"courses, from: {', '.join(PRESETS)}")
    parser.add_argument("--frictions", nargs="+", default=["high"],
                        help=f"grounds, from: {', '.join(GROUND_PRESETS)}")
    parser.add_argument("--episodes", type=int, default=3, help="seeds per combination")
    parser.add_argument("--seed", type=int, default=0, help="first seed")
    args = parser.parse_args(argv)
    for kind, names, valid in (("policy", args.policies, POLICIES), ("terrain", args.terrains,
                               PRESETS), ("friction", args.frictions, GROUND_PRESETS)):
        for name in names:
            if name not in valid:
                parser.error(f"unknown {kind} {name!r}; valid: {', '.join(valid)}")
    combos = [(p, t, f) for t in args.terrains for f in args.frictions for p in args.policies]
    with tqdm(total=len(combos) * args.episodes, desc="episodes") as progress:
        rows = [evaluate(p, t, f, args.episodes, args.seed, progress) for p, t, f in combos]
    print("\n" + format_table(rows))


if __name__ == "__main__":
    main()
