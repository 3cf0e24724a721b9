"""The evaluation's figures (after the SMAC paper's), drawn from `Trace`s and summary rows.

Each function writes one PNG and returns its path.  Matplotlib runs headless
(Agg backend).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from smac_gym.evaluation.episode import Trace  # noqa: E402
from smac_gym.rover.geometry import WHEEL_ORDER, WHEEL_POSITIONS  # noqa: E402

COLOURS = {"front": "tab:blue", "middle": "tab:orange", "rear": "tab:green",
           "uniform": "tab:gray", "smac": "tab:orange", "oracle": "tab:blue",
           "contact_angle": "tab:red", "contact_angle_oracle": "tab:purple", "ppo": "tab:green",
           "smac+ppo": "tab:olive"}


def _save(fig: plt.Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def wheel_paths(traces: Sequence[Trace], path: Path) -> Path:
    """Fig. 5: estimated front, middle and rear wheel centres on the true path, per course."""
    fig, axes = plt.subplots(1, len(traces), figsize=(4.3 * len(traces), 3.2), squeeze=False)
    for ax, trace in zip(axes[0], traces, strict=True):
        true = np.array(trace.true_centres)
        estimate = np.array(trace.estimated_centres)
        ax.plot(true[:, 1, 0], true[:, 1, 1], color="k", lw=2, label="true path")
        for k, wheel in enumerate(WHEEL_POSITIONS):
            ax.plot(estimate[::3, k, 0], estimate[::3, k, 1], ".", ms=3, color=COLOURS[wheel],
                    label=f"{wheel} (SMAC)")
        ax.set_title(f"{trace.terrain}, {trace.friction}")
        ax.set_xlabel("x (m)")
    axes[0][0].set_ylabel("wheel-centre z (m)")
    axes[0][0].legend(fontsize=7, loc="upper left")
    fig.suptitle("Profiled vs true wheel-centre path (left side)")
    return _save(fig, path)


def wheel_xz_time(trace: Trace, path: Path) -> Path:
    """Fig. 6: wheel-centre x and z against time, estimated vs true."""
    fig, (ax_x, ax_z) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    true = np.array(trace.true_centres)
    estimate = np.array(trace.estimated_centres)
    t = trace.dt * np.arange(len(true))
    for k, wheel in enumerate(WHEEL_POSITIONS):
        for ax, j in ((ax_x, 0), (ax_z, 1)):
            ax.plot(t, true[:, k, j], color=COLOURS[wheel], lw=1.5, label=f"{wheel} true")
            ax.plot(t, estimate[:, k, j], color=COLOURS[wheel], lw=1, ls="--",
                    label=f"{wheel} SMAC")
    ax_x.set_ylabel("x (m)")
    ax_z.set_ylabel("z (m)")
    ax_z.set_xlabel("time (s)")
    ax_x.legend(fontsize=7, ncol=3)
    fig.suptitle(f"Wheel centres against time, {trace.terrain}, {trace.friction} (left side)")
    return _save(fig, path)


def _commanded_and_ideal(ax: plt.Axes, trace: Trace) -> np.ndarray:
    """The front, middle and rear wheels' commanded (solid) and ideal (dotted) speeds against
    time on ``ax``; returns the times, s."""
    commands, ideal = np.array(trace.commands), np.array(trace.ideal)
    t = trace.dt * np.arange(len(commands))
    for k, wheel in enumerate(WHEEL_POSITIONS):
        ax.plot(t, commands[:, k], color=COLOURS[wheel], lw=1.2, label=f"{wheel} commanded")
        ax.plot(t, ideal[:, k], color=COLOURS[wheel], lw=0.8, ls=":", label=f"{wheel} ideal")
    return t


def wheel_speeds(traces: Sequence[Trace], path: Path) -> Path:
    """Fig. 7: commanded vs ideal (oracle) wheel speeds against time, one row per policy."""
    fig, axes = plt.subplots(len(traces), 1, figsize=(8, 2.3 * len(traces)), sharex=True,
                             squeeze=False)
    for ax, trace in zip(axes[:, 0], traces, strict=True):
        _commanded_and_ideal(ax, trace)
        ax.set_ylabel(f"{trace.policy}\nω (rad/s)")
    axes[0, 0].legend(fontsize=7, ncol=3)
    axes[-1, 0].set_xlabel("time (s)")
    first = traces[0]
    fig.suptitle(f"Commanded vs ideal wheel speeds, {first.terrain}, {first.friction} (left side)")
    return _save(fig, path)


def beliefs(trace: Trace, path: Path) -> Path:
    """Fig. 3: snapshots of the localization belief along a traverse."""
    fig, ax = plt.subplots(figsize=(8, 3.2))
    colours = plt.cm.viridis(np.linspace(0, 0.9, max(1, len(trace.beliefs))))
    for (time, grid, belief, truth), colour in zip(trace.beliefs, colours, strict=True):
        ax.plot(grid, belief, color=colour, label=f"t = {time:.1f} s")
        ax.axvline(truth, color=colour, ls=":", lw=0.8)
    ax.set_xlabel("middle wheel x (m)  (dotted: true position)")
    ax.set_ylabel("probability")
    ax.legend(fontsize=7)
    ax.set_title(f"Localization belief snapshots, {trace.terrain}, {trace.friction} (left side)")
    return _save(fig, path)


def slip_energy_bars(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    """Slip and energy per metre by policy and course (and rover, if several), with 95 % CI
    error bars."""
    rovers = len({r.get("rover") for r in rows}) > 1
    courses = list(dict.fromkeys((r.get("rover") if rovers else None, r["terrain"], r["friction"])
                                 for r in rows))
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    index = {(r["policy"], r.get("rover") if rovers else None, r["terrain"], r["friction"]): r
             for r in rows}
    fig, axes = plt.subplots(1, 2, figsize=(max(12.0, 6 + len(courses) * len(policies) / 6), 3.6))
    width = 0.8 / len(policies)
    for ax, key, label in ((axes[0], "slip_per_meter", "slip per metre (m/m)"),
                           (axes[1], "energy_per_meter", "energy per metre (J/m)")):
        for k, policy in enumerate(policies):
            means = [index[(policy, *c)][key] for c in courses]
            errors = [index[(policy, *c)][f"{key}_ci95"] for c in courses]
            ax.bar(np.arange(len(courses)) + (k - (len(policies) - 1) / 2) * width, means, width,
                   yerr=errors, capsize=2, color=COLOURS.get(policy), label=policy)
        ax.set_xticks(np.arange(len(courses)), [f"{t}\n{f}" + (f"\n{r}" if r else "")
                                                for r, t, f in courses], fontsize=8)
        ax.set_ylabel(label)
        ax.set_yscale("log")
    axes[0].legend(fontsize=8)
    fig.suptitle("Slip and energy per metre (mean ± 95 % CI)")
    return _save(fig, path)


def single_wheel(rows: Sequence[dict[str, float]], path: Path,
                 measured: Sequence[dict[str, float]] | None = None,
                 title: str = "") -> Path:
    """Drawbar pull, sinkage and torque against slip: the rig, the model alone and measurements.

    ``rows`` are `smac_gym.single_wheel` rows (keys ``slip``, ``drawbar_pull``,
    ``sinkage``, ``torque`` and their ``model_`` twins); ``measured`` the same
    keys without twins.
    """
    panels = (("drawbar_pull", "drawbar pull (N)", 1.0), ("sinkage", "sinkage (mm)", 1000.0),
              ("torque", "driving torque (N·m)", 1.0))
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.3))
    slip = [row["slip"] for row in rows]
    for ax, (key, label, scale) in zip(axes, panels, strict=True):
        ax.plot(slip, [scale * row[key] for row in rows], "o-", color="tab:blue",
                label="simulated (PyBullet rig)")
        ax.plot(slip, [scale * row[f"model_{key}"] for row in rows], "--", color="tab:gray",
                label="model alone")
        if measured:
            ax.plot([m["slip"] for m in measured], [scale * m[key] for m in measured], "s",
                    color="tab:red", label="measured (Ding et al. 2011)")
        ax.set_xlabel("slip ratio")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    if title:
        fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def soil_episode(times: Sequence[float], series: dict[str, Sequence[Sequence[float]]],
                 path: Path, wheels: Sequence[str], title: str = "") -> Path:
    """Per-wheel soil ground truth against time: one panel per series (e.g. sinkage in mm)."""
    fig, axes = plt.subplots(len(series), 1, figsize=(8, 2.4 * len(series)), sharex=True,
                             squeeze=False)
    for ax, (label, values) in zip(axes[:, 0], series.items(), strict=True):
        data = np.asarray(values)
        for k, wheel in enumerate(wheels):
            ax.plot(times, data[:, k], lw=1.2, label=wheel,
                    color=COLOURS[wheel.split("_")[0]], ls="-" if "left" in wheel else ":")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, ncol=2)
    axes[-1, 0].set_xlabel("time (s)")
    if title:
        axes[0, 0].set_title(title, fontsize=10)
    return _save(fig, path)


def slip_against_slope(slopes: Sequence[float], slips: Sequence[float],
                       climbed: Sequence[bool], path: Path, friction_angle: float,
                       title: str = "") -> Path:
    """Mean slip ratio against ramp angle; ramps the rover failed to climb marked with a cross."""
    fig, ax = plt.subplots(figsize=(5.5, 3.5))
    slopes, slips = np.asarray(slopes), np.asarray(slips)
    ok = np.asarray(climbed, dtype=bool)
    ax.plot(slopes, slips, "-", color="tab:blue", lw=1)
    ax.plot(slopes[ok], slips[ok], "o", color="tab:blue", label="climbed")
    ax.plot(slopes[~ok], slips[~ok], "x", color="tab:red", ms=8, label="failed to climb")
    ax.axvline(friction_angle, color="k", ls=":", lw=1, label=f"friction angle {friction_angle}°")
    ax.set_xlabel("ramp angle (°)")
    ax.set_ylabel("mean slip ratio on the ramp")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    if title:
        ax.set_title(title, fontsize=10)
    return _save(fig, path)


def contact_angles(series: dict[str, Any], path: Path, title: str = "") -> Path:
    """Estimated against true contact angles over time, left side, one panel per wheel.

    ``series``: ``time`` (s), ``estimate`` and ``truth`` ((n, 6) rad, `WHEEL_ORDER`;
    NaN truth where a wheel is in the air) and, optionally, ``stopped_at`` (s).
    """
    times = np.asarray(series["time"])
    estimate, truth = np.degrees(series["estimate"]), np.degrees(series["truth"])
    fig, axes = plt.subplots(3, 1, figsize=(8, 6), sharex=True)
    for ax, wheel in zip(axes, WHEEL_POSITIONS, strict=True):
        k = WHEEL_ORDER.index(f"{wheel}_left")
        ax.plot(times, truth[:, k], color="k", lw=1.2, label="truth")
        ax.plot(times, estimate[:, k], color=COLOURS[wheel], lw=1.2, label="estimate")
        if series.get("stopped_at") is not None:
            ax.axvspan(series["stopped_at"], times[-1], color="0.9", label="standing still")
        ax.set_ylabel(f"{wheel} (°)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    axes[-1].set_xlabel("time (s)")
    if title:
        axes[0].set_title(title, fontsize=10)
    return _save(fig, path)


def soil_fit(measurements: Any, fit: Any, path: Path) -> Path:
    """Pull, sinkage and torque against slip: the measurements, the starting soil's model,
    the fitted one and its leave-one-slip-out predictions (`smac_gym.single_wheel.fit`)."""
    panels = (("drawbar_pull", "drawbar pull (N)", 1.0), ("sinkage", "sinkage (mm)", 1000.0),
              ("torque", "driving torque (N·m)", 1.0))
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.3))
    for rows in measurements.groups():
        order = rows[np.argsort(measurements.slip[rows])]
        slip = measurements.slip[order]
        for ax, (key, label, scale) in zip(axes, panels, strict=True):
            ax.errorbar(slip, scale * measurements.values[key][order],
                        yerr=scale * measurements.std[key][order], fmt="s", color="tab:red",
                        ms=4, capsize=2, label="measured")
            ax.plot(slip, scale * fit.predicted_before[key][order], "--", color="tab:gray",
                    label="published soil")
            ax.plot(slip, scale * fit.predicted_after[key][order], "-", color="tab:blue",
                    label="fitted")
            if fit.cross_validated:
                ax.plot(slip, scale * fit.cross_validated[key][order], "x", color="tab:green",
                        label="leave-one-slip-out")
            ax.set_xlabel("slip ratio")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=True))
    axes[0].legend(unique.values(), unique.keys(), fontsize=7)
    fig.suptitle(f"Soil fit: {fit.start.name} to {Path(measurements.source).name}", fontsize=9)
    return _save(fig, path)


def grouser_effect(runs: Sequence[dict[str, Any]], seeds: int, path: Path) -> Path:
    """Smooth against grousered wheels (``baselines/grousers.py`` runs): the share of seeds
    crossing each board height, and the mean slip ratio on each ramp."""
    fig, (board_ax, ramp_ax) = plt.subplots(1, 2, figsize=(10, 3.6))
    for k, run in enumerate(runs):
        style = {"color": f"C{k}", "ls": "-" if run["wheels"] == "smooth" else "--",
                 "marker": "o", "ms": 4, "label": f"{run['ground']}, {run['wheels']}"}
        rows = run["boards"]["rows"]
        board_ax.plot([r["height_cm"] for r in rows], [r["crossed"] / seeds for r in rows],
                      **style)
        ramp_rows = run["ramps"]["rows"]
        ramp_ax.plot([r["degrees"] for r in ramp_rows],
                     [r["mean_slip_on_ramp"] for r in ramp_rows], **style)
        failed = [r for r in ramp_rows if not r["climbed"]]
        ramp_ax.plot([r["degrees"] for r in failed], [r["mean_slip_on_ramp"] for r in failed],
                     "x", color=f"C{k}", ms=9)
    board_ax.axhline(0.5, color="k", lw=0.8, ls=":")
    board_ax.set_xlabel("rigid board on the soil (cm)")
    board_ax.set_ylabel(f"share of {seeds} seeds crossing")
    ramp_ax.set_xlabel("ramp angle (°); × not climbed")
    ramp_ax.set_ylabel("mean slip ratio on the ramp")
    for ax in (board_ax, ramp_ax):
        ax.grid(alpha=0.3)
    board_ax.legend(fontsize=7)
    fig.suptitle("Uniform speed, rocker-bogie: smooth and grousered wheels", fontsize=10)
    return _save(fig, path)


def climb_limits(cells: Sequence[dict[str, Any]], seeds: int, path: Path) -> Path:
    """The tallest brick step each policy crosses (``baselines/climb_limit.py`` cells): a panel
    per rover, a group of bars per ground, a bar per policy (none crossed: an empty bar)."""
    rovers = list(dict.fromkeys(c["rover"] for c in cells))
    grounds = list(dict.fromkeys(c["ground"] for c in cells))
    policies = list(dict.fromkeys(c["policy"] for c in cells))
    found = {(c["policy"], c["rover"], c["ground"]): c["tallest_cm"] for c in cells}
    fig, axes = plt.subplots(1, len(rovers), figsize=(5 * len(rovers), 3.6), squeeze=False,
                             sharey=True)
    width = 0.8 / len(policies)
    for ax, rover in zip(axes[0], rovers, strict=True):
        for k, policy in enumerate(policies):
            values = [found.get((policy, rover, ground)) or 0.0 for ground in grounds]
            ax.bar(np.arange(len(grounds)) + (k - (len(policies) - 1) / 2) * width, values,
                   width, label=policy, color=COLOURS.get(policy, f"C{k}"))
        ax.set_xticks(np.arange(len(grounds)), grounds)
        ax.set_title(rover, fontsize=10)
        ax.grid(axis="y", alpha=0.3)
    axes[0][0].set_ylabel(f"tallest step crossed (cm)\n(≥ half of {seeds} seeds)")
    axes[0][-1].legend(fontsize=7)
    return _save(fig, path)


def sand_profile(traces: Sequence[Trace], path: Path) -> Path:
    """Fig. 9 on the soil: SMAC's profile against the true path over the undisturbed ground and
    the path its front wheel took (sunk into the soil: the rut the wheels behind run in); and
    the wheel centres' heights against time, true and estimated (the estimate's lag).  A column
    per trace (SMAC's, one course each)."""
    fig, axes = plt.subplots(2, len(traces), figsize=(4.6 * len(traces), 6.2), squeeze=False)
    for column, trace in enumerate(traces):
        top, bottom = axes[0, column], axes[1, column]
        true = np.array(trace.true_centres)
        estimate = np.array(trace.estimated_centres)
        if trace.true_path is not None:
            x, z = trace.true_path
            keep = (x > true[0, 0, 0] - 0.2) & (x < true[-1, 0, 0] + 0.1)
            top.plot(x[keep], z[keep], color="k", lw=1.5, label="path over the ground")
        top.plot(true[:, 0, 0], true[:, 0, 1], color="tab:brown", lw=1.2,
                 label="front wheel's path (its rut)")
        if trace.profile is not None:
            top.plot(*trace.profile, ".", ms=2.5, color="tab:orange", label="SMAC's profile")
        top.set_title(f"{trace.terrain}, {trace.friction}", fontsize=9)
        top.set_xlabel("x (m)")
        t = trace.dt * np.arange(len(true))
        for k, wheel in enumerate(WHEEL_POSITIONS):
            bottom.plot(t, true[:, k, 1], color=COLOURS[wheel], lw=1.4, label=f"{wheel} true")
            bottom.plot(t, estimate[:, k, 1], color=COLOURS[wheel], lw=1, ls="--",
                        label=f"{wheel} SMAC")
        bottom.set_xlabel("time (s)")
    axes[0, 0].set_ylabel("wheel-centre z (m)")
    axes[1, 0].set_ylabel("wheel-centre z (m)")
    axes[0, 0].legend(fontsize=7, loc="upper left")
    axes[1, 0].legend(fontsize=7, ncol=2, loc="upper left")
    fig.suptitle("SMAC's terrain profile on the soil, and the wheel heights it estimates "
                 "(left side)", fontsize=10)
    return _save(fig, path)


def brick_step_speeds(traces: Sequence[Trace], dig_in: float, path: Path) -> Path:
    """Fig. 10: commanded against ideal (the oracle's at the same state) wheel speeds over the
    brick step, one row per trace, the times some wheel is deeper than ``dig_in`` m shaded."""
    fig, axes = plt.subplots(len(traces), 1, figsize=(8, 2.5 * len(traces)), sharex=True,
                             squeeze=False)
    for ax, trace in zip(axes[:, 0], traces, strict=True):
        t = _commanded_and_ideal(ax, trace)
        sinkage = np.array(trace.sinkage) if trace.sinkage else np.zeros((len(t), 3))
        dug = sinkage.max(axis=1) > dig_in
        if dug.any():
            ax.fill_between(t, 0, 1, where=dug, transform=ax.get_xaxis_transform(),
                            color="tab:red", alpha=0.12, lw=0, label=f"a wheel > {100 * dig_in:g} "
                            "cm deep")
        ax.set_ylabel(f"{trace.policy}, {trace.friction}\nω (rad/s)", fontsize=8)
    axes[0, 0].legend(fontsize=7, ncol=4)
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(f"Commanded vs ideal wheel speeds over the {traces[0].terrain} (left side)",
                 fontsize=10)
    return _save(fig, path)
