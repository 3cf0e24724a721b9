"""The rover on soft soil: flat sand, sand ramps, and a rigid board lying on the sand.

    python baselines/soil_checks.py [--ground sand] [--seeds 5] [--out docs/soil]

Three checks, all with the uniform-speed policy on the rocker-bogie rover:

* **flat**: the flat course, one episode per seed: success, the static sinkage
  of the settled start, the mean slip ratio of the traverse, and whether every
  figure of ``info`` stayed finite;
* **ramps**: ``Terrain.from_profile`` courses rising at 0°–30° over 1.2 m of soil
  (seed 0): whether the rover reaches the top, and its mean slip ratio while
  its front wheels climb (from the foot of the ramp to its top); plotted as
  ``slopes.png``;
* **board**: a rigid board 0.6 m long lying on the soil (up and down again, the
  paper's step in the sand pool), 8 cm high (the paper's step) and 5 cm, one
  episode per seed: success and each wheel's largest sinkage; the sinkage and
  drawbar pull of seed 0's episode against time are plotted as
  ``board_8cm.png`` and ``board_5cm.png``.

Writes into ``--out``: ``summary.md`` (the tables, embedded in ``docs/soil.md``),
``soil_checks.json`` (every figure), the plots and ``run.json``; prints the tables.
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
from smac_gym.evaluation import plots
from smac_gym.evaluation.docs import run_record
from smac_gym.evaluation.run_folder import RunFolder
from smac_gym.policies import UniformSpeedPolicy
from smac_gym.rover.geometry import WHEEL_ORDER
from smac_gym.rover.ground import GROUND_PRESETS, Ground
from smac_gym.rover.terrain import COURSE_X, RESOLUTION, Terrain

ENV_ID = "smac_gym/RockerBogie-v0"
#: Where the ramps start and how long they rise, m.
RAMP_X, RAMP_LENGTH = 1.0, 1.2
RAMP_DEGREES = (0.0, 2.5, 5.0, 7.5, 10.0, 12.5, 15.0, 20.0, 25.0, 30.0)
#: The board: where it starts, its length, and the heights tried, m.
BOARD_X, BOARD_LENGTH, BOARD_HEIGHTS = 1.0, 0.6, (0.08, 0.05)


def ramp(degrees: float) -> Terrain:
    """Soil rising at ``degrees`` from `RAMP_X` over `RAMP_LENGTH`, level before and after."""
    x = np.arange(COURSE_X[0], COURSE_X[1] + RESOLUTION / 2, RESOLUTION)
    z = np.tan(np.radians(degrees)) * np.clip(x - RAMP_X, 0.0, RAMP_LENGTH)
    return Terrain.from_profile(x, z, goal_x=RAMP_X + RAMP_LENGTH + 0.6, name=f"ramp {degrees}°")


def board(height: float) -> Terrain:
    """A rigid board ``height`` m high lying on flat soil."""
    x = np.array([COURSE_X[0], BOARD_X - 1e-4, BOARD_X, BOARD_X + BOARD_LENGTH,
                  BOARD_X + BOARD_LENGTH + 1e-4, COURSE_X[1]])
    z = np.array([0.0, 0.0, height, height, 0.0, 0.0])
    return Terrain.from_profile(x, z, rigid=np.array([0, 0, 1, 1, 0, 0], dtype=bool),
                                name=f"{100 * height:.0f} cm board on soil")


def episode(env: gym.Env, seed: int, terrain: Terrain) -> dict[str, Any]:
    """One uniform-speed episode: its steps' info, reset's static sinkage and the outcome."""
    policy = UniformSpeedPolicy(env)
    observation, info = env.reset(seed=seed, options={"terrain": terrain})
    static = info["sinkage"]
    infos = []
    while True:
        observation, _, terminated, truncated, info = env.step(policy.predict(observation)[0])
        infos.append(info)
        if terminated or truncated:
            break
    return {"static_sinkage": static, "infos": infos, "success": bool(info["is_success"])}


def finite(infos: list[dict[str, Any]]) -> bool:
    """Whether every numeric figure of every step's info is finite (the contact angle of a
    wheel in the air is NaN by definition)."""
    for info in infos:
        for key, value in info.items():
            if key == "contact_angle":
                continue
            if isinstance(value, np.ndarray | float) and not np.all(np.isfinite(value)):
                return False
    return True


def flat_check(env: gym.Env, seeds: int) -> list[dict[str, Any]]:
    rows = []
    flat = Terrain.preset("flat")
    for seed in range(seeds):
        run = episode(env, seed, flat)
        slips = np.array([info["slip_ratio"] for info in run["infos"]])
        rows.append({"seed": seed, "success": run["success"], "steps": len(run["infos"]),
                     "static_sinkage_mm": (1000 * run["static_sinkage"]).round(1).tolist(),
                     "mean_slip": float(slips.mean()), "finite": finite(run["infos"])})
    return rows


def ramp_check(env: gym.Env) -> list[dict[str, Any]]:
    rows = []
    for degrees in RAMP_DEGREES:
        run = episode(env, 0, ramp(degrees))
        # while the front wheels climb: from the foot of the ramp to its top
        on_ramp = [np.mean(info["slip_ratio"]) for info in run["infos"]
                   if RAMP_X - 0.05 < info["wheel_centres"][0, 0] < RAMP_X + RAMP_LENGTH]
        rows.append({"degrees": degrees, "climbed": run["success"],
                     "mean_slip_on_ramp": float(np.mean(on_ramp)) if on_ramp else float("nan"),
                     "steps": len(run["infos"]), "finite": finite(run["infos"])})
    return rows


def board_check(env: gym.Env, seeds: int, height: float, out: Path) -> list[dict[str, Any]]:
    rows = []
    course = board(height)
    for seed in range(seeds):
        run = episode(env, seed, course)
        sinkage = np.array([info["sinkage"] for info in run["infos"]])
        rows.append({"seed": seed, "success": run["success"], "steps": len(run["infos"]),
                     "max_sinkage_mm": (1000 * sinkage.max(axis=0)).round(1).tolist(),
                     "finite": finite(run["infos"])})
        if seed == 0:
            dt = env.unwrapped.dt
            front_x = [info["wheel_centres"][0, 0] for info in run["infos"]]
            plots.soil_episode(
                dt * np.arange(1, len(sinkage) + 1),
                {"sinkage (mm)": 1000 * sinkage,
                 "drawbar pull (N)": [info["drawbar_pull"] for info in run["infos"]]},
                out / f"board_{100 * height:.0f}cm.png", WHEEL_ORDER,
                title=f"Uniform speed at a {100 * height:.0f} cm board on "
                      f"{env.unwrapped.ground.name} (seed 0; front-left wheel reaches the "
                      f"board at t = {dt * np.argmax(np.array(front_x) > BOARD_X - 0.09):.1f} s)")
    return rows


def summary(result: dict[str, Any]) -> str:
    """The three checks as Markdown tables."""
    lines = [f"**Flat {result['ground']}**, uniform speed", "",
             "| seed | reached the goal | static sinkage (mm, mean of the wheels) | "
             "mean slip ratio | info finite |", "|---|---|---|---|---|"]
    for row in result["flat"]:
        lines.append(f"| {row['seed']} | {row['success']} | "
                     f"{np.mean(row['static_sinkage_mm']):.1f} | {row['mean_slip']:.3f} | "
                     f"{row['finite']} |")
    lines += ["", f"**Ramps of {result['ground']}** (seed 0)", "",
              "| slope (°) | climbed | mean slip ratio on the ramp |", "|---|---|---|"]
    for row in result["ramps"]:
        lines.append(f"| {row['degrees']:.1f} | {row['climbed']} | "
                     f"{row['mean_slip_on_ramp']:.3f} |")
    lines += ["", f"Steepest ramp climbed: {result['steepest_ramp']}°"]
    for name, board_result in result["boards"].items():
        lines += ["", f"**A {name[:-2]} cm rigid board on {result['ground']}**, uniform speed: "
                  f"crossed in {board_result['crossed']} of {len(board_result['rows'])} seeds",
                  "", "| seed | crossed | steps | largest sinkage (mm): front, middle, rear "
                  "(left) |", "|---|---|---|---|"]
        for row in board_result["rows"]:
            left = row["max_sinkage_mm"][:3]
            lines.append(f"| {row['seed']} | {row['success']} | {row['steps']} | "
                         f"{', '.join(f'{z:.0f}' for z in left)} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    soils = [name for name, ground in GROUND_PRESETS.items() if ground.soil is not None]
    parser.add_argument("--ground", default="sand", choices=soils)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--out", type=Path, default=Path("runs/soil_checks"))
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error("--seeds must be at least 1")
    with RunFolder(args.out) as folder:
        started = time.perf_counter()
        env = gym.make(ENV_ID, terrain="flat", friction=args.ground)
        ground: Ground = env.unwrapped.ground

        flat = flat_check(env, args.seeds)
        print(f"flat {ground.name}, uniform speed")
        print(" seed  success  steps  static sinkage (mm, wheel order)       mean slip  finite")
        for row in flat:
            print(f"{row['seed']:5d}  {row['success']!s:7}  {row['steps']:5d}  "
                  f"{' '.join(f'{z:5.1f}' for z in row['static_sinkage_mm']):36}  "
                  f"{row['mean_slip']:9.3f}  {row['finite']}")

        ramps = ramp_check(env)
        climbed = [row["degrees"] for row in ramps if row["climbed"]]
        steepest = max(climbed) if climbed else None
        print(f"\nramps of {ground.name}, seed 0 (soil friction angle "
              f"{ground.soil.friction_angle}°)")
        print(" slope  climbed  mean slip on the ramp")
        for row in ramps:
            print(f"{row['degrees']:5.1f}°  {row['climbed']!s:7}  {row['mean_slip_on_ramp']:.3f}")
        print(f"steepest ramp climbed: {steepest}°")
        plots.slip_against_slope([r["degrees"] for r in ramps],
                                 [r["mean_slip_on_ramp"] for r in ramps],
                                 [r["climbed"] for r in ramps], folder / "slopes.png",
                                 ground.soil.friction_angle,
                                 title=f"Uniform speed up {ground.name} ramps")

        boards = {}
        for height in BOARD_HEIGHTS:
            rows = board_check(env, args.seeds, height, folder)
            crossed = sum(row["success"] for row in rows)
            boards[f"{100 * height:.0f}cm"] = {"rows": rows, "crossed": crossed}
            print(f"\n{100 * height:.0f} cm rigid board on {ground.name}, uniform speed")
            print(" seed  success  steps  largest sinkage (mm, wheel order)")
            for row in rows:
                print(f"{row['seed']:5d}  {row['success']!s:7}  {row['steps']:5d}  "
                      f"{' '.join(f'{z:5.1f}' for z in row['max_sinkage_mm'])}")
            print(f"crossed in {crossed} of {len(rows)} seeds")
        env.close()
        result = {"ground": ground.name, "flat": flat, "ramps": ramps, "steepest_ramp": steepest,
                  "boards": boards}
        (folder / "soil_checks.json").write_text(json.dumps(result, indent=1) + "\n")
        (folder / "summary.md").write_text(summary(result))
        command = ["python", "baselines/soil_checks.py", *(sys.argv[1:] if argv is None else argv)]
        (folder / "run.json").write_text(json.dumps(run_record(command, started), indent=2) + "\n")
    print(f"wrote {args.out}/summary.md, soil_checks.json, run.json, slopes.png and "
          "board_*cm.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
