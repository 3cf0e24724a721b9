"""baselines/evaluate.py --backend ray: the process pool's tables, bit for bit, on a local Ray."""

import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

from tests.helpers import load_script

pytestmark = pytest.mark.integration  # a local Ray and subprocesses; about 40 s
ray = pytest.importorskip("ray")

SCRIPT = Path(__file__).resolve().parents[2] / "baselines" / "evaluate.py"
ARGS = ("--policies", "uniform", "smac", "--terrains", "hill", "--frictions", "high",
        "--episodes", "2", "--workers", "2")


def run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True,
                          env={**os.environ, "MPLBACKEND": "Agg"}, timeout=300)


def test_ray_writes_the_pools_summary_byte_for_byte(tmp_path):
    pool = run(*ARGS, "--out", str(tmp_path / "pool"))
    assert pool.returncode == 0, pool.stderr
    on_ray = run(*ARGS, "--backend", "ray", "--batch", "1", "--out", str(tmp_path / "ray"))
    assert on_ray.returncode == 0, on_ray.stderr
    for name in ("summary.json", "summary.md", "episodes.csv"):
        assert (tmp_path / "ray" / name).read_bytes() == (tmp_path / "pool" / name).read_bytes()


def test_a_failed_task_names_its_job(tmp_path):
    evaluate = load_script(SCRIPT, "evaluate")
    args = evaluate.parse_args(["--backend", "ray", "--workers", "1", "--out", str(tmp_path)])
    task = (("uniform", "no_such_course", "high", "rocker_bogie"), (0, 1))
    with pytest.raises(evaluate.TaskFailed, match="no_such_course.*seeds 0-1.*unknown terrain"):
        evaluate.run_tasks_ray([task], args, evaluate.tqdm(disable=True))
    assert not ray.is_initialized()  # shut down after the failure


def test_address_needs_the_ray_backend():
    result = run("--address", "auto", "--out", "/tmp/never")
    assert result.returncode == 2 and "--address needs --backend ray" in result.stderr


def test_a_signal_cancels_the_ray_run_without_a_traceback(tmp_path):
    process = subprocess.Popen(
        [sys.executable, str(SCRIPT), "--backend", "ray", "--policies", "uniform",
         "--terrains", "hill", "--frictions", "high", "--episodes", "40", "--workers", "1",
         "--out", str(tmp_path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "MPLBACKEND": "Agg"})
    time.sleep(10)  # Ray is up and the first tasks run
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 128 + signal.SIGINT, stderr[-2000:]
    assert "Traceback" not in stderr and "stopped by SIGINT" in stderr
    assert not (tmp_path / "summary.md").exists()


def _processes_with(tag: str) -> set[int]:
    """The live processes whose environment holds ``tag`` (which their ancestor was given)."""
    found = set()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            environ = (entry / "environ").read_bytes()
            state = (entry / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z" and tag.encode() in environ:
            found.add(int(entry.name))
    return found


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads the process table in /proc")
def _catches_sigterm(pid: int) -> bool:
    """Whether process ``pid`` has a handler for SIGTERM (its SigCgt mask in /proc)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("SigCgt:"):
            return bool(int(line.split()[1], 16) >> (signal.SIGTERM - 1) & 1)
    return False


@pytest.mark.parametrize("delay", [0.0, pytest.param(2.5, marks=pytest.mark.slow), 4.0,
                                   pytest.param(5.5, marks=pytest.mark.slow)])
def test_sigterm_while_ray_starts_exits_143_and_leaves_no_process(tmp_path, delay):
    """From the first second: exit status 143, the message, no process of Ray's left behind
    (Ray's own start-up handlers exited with 15 or 134 and orphaned its agents)."""
    tag = f"SMAC_GYM_TEST_RUN={uuid.uuid4().hex}"
    process = subprocess.Popen(
        [sys.executable, str(SCRIPT), "--backend", "ray", "--policies", "uniform",
         "--terrains", "hill", "--frictions", "high", "--episodes", "2", "--workers", "1",
         "--out", str(tmp_path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "MPLBACKEND": "Agg", **dict([tag.split("=")])})
    deadline = time.time() + 60
    while not _catches_sigterm(process.pid) and time.time() < deadline:
        time.sleep(0.01)  # the interpreter starting: SIGTERM's default action still holds
    time.sleep(delay)  # importing, Ray starting its processes, its first worker starting
    process.send_signal(signal.SIGTERM)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 128 + signal.SIGTERM, stderr[-2000:]
    assert "stopped by SIGTERM" in stderr and "Traceback" not in stderr, stderr[-2000:]
    assert "SIGTERM received" not in stderr, stderr[-2000:]  # no core dump of a signal
    assert not (tmp_path / "summary.md").exists()
    deadline = time.time() + 10  # Ray's daemons may take a moment to exit
    while (left := _processes_with(tag)) and time.time() < deadline:
        time.sleep(0.5)
    assert not left, [Path(f"/proc/{pid}/cmdline").read_bytes()[:60] for pid in left]
