"""What grousers change on the rover: flat-sand slip, the sand ramps and the tallest board.

    python baselines/grousers.py [--grounds sand SOIL.json ...] [--grouser 0.005 18]
                                 [--seeds 3] [--out docs/soil/grousers]

For the smooth wheels of the URDF and for the same rim with grousers
(``gym.make(..., wheels=Wheel(...))``, `smac_gym.rover.wheel`), uniform speed on
the rocker-bogie rover, on each ground (a soil preset, or a ``soil.json`` of
``python -m smac_gym.single_wheel --fit``), the three checks of
``baselines/soil_checks.py``:

* **flat**: the mean slip ratio over the flat course, one episode per seed;
* **ramps**: the steepest of its ramps (0°–30°) climbed, seed 0, and the mean
  slip ratio on each;
* **board**: its rigid board lying on the soil, heights on a grid of
  `BOARD_STEP` from `BOARD_FROM` to `BOARD_TO`, one episode per seed: the tallest
  crossed in at least half of the seeds, found by bisection on the grid (so
  assuming a board the rover crosses is crossed at every lower height; the
  heights tried and the seeds crossing each are reported).

Writes into ``--out``: ``summary.md`` (the tables, embedded in ``docs/soil.md``),
``grousers.json`` (every figure), ``grousers.png`` (the board and the ramps, per
wheel and ground) and ``run.json``; prints the tables.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from soil_checks import ENV_ID, RAMP_DEGREES, board, episode, ramp_check
from tqdm import tqdm

import smac_gym  # noqa: F401  (registers the environments)
from smac_gym import RoverGeometry, Soil, Wheel
from smac_gym.evaluation import plots
from smac_gym.evaluation.docs import run_record
from smac_gym.evaluation.run_folder import RunFolder
from smac_gym.rover.assets import urdf_path
from smac_gym.rover.ground import GROUND_PRESETS

#: The board heights searched: from this, m, in these increments, up to `BOARD_TO`.
BOARD_FROM, BOARD_STEP, BOARD_TO = 0.04, 0.005, 0.40
#: The grousers tried by default: 18 of 5 mm on the 8 cm rim.  5 mm is h/r = 0.06, the
#: ratio of Ding et al. 2011's 10 mm grousers on their 157 mm rim; 18 puts one every 20°
#: (2.8 cm of rim, as Curiosity's 24 on its 25 cm radius space theirs about 6.5 cm), so one
#: is always in the contact arc of a wheel sunk a few millimetres.
GROUSER = (0.005, 18)


def ground_of(spec: str) -> str | Soil:
    """A soil preset name as it is, else a ``soil.json`` read by `Soil.load`."""
    if spec in GROUND_PRESETS:
        return spec
    return Soil.load(spec)


def flat(env: gym.Env, seeds: int) -> dict[str, Any]:
    runs = [episode(env, seed, smac_gym.Terrain.preset("flat")) for seed in range(seeds)]
    slips = [float(np.mean([info["slip_ratio"] for info in run["infos"]])) for run in runs]
    return {"mean_slip": float(np.mean(slips)), "slips": slips,
            "success": sum(run["success"] for run in runs)}


def ramps(env: gym.Env) -> dict[str, Any]:
    rows = ramp_check(env)
    climbed = [row["degrees"] for row in rows if row["climbed"]]
    return {"rows": rows, "steepest": max(climbed) if climbed else None}


def boards(env: gym.Env, seeds: int, bar: Any) -> dict[str, Any]:
    heights = np.round(np.arange(BOARD_FROM, BOARD_TO + 1e-9, BOARD_STEP), 4)
    tried: dict[int, int] = {}

    def held(k: int) -> bool:
        if k not in tried:
            tried[k] = sum(episode(env, seed, board(float(heights[k])))["success"]
                           for seed in range(seeds))
            bar.update(seeds)
        return 2 * tried[k] >= seeds

    low, high = 0, len(heights) - 1
    if not held(low):
        tallest = None
    elif held(high):
        tallest = float(heights[high])
    else:  # held(low), not held(high): bisect
        while high - low > 1:
            mid = (low + high) // 2
            low, high = (mid, high) if held(mid) else (low, mid)
        tallest = float(heights[low])
    rows = [{"height_cm": round(100 * float(heights[k]), 1), "crossed": tried[k]}
            for k in sorted(tried)]
    return {"rows": rows, "tallest_cm": None if tallest is None else round(100 * tallest, 1)}


def summary(result: dict[str, Any]) -> str:
    """The checks as Markdown tables."""
    seeds = result["seeds"]
    lines = ["| ground | wheels | flat: mean slip ratio | steepest ramp climbed (°) | "
             f"tallest board crossed (cm, ≥ {seeds // 2 + seeds % 2} of {seeds} seeds) |",
             "|---|---|---|---|---|"]
    for run in result["runs"]:
        steepest = run["ramps"]["steepest"]
        tallest = run["boards"]["tallest_cm"]
        lines.append(f"| {run['ground']} | {run['wheels']} | {run['flat']['mean_slip']:.3f} | "
                     f"{'none' if steepest is None else f'{steepest:g}'} | "
                     f"{'none' if tallest is None else f'{tallest:.1f}'} |")
    lines += ["", "Seeds crossing each board height tried (bisection on a 0.5 cm grid):", "",
              "| board (cm) | " + " | ".join(f"{r['ground']}, {r['wheels']}"
                                          for r in result["runs"]) + " |",
              "|---|" + "---|" * len(result["runs"])]
    heights = sorted({row["height_cm"] for run in result["runs"] for row in run["boards"]["rows"]})
    for height in heights:
        cells = []
        for run in result["runs"]:
            found = [row["crossed"] for row in run["boards"]["rows"] if row["height_cm"] == height]
            cells.append(f"{found[0]}/{seeds}" if found else "—")
        lines.append(f"| {height:.1f} | " + " | ".join(cells) + " |")
    lines += ["", "Mean slip ratio on each ramp (seed 0; × where it did not reach the top):", "",
              "| ramp (°) | " + " | ".join(f"{r['ground']}, {r['wheels']}"
                                        for r in result["runs"]) + " |",
              "|---|" + "---|" * len(result["runs"])]
    for k, degrees in enumerate(RAMP_DEGREES):
        cells = []
        for run in result["runs"]:
            row = run["ramps"]["rows"][k]
            cells.append(f"{row['mean_slip_on_ramp']:.3f}{'' if row['climbed'] else ' ×'}")
        lines.append(f"| {degrees:g} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--grounds", nargs="+", default=["sand"],
                        help="soil presets or soil.json files")
    parser.add_argument("--grouser", nargs=2, type=float, default=list(GROUSER),
                        metavar=("HEIGHT", "COUNT"), help="the grousers tried: m and a count")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--out", type=Path, default=Path("runs/grousers"))
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error("--seeds must be at least 1")
    grounds = {}
    for spec in args.grounds:
        try:
            grounds[spec] = ground_of(spec)
        except (OSError, ValueError) as error:
            parser.error(f"--grounds: {spec!r} is not a ground of "
                         f"{', '.join(GROUND_PRESETS)} nor a soil.json ({error})")
        if isinstance(grounds[spec], str) and GROUND_PRESETS[spec].soil is None:
            parser.error(f"--grounds: {spec!r} is rigid; grousers change only the soil's forces")
    height, count = args.grouser
    if count != int(count):
        parser.error("--grouser COUNT must be a whole number")
    geometry = RoverGeometry.from_urdf(urdf_path("rocker_bogie"))
    rim = Wheel(geometry.wheel_radius, geometry.wheel_width)
    try:
        lugged = dataclasses.replace(rim, grouser_height=height, grousers=int(count))
    except (TypeError, ValueError) as error:
        parser.error(f"--grouser: {error}")
    args.out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    runs = []
    per_run = args.seeds + len(RAMP_DEGREES) + 8 * args.seeds  # flat, ramps, bisection
    with tqdm(total=len(grounds) * 2 * per_run, desc="grousers", unit="episode") as bar:
        for ground in grounds.values():
            for label, wheel in (("smooth", rim), (f"{1000 * height:g} mm × {int(count)} "
                                                   "grousers", lugged)):
                env = gym.make(ENV_ID, terrain="flat", friction=ground, wheels=wheel)
                name = env.unwrapped.ground.name
                run = {"ground": name, "wheels": label, "wheel": dataclasses.asdict(wheel),
                       "flat": flat(env, args.seeds)}
                bar.update(args.seeds)
                run["ramps"] = ramps(env)
                bar.update(len(RAMP_DEGREES))
                run["boards"] = boards(env, args.seeds, bar)
                env.close()
                runs.append(run)
                tqdm.write(f"{name}, {label}: flat slip {run['flat']['mean_slip']:.3f}, "
                           f"steepest ramp {run['ramps']['steepest']}°, tallest board "
                           f"{run['boards']['tallest_cm']} cm")
    result = {"seeds": args.seeds, "grouser": {"height": height, "count": int(count)},
              "runs": runs}
    table = summary(result)
    print(table, end="")
    command = ["python", "baselines/grousers.py", *(sys.argv[1:] if argv is None else argv)]
    with RunFolder(args.out) as folder:
        plot = plots.grouser_effect(runs, args.seeds, folder / "grousers.png")
        (folder / "grousers.json").write_text(json.dumps(result, indent=1) + "\n")
        (folder / "summary.md").write_text(table)
        (folder / "run.json").write_text(json.dumps(run_record(command, started), indent=2)
                                         + "\n")
    print(f"wrote {args.out}/summary.md, grousers.json, run.json and {plot.name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
