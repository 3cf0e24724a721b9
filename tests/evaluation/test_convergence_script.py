"""baselines/convergence.py end to end, on a tiny study, and its refusals."""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "baselines" / "convergence.py"


def run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True,
                          timeout=600, env={**os.environ, "MPLBACKEND": "Agg"})


@pytest.mark.integration
def test_a_tiny_study_writes_its_table_plot_and_run_record(tmp_path):
    result = run("--configs", "240/5", "--reference", "960/20", "--rovers", "rocker_bogie",
                 "--courses", "flat/high", "--policies", "uniform", "--seeds", "2",
                 "--workers", "2", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    for name in ("episodes.csv", "summary.csv", "summary.md", "convergence.png", "run.json"):
        assert (tmp_path / name).is_file(), name
    rows = list(csv.DictReader(open(tmp_path / "summary.csv")))
    assert {r["config"] for r in rows} == {"240/5", "960/20"}
    reference = next(r for r in rows if r["config"] == "960/20")
    assert float(reference["slip_per_meter_deviation"]) == 0.0  # the reference against itself
    assert "| rocker_bogie | flat/high | uniform |" in (tmp_path / "summary.md").read_text()
    record = json.loads((tmp_path / "run.json").read_text())
    assert record["reference"] == "960/20" and record["seeds"] == 2


@pytest.mark.parametrize("args, message", [
    (["--configs", "240/20", "--reference", "480/80"], "not 4x finer"),
    (["--configs", "250/20"], "multiple of the 20 Hz"),
    (["--configs", "240"], "RATE/ITERATIONS"),
    (["--seeds", "1"], "at least 2"),
])
def test_bad_studies_are_refused_before_any_episode(tmp_path, args, message):
    result = run(*args, "--out", str(tmp_path))
    assert result.returncode == 2 and message in result.stderr
