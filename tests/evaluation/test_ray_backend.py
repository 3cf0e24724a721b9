"""baselines/evaluate.py --backend ray: the process pool's tables, bit for bit, on a local Ray."""

import importlib.util
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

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
    spec = importlib.util.spec_from_file_location("evaluate", SCRIPT)
    evaluate = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(evaluate)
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
