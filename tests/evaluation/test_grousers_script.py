"""baselines/grousers.py: smooth and grousered wheels on sand (the full run is slow)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.helpers import load_script

SCRIPT = Path(__file__).resolve().parents[2] / "baselines" / "grousers.py"


def run(*args, timeout=900):
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True,
                          timeout=timeout, env={**os.environ, "MPLBACKEND": "Agg"})


@pytest.fixture(scope="module")
def grousers():
    """The script as a module (it imports its sibling soil_checks.py, as when run)."""
    sys.path.insert(0, str(SCRIPT.parent))
    try:
        module = load_script(SCRIPT, "grousers")
        yield module
    finally:
        sys.path.remove(str(SCRIPT.parent))


@pytest.mark.parametrize(("args", "message"), [
    (["--grounds", "mud"], "not a ground"), (["--grounds", "high"], "rigid"),
    (["--grouser", "0.005", "2.5"], "whole number"), (["--grouser", "0.2", "18"], "--grouser"),
    (["--seeds", "0"], "at least 1")])
def test_bad_arguments_are_refused(grousers, args, message, tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        grousers.main([*args, "--out", str(tmp_path / "out")])
    assert exit_info.value.code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@pytest.mark.integration
@pytest.mark.slow
def test_grousers_climb_at_least_as_well_as_the_smooth_rim(tmp_path):
    result = run("--seeds", "1", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    runs = json.loads((tmp_path / "grousers.json").read_text())["runs"]
    smooth, lugged = runs
    assert lugged["flat"]["mean_slip"] < smooth["flat"]["mean_slip"]
    assert lugged["ramps"]["steepest"] >= smooth["ramps"]["steepest"]
    assert lugged["boards"]["tallest_cm"] >= smooth["boards"]["tallest_cm"]
    for name in ("summary.md", "run.json", "grousers.png"):
        assert (tmp_path / name).is_file()
