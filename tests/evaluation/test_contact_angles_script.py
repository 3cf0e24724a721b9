"""baselines/contact_angles.py end to end: the contact-angle estimate against the truth (slow)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.integration, pytest.mark.slow]  # about half a minute

SCRIPT = Path(__file__).resolve().parents[2] / "baselines" / "contact_angles.py"


def test_the_estimate_is_good_while_moving_and_blind_after_a_cold_start(tmp_path):
    result = subprocess.run([sys.executable, str(SCRIPT), "--rovers", "rocker_bogie",
                             "--seeds", "2", "--out", str(tmp_path)],
                            capture_output=True, text=True, timeout=600,
                            env={**os.environ, "MPLBACKEND": "Agg"})
    assert result.returncode == 0, result.stderr
    rows = {row["course"]: row for row in json.loads((tmp_path / "contact_angles.json")
                                                       .read_text())}
    assert set(rows) == {"hill", "smooth_step", "step"}
    hill = rows["hill"]
    assert max(hill["exact"]) < 3.0 and max(hill["noisy"]) < 10.0
    # standing on the hill's slopes: the warm estimate holds, the cold one knows nothing
    assert max(hill["still_warm"]) < min(hill["still_cold"])
    assert min(hill["still_cold"]) > 10.0
    for name in ("summary.md", "run.json", "contact_angles_rocker_bogie.png"):
        assert (tmp_path / name).is_file()
