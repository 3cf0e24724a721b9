"""baselines/evaluate.py, headless, on a tiny configuration."""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration  # the command line, in subprocesses

SCRIPT = Path(__file__).resolve().parents[2] / "baselines" / "evaluate.py"
KEYS = {"rover", "policy", "terrain", "friction", "episodes", "success_rate", "slip_per_meter",
        "slip_per_meter_ci95", "energy_per_meter", "time_to_goal", "mean_reward",
        "terrain_rmse_cm", "localization_rmse_cm"}


def run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True,
                          env={**os.environ, "MPLBACKEND": "Agg"}, timeout=300)


def test_tiny_run_writes_every_output(tmp_path):
    out = tmp_path / "eval"
    result = run("--policies", "uniform", "smac", "--terrains", "step", "--frictions", "high",
                 "--episodes", "2", "--workers", "2", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert "| smac | step | high |" in result.stdout
    rows = json.loads((out / "summary.json").read_text())
    assert [(r["policy"], r["terrain"], r["friction"]) for r in rows] == [
        ("uniform", "step", "high"), ("smac", "step", "high")]
    for row in rows:
        assert KEYS <= set(row)
    assert rows[0]["terrain_rmse_cm"] is None and rows[1]["terrain_rmse_cm"] > 0
    header = (out / "summary.csv").read_text().splitlines()[0].split(",")
    assert KEYS <= set(header)
    assert (out / "summary.md").read_text().startswith("| policy |")
    with open(out / "episodes.csv") as f:
        episodes = list(csv.DictReader(f))
    assert [(e["policy"], e["seed"]) for e in episodes] == [
        ("uniform", "0"), ("uniform", "1"), ("smac", "0"), ("smac", "1")]
    smac_slip = [float(e["slip_per_meter"]) for e in episodes if e["policy"] == "smac"]
    assert rows[1]["slip_per_meter"] == pytest.approx(sum(smac_slip) / 2)
    record = json.loads((out / "run.json").read_text())
    assert "--episodes" in record["command"] and "pybullet" in record["versions"]
    for name in ("slip_energy.png", "fig5_wheel_paths.png", "fig6_wheel_xz_time.png",
                 "fig7_wheel_speeds.png", "fig3_belief.png"):
        assert (out / name).stat().st_size > 10_000, name
    # same seed, one worker: the same table
    again = run("--policies", "uniform", "smac", "--terrains", "step", "--frictions", "high",
                "--episodes", "2", "--workers", "1", "--out", str(tmp_path / "again"))
    assert again.returncode == 0, again.stderr
    assert (tmp_path / "again" / "summary.md").read_text() == (out / "summary.md").read_text()


@pytest.mark.parametrize("args, message", [(["--policies", "dqn"], "unknown policy"),
                                           (["--terrains", "moon"], "unknown terrain"),
                                           (["--frictions", "ice"], "unknown friction")])
def test_bad_names_are_refused(args, message):
    result = run(*args)
    assert result.returncode == 2 and message in result.stderr


def test_step_climb_script_reports_the_front_wheels_rising_together_under_uniform_speed():
    script = SCRIPT.parent / "step_climb.py"
    result = subprocess.run([sys.executable, str(script), "--policies", "uniform", "ppo",
                             "--episodes", "1", "--seed", "2"], capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr
    rows = {line.split("|")[1].strip(): [c.strip() for c in line.split("|")[2:-1]]
            for line in result.stdout.splitlines() if line.startswith(("| uniform", "| ppo"))}
    assert set(rows) == {"uniform", "ppo"}
    seed, slip, left, right, offset, yaw = rows["uniform"]
    assert seed == "2" and 0.1 < float(slip) < 0.4
    assert 60 < int(left) < 120 and offset == "+0" and abs(float(yaw)) < 0.1
