"""agents/sweep.py: two short trainings on a local Ray, their folders, the aggregate (slow)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.integration, pytest.mark.slow]  # about a minute
pytest.importorskip("ray")
pytest.importorskip("stable_baselines3")

SCRIPT = Path(__file__).resolve().parents[2] / "agents" / "sweep.py"


def test_two_seeds_train_through_ray_and_aggregate(tmp_path):
    result = subprocess.run(
        [sys.executable, str(SCRIPT), "--seeds", "0", "1", "--out", str(tmp_path),
         "--backend", "ray", "--timesteps", "256", "--n-envs", "1", "--no-imitation",
         "--courses", "hill:high", "--episodes", "1"],
        capture_output=True, text=True, timeout=900, env={**os.environ, "MPLBACKEND": "Agg"})
    assert result.returncode == 0, result.stderr[-3000:]
    for seed in (0, 1):
        folder = tmp_path / f"seed_{seed}"
        for name in ("model.zip", "vecnormalize.pkl", "config.yml", "evaluations.json"):
            assert (folder / name).is_file(), f"{folder}/{name}"
    sweep = json.loads((tmp_path / "sweep.json").read_text())
    assert sweep["seeds"] == [0, 1] and sweep["courses"] == ["hill/high"]
    slip = sweep["across_seeds"]["slip_per_meter"]["courses"]["hill/high"]
    low, high = slip["ci95"]
    assert slip["min"] <= low <= slip["iqm"] <= high <= slip["max"]
    assert set(sweep["references"]) == {"smac", "oracle"}
    assert "| hill/high | slip per m |" in (tmp_path / "summary.md").read_text()
    assert (tmp_path / "learning_curves.png").is_file()
