"""The test suite's own contract: a slow test named by node id runs, the rover's tests need no
rl extra."""

import subprocess
import sys

from tests.helpers import ROOT

SLOW = ("tests/rover/test_motors.py::"
        "test_the_default_physics_stays_within_tolerance_of_a_four_times_finer_one")


def collect(*args, env_extra=None):
    result = subprocess.run([sys.executable, "-m", "pytest", "--co", "-q", "-n", "0",
                             "-p", "no:cacheprovider", *args],
                            capture_output=True, text=True, cwd=ROOT, timeout=120)
    return result.returncode, result.stdout + result.stderr


def test_a_slow_test_named_by_node_id_is_collected():
    code, output = collect(SLOW)
    assert code == 0 and "2 tests collected" in output, output
    code, output = collect(SLOW.split("::")[0])
    assert "deselected" in output and SLOW not in output, output  # by file, they stay out


def test_the_rovers_tests_collect_without_the_rl_extra(tmp_path):
    (tmp_path / "no_rl.py").write_text(
        "import sys\nfor name in ('torch', 'stable_baselines3', 'yaml'):\n"
        "    sys.modules[name] = None\n")
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "--co", "-q", "-n", "0", "-p", "no_rl",
         "-p", "no:cacheprovider", "tests/rover", "tests/smac", "tests/traction"],
        capture_output=True, text=True, cwd=ROOT, timeout=120,
        env={"PYTHONPATH": f"{tmp_path}:{ROOT}", "PATH": "/usr/bin:/bin", "HOME": str(tmp_path)})
    assert result.returncode == 0, result.stdout + result.stderr
    assert "errors" not in result.stdout.splitlines()[-1], result.stdout
