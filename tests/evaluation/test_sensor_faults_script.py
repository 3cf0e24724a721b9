"""baselines/sensor_faults.py: SMAC's variants under bad data, its table and run record."""

import json
from pathlib import Path

import pytest

from tests.helpers import load_script

SCRIPT = Path(__file__).resolve().parents[2] / "baselines" / "sensor_faults.py"


@pytest.mark.integration  # two traverses
def test_a_frozen_encoder_is_in_the_table_and_the_run_is_recorded(tmp_path):
    script = load_script(SCRIPT, "sensor_faults")
    rows = script.main(["--terrains", "hill", "--episodes", "1", "--variants", "smac_joint",
                        "--faults", "clean", "frozen encoder", "--out", str(tmp_path)])
    by_fault = {row["fault"]: row for row in rows}
    assert list(by_fault) == ["clean", "frozen encoder"]
    assert all(row["non_finite_actions"] == 0 for row in rows)
    # the left middle wheel's estimate stops with its encoder: far behind the clean run's
    assert by_fault["frozen encoder"]["rmse_cm"] > 5 * by_fault["clean"]["rmse_cm"]
    table = (tmp_path / "summary.md").read_text().splitlines()
    assert len(table) == 2 + len(rows) and table[2].startswith("| smac_joint | hill | clean |")
    assert json.loads((tmp_path / "run.json").read_text())["command"][1:3] == [
        "baselines/sensor_faults.py", "--terrains"]
