"""baselines/climb_limit.py: the tallest brick step crossed (the full run is slow)."""

import json
from pathlib import Path

import pytest

from tests.helpers import load_script

SCRIPT = Path(__file__).resolve().parents[2] / "baselines" / "climb_limit.py"


@pytest.fixture(scope="module")
def climb():
    module = load_script(SCRIPT, "climb_limit")
    return module


@pytest.mark.parametrize(("args", "message"), [
    (["--policies", "teleport"], "unknown policy"), (["--rovers", "curiosity"], "unknown rover"),
    (["--grounds", "mud"], "unknown friction"), (["--seeds", "0"], "at least 1")])
def test_bad_arguments_are_refused(climb, args, message, tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        climb.main([*args, "--out", str(tmp_path / "out")])
    assert exit_info.value.code == 2 and message in capsys.readouterr().err


@pytest.mark.slow
def test_the_bisection_brackets_the_tallest_step_crossed(climb, monkeypatch, tmp_path):
    # a coarse grid, 5 to 45 cm: a 5 cm step is crossed; 45 cm (5.6 wheel radii) is not
    monkeypatch.setattr(climb, "LOWEST", 0.05)
    monkeypatch.setattr(climb, "STEP", 0.10)
    monkeypatch.setattr(climb, "HIGHEST", 0.45)
    assert climb.main(["--policies", "uniform", "--rovers", "rocker_bogie", "--grounds", "wood",
                       "--seeds", "1", "--workers", "1", "--out", str(tmp_path)]) == 0
    (cell,) = json.loads((tmp_path / "climb_limit.json").read_text())["cells"]
    crossed = {row["height_cm"]: row["crossed"] for row in cell["tried"]}
    assert crossed[5.0] == 1 and crossed[45.0] == 0
    tallest = cell["tallest_cm"]
    assert crossed[tallest] == 1 and crossed[round(tallest + 10.0, 1)] == 0  # the bracket
    assert f"| uniform | {tallest:.1f} |" in (tmp_path / "summary.md").read_text()
    assert {p.name for p in tmp_path.iterdir()} >= {"climb_limit.png", "run.json"}


@pytest.mark.parametrize(("args", "message"), [
    (["--grousers", "0.005", "2.5"], "whole number"), (["--grousers", "0.2", "18"], "--grousers"),
    (["--grousers", "0.005", "18", "--grounds", "wood"], "soil only")])
def test_bad_grousers_are_refused(climb, args, message, tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        climb.main([*args, "--out", str(tmp_path / "out")])
    assert exit_info.value.code == 2 and message in capsys.readouterr().err
