"""The single-wheel test: ``python -m smac_gym.single_wheel [--compare] [--fit CSV] [--out DIR]``.

Drives one rigid wheel under a fixed vertical load at fixed slips over flat
soil in PyBullet (`smac_gym.rover.rig`: the soil model through the simulator's
own force path) and prints drawbar pull, sinkage and driving torque against
slip, beside the soil model's own figures at the load (`equilibrium`, no
simulator).  The defaults are the wheel, soil and load of Ding et al. 2011's
single-wheel tests; ``--compare`` puts their measurements beside the simulated
values, prints the RMS errors and writes into ``--out``: ``summary.md`` (the
table, embedded in ``docs/soil.md``), ``single_wheel.json`` (every figure),
``single_wheel.png`` and ``run.json`` (command line, versions).

``--fit data.csv`` fits the soil model's uncertain parameters to a CSV of
single-wheel measurements (`smac_gym.single_wheel.fit`, starting from
``--soil``) and writes into ``--out``: ``soil.json`` (the fitted soil, read by
`smac_gym.Soil.load` and usable as ``gym.make(..., friction=soil)``),
``fit.json`` (every figure), ``summary.md`` (the parameters and the errors
before and after, embedded in ``docs/soil.md``), ``fit.png`` (the curves) and
``run.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from smac_gym.rover.soil import SOIL_PRESETS, Soil
from smac_gym.rover.wheel import Wheel
from smac_gym.single_wheel.data import (
    DING2011,
    DING2011_WHEEL,
    FIGURES,
    Measurements,
    read_measurements,
)
from smac_gym.single_wheel.fit import PARAMETERS, STARTS, Parameter, SoilFit, fit_soil
from smac_gym.single_wheel.model import steady_state

KEYS = tuple(FIGURES)


def measure(soil: str, radius: float, width: float, load: float,
            slips: list[float]) -> list[dict[str, float]]:
    """One row per slip: the rig's figures and the model's alone (``model_`` keys), SI units."""
    from smac_gym.rover.rig import run_rig  # PyBullet: only for the rig

    rows = []
    model = steady_state(Wheel(radius, width), SOIL_PRESETS[soil], load, slips)
    for k, slip in enumerate(slips):
        rig = run_rig(SOIL_PRESETS[soil], radius, width, load, slip)
        rows.append({"slip": slip, "drawbar_pull": rig.drawbar_pull, "sinkage": rig.sinkage,
                     "torque": rig.driving_torque,
                     "model_drawbar_pull": float(model.drawbar_pull[k]),
                     "model_sinkage": float(model.sinkage[k]),
                     "model_torque": float(model.torque[k])})
    return rows


def rms_errors(rows: list[dict[str, float]]) -> dict[str, float]:
    """RMS error of the simulated rows against `DING2011` at the same slips (N, m, N·m)."""
    measured = {m[0]: dict(zip(KEYS, m[1:], strict=True)) for m in DING2011}
    return {key: float(np.sqrt(np.mean([(row[key] - measured[row["slip"]][key]) ** 2
                                        for row in rows]))) for key in KEYS}


def summary_table(rows: list[dict[str, float]], errors: dict[str, float]) -> str:
    """The comparison as Markdown: simulated, model-only and measured, and the RMS errors."""
    measured = {m[0]: m[1:] for m in DING2011}
    lines = ["| slip | pull sim (N) | pull model | pull measured | sinkage sim (mm) | "
             "sinkage model | sinkage measured | torque sim (N·m) | torque model | "
             "torque measured |", "|" + "---|" * 10]
    for row in rows:
        pull, sinkage, torque = measured[row["slip"]]
        lines.append(
            f"| {row['slip']:.1f} | {row['drawbar_pull']:.2f} | {row['model_drawbar_pull']:.2f} | "
            f"{pull:.1f} | {1000 * row['sinkage']:.2f} | {1000 * row['model_sinkage']:.2f} | "
            f"{1000 * sinkage:.1f} | {row['torque']:.2f} | {row['model_torque']:.2f} | "
            f"{torque:.1f} |")
    lines.append(f"| RMS error | {errors['drawbar_pull']:.2f} N | | | "
                 f"{1000 * errors['sinkage']:.2f} mm | | | {errors['torque']:.2f} N·m | | |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--soil", default="ding2011_simulant", choices=list(SOIL_PRESETS))
    parser.add_argument("--radius", type=float, default=DING2011_WHEEL["radius"], help="m")
    parser.add_argument("--width", type=float, default=DING2011_WHEEL["width"], help="m")
    parser.add_argument("--load", type=float, default=DING2011_WHEEL["load"], help="N")
    parser.add_argument("--slips", type=float, nargs="+", default=[m[0] for m in DING2011])
    parser.add_argument("--compare", action="store_true",
                        help="beside Ding et al. 2011's measurements (their wheel, soil and "
                             "load only); writes the plot")
    parser.add_argument("--out", type=Path, default=Path("runs/single_wheel"),
                        help="folder for the outputs of --compare or --fit")
    parser.add_argument("--fit", type=Path, metavar="CSV",
                        help="fit the soil model's uncertain parameters to these single-wheel "
                             "measurements, starting from --soil (columns: "
                             "smac_gym.single_wheel.data.REQUIRED_COLUMNS)")
    parser.add_argument("--parameters", nargs="+", choices=[p.name for p in PARAMETERS],
                        default=[p.name for p in PARAMETERS], help="with --fit: what to fit")
    parser.add_argument("--starts", type=int, default=STARTS,
                        help="with --fit: starting points of the search")
    args = parser.parse_args(argv)
    command = ["python", "-m", "smac_gym.single_wheel", *(sys.argv[1:] if argv is None else argv)]
    if args.fit is not None:
        if args.compare:
            parser.error("--fit and --compare are separate runs")
        try:
            measurements = read_measurements(args.fit)
        except (OSError, ValueError) as error:
            parser.error(str(error))
        if args.starts < 1:
            parser.error("--starts must be at least 1")
        chosen = [p for p in PARAMETERS if p.name in args.parameters]
        return run_fit(measurements, SOIL_PRESETS[args.soil], args.out, command, chosen,
                       args.starts)
    if args.radius <= 0 or args.width <= 0:
        parser.error("--radius and --width must be positive")
    if any(not 0.0 <= s < 1.0 for s in args.slips):
        parser.error("--slips must lie in [0, 1)")
    default = (args.soil == "ding2011_simulant" and args.radius == DING2011_WHEEL["radius"]
               and args.width == DING2011_WHEEL["width"] and args.load == DING2011_WHEEL["load"])
    measured_slips = {m[0] for m in DING2011}
    if args.compare and not (default and set(args.slips) <= measured_slips):
        parser.error("--compare needs Ding et al.'s wheel, soil and load (the defaults) and "
                     f"slips among {sorted(measured_slips)}")
    started = time.perf_counter()
    try:
        rows = measure(args.soil, args.radius, args.width, args.load, args.slips)
    except ValueError as error:
        parser.error(str(error))
    measured = {m[0]: m[1:] for m in DING2011}
    header = (f"{'slip':>5} | {'drawbar pull N':^22} | {'sinkage mm':^22} | "
              f"{'torque N·m':^22}")
    sub = "      | " + " | ".join(["  sim   model" + ("  meas" if args.compare else "      ")]
                                  * 3)
    print(f"{args.soil}, wheel r = {args.radius} m, b = {args.width} m, load {args.load} N")
    print(header)
    print(sub)
    for row in rows:
        cells = []
        for j, (key, scale) in enumerate((("drawbar_pull", 1), ("sinkage", 1000), ("torque", 1))):
            meas = f"{scale * measured[row['slip']][j]:6.1f}" if args.compare else "      "
            cells.append(f"{scale * row[key]:6.2f} {scale * row['model_' + key]:6.2f}{meas}")
        print(f"{row['slip']:5.2f} | " + " | ".join(cells))
    agreement = max(abs(row[k] - row["model_" + k]) / max(abs(row["model_" + k]), 1e-9)
                    for row in rows for k in KEYS)
    print(f"largest simulated-vs-model difference: {100 * agreement:.2f} %")
    if args.compare:
        errors = rms_errors(rows)
        print(f"RMS error against the measurements: drawbar pull {errors['drawbar_pull']:.2f} "
              f"N, sinkage {1000 * errors['sinkage']:.2f} mm, torque {errors['torque']:.2f} N·m")
        from smac_gym.evaluation.docs import run_record
        from smac_gym.evaluation.plots import single_wheel
        from smac_gym.evaluation.run_folder import RunFolder

        with RunFolder(args.out) as folder:
            single_wheel(rows, folder / "single_wheel.png",
                         [{"slip": s, **dict(zip(KEYS, m, strict=True))} for s, *m in DING2011],
                         title=f"Single wheel, {args.soil}, {args.load:g} N")
            (folder / "single_wheel.json").write_text(json.dumps(
                {"rows": rows, "rms": errors, "largest_model_difference": agreement},
                indent=1) + "\n")
            (folder / "summary.md").write_text(summary_table(rows, errors))
            (folder / "run.json").write_text(json.dumps(run_record(command, started), indent=2)
                                             + "\n")
        print(f"wrote {args.out / 'single_wheel.png'}, summary.md, single_wheel.json and "
              "run.json")
    return 0


def fit_table(fit: SoilFit) -> str:
    """The fit as Markdown: the parameters (start, fitted ± 1σ, bounds, whether determined)
    and the RMS errors before, after and in leave-one-slip-out cross-validation."""
    lines = ["| parameter | start | fitted ± 1σ | bounds | determined by the data |",
             "|---|---|---|---|---|"]
    known = {p.name: p for p in PARAMETERS}
    for name in fit.parameters:
        low, high = fit.bounds[name]
        start = known[name].get(fit.start, fit.start) if name in known else float("nan")
        std = fit.std[name]
        spread = f"± {std:.3g}" if np.isfinite(std) else "± ∞"
        verdict = "no: " + fit.undetermined[name] if name in fit.undetermined else "yes"
        if name in fit.at_bound:
            verdict = "on its bound (the data would take it further)" + (
                "; " + fit.undetermined[name] if name in fit.undetermined else "")
        lines.append(f"| {name} | {start:.4g} | {fit.values[name]:.4g} {spread} | "
                     f"[{low:g}, {high:g}] | {verdict} |")
    lines += ["", "| RMS error | drawbar pull (N) | sinkage (mm) | torque (N·m) |",
              "|---|---|---|---|"]
    for label, errors in (("start (published soil)", fit.rms_before), ("fitted", fit.rms_after),
                          ("leave-one-slip-out", fit.cross_validation)):
        if errors:
            lines.append(f"| {label} | {errors['drawbar_pull']:.2f} | "
                         f"{1000 * errors['sinkage']:.2f} | {errors['torque']:.2f} |")
    return "\n".join(lines) + "\n"


def run_fit(measurements: Measurements, start: Soil, out: Path, command: list[str],
            parameters: Sequence[Parameter] = PARAMETERS, starts: int = STARTS) -> int:
    """``--fit``: fit, print the table, write the run folder (see the module's text)."""
    started = time.perf_counter()
    print(f"fitting {start.name} to {len(measurements)} measurements of {measurements.source}")
    fit = fit_soil(measurements, start, parameters, starts)
    table = fit_table(fit)
    print(table, end="")
    from smac_gym.evaluation.docs import run_record
    from smac_gym.evaluation.plots import soil_fit
    from smac_gym.evaluation.run_folder import RunFolder

    with RunFolder(out) as folder:
        fit.soil.save(folder / "soil.json")
        soil_fit(measurements, fit, folder / "fit.png")
        (folder / "fit.json").write_text(json.dumps(fit.to_dict(), indent=1) + "\n")
        (folder / "summary.md").write_text(table)
        (folder / "run.json").write_text(json.dumps(run_record(command, started), indent=2)
                                         + "\n")
    print(f"wrote {out / 'soil.json'}, {out / 'fit.png'}, fit.json, summary.md and run.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
