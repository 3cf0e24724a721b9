"""baselines/evaluate.py, headless, on a tiny configuration."""

import csv
import importlib.util
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.helpers import load_script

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
                                           (["--frictions", "ice"], "unknown friction"),
                                           (["--frictions", "11"], "(0, 10)"),
                                           (["--frictions", "nan"], "finite"),
                                           (["--courses", "moon:high"], "not a suite ("),
                                           (["--courses", "hill"], "TERRAIN:FRICTION"),
                                           (["--courses", "hill:ice"], "unknown friction"),
                                           (["--courses", "paper", "--terrains", "hill"],
                                            "replaces"),
                                           (["--gravity", "pluto"], "valid: earth, mars"),
                                           (["--sensor-noise", "-1"], "must be in [0, 1000]"),
                                           (["--sensor-noise", "nan"], "must be in [0, 1000]")])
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


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_stops_the_workers_and_exits_without_a_traceback(tmp_path, signum):
    process = subprocess.Popen(
        [sys.executable, str(SCRIPT), "--policies", "uniform", "smac", "--terrains", "step",
         "hill", "--frictions", "high", "--episodes", "20", "--workers", "2", "--out",
         str(tmp_path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "MPLBACKEND": "Agg"})
    workers = []
    deadline = time.monotonic() + 60
    while len(workers) < 2 and time.monotonic() < deadline:  # wait until the pool is up
        time.sleep(0.5)
        workers = children(process.pid)
    assert len(workers) >= 2, "the worker pool did not start"
    process.send_signal(signum)
    _, stderr = process.communicate(timeout=30)
    assert process.returncode == 128 + signum, stderr
    assert "Traceback" not in stderr and "stopped by" in stderr
    deadline = time.monotonic() + 10  # terminated workers take a moment on a loaded machine
    while [pid for pid in workers if alive(pid)] and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not [pid for pid in workers if alive(pid)], "workers left behind"
    assert not (tmp_path / "summary.md").exists()


def children(pid):
    """The PIDs of a process's children (Linux /proc)."""
    found = []
    for status in Path("/proc").glob("[0-9]*/status"):
        try:
            fields = dict(line.split(":\t", 1) for line in status.read_text().splitlines()
                          if ":\t" in line)
        except OSError:
            continue
        if fields.get("PPid", "").strip() == str(pid):
            found.append(int(status.parent.name))
    return found


def alive(pid):
    try:
        state = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    return "State:\tZ" not in state


def test_bad_outputs_and_model_folders_are_refused_before_any_episode(tmp_path, capsys):
    evaluate = load_script(SCRIPT, "evaluate_refusals")

    def refused(*args):  # parse_args refuses with exit status 2 and the reason on stderr
        with pytest.raises(SystemExit) as stopped:
            evaluate.parse_args(list(args))
        assert stopped.value.code == 2
        return capsys.readouterr().err

    blocked = tmp_path / "file"
    blocked.write_text("")
    assert "cannot write there" in refused("--policies", "uniform", "--out", str(blocked / "o"))
    empty = tmp_path / "model"
    empty.mkdir()
    (empty / "config.yml").write_text("algo: ppo\n")
    assert f"model folder {empty} lacks model.zip" in refused(
        "--policies", "ppo", "--model", str(empty), "--out", str(tmp_path / "e"))
    for name in ("model.zip", "vecnormalize.pkl"):
        (empty / name).write_bytes(b"PK\x03\x04 truncated")
    assert "not a readable zip" in refused("--policies", "ppo", "--model", str(empty), "--out",
                                           str(tmp_path / "e"))
    assert "(default: 4)" in run("--help").stdout


def test_a_second_run_replaces_the_first_runs_outputs(tmp_path):
    assert run("--policies", "uniform", "smac", "--terrains", "hill", "--frictions", "high",
               "--episodes", "1", "--workers", "1", "--out", str(tmp_path)).returncode == 0
    assert (tmp_path / "fig5_wheel_paths.png").is_file()  # drawn for SMAC
    (tmp_path / "notes.txt").write_text("mine")
    assert run("--policies", "uniform", "--terrains", "hill", "--frictions", "high",
               "--episodes", "1", "--workers", "1", "--out", str(tmp_path)).returncode == 0
    assert not (tmp_path / "fig5_wheel_paths.png").exists()  # the earlier run's figure is gone
    assert "smac" not in (tmp_path / "summary.md").read_text()
    assert (tmp_path / "notes.txt").read_text() == "mine"  # not the run's: left alone


def test_a_failed_task_in_the_pool_names_its_job(tmp_path):
    spec = importlib.util.spec_from_file_location("evaluate_pool", SCRIPT)
    evaluate = importlib.util.module_from_spec(spec)
    sys.modules["evaluate_pool"] = evaluate  # the pool's workers unpickle its functions by name
    spec.loader.exec_module(evaluate)
    args = evaluate.parse_args(["--workers", "2", "--out", str(tmp_path)])
    tasks = [(("uniform", "no_such_course", "high", "rocker_bogie"), (0, 1)),
             (("uniform", "flat", "high", "rocker_bogie"), (0,))]
    with pytest.raises(evaluate.TaskFailed, match="no_such_course.*seeds 0-1.*unknown terrain"):
        evaluate.run_tasks(tasks, args, evaluate.tqdm(disable=True))


def test_a_friction_coefficient_runs_and_one_episode_has_no_interval(tmp_path):
    result = run("--policies", "uniform", "--terrains", "flat", "--frictions", "0.5",
                 "--episodes", "1", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert "| uniform | flat | 0.5 | 100% |" in result.stdout and "(n = 1)" in result.stdout
    assert "± 0.0" not in result.stdout


def test_the_help_shows_no_empty_defaults():
    result = run("--help")
    assert result.returncode == 0 and "(default: None)" not in result.stdout


def _evaluate_module():
    module = load_script(SCRIPT, "evaluate_outputs")
    return module


def test_an_interruption_while_writing_leaves_the_earlier_run_whole(tmp_path, monkeypatch):
    out = tmp_path / "eval"
    args = ["--policies", "uniform", "--terrains", "flat", "--episodes", "1", "--workers", "1",
            "--out", str(out)]
    evaluate = _evaluate_module()
    evaluate.main(args)
    (out / "notes.txt").write_text("mine")
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def interrupted(*_):  # SIGTERM arriving while the figures are drawn
        raise evaluate.Interrupted(signal.SIGTERM)

    monkeypatch.setattr(evaluate.plots, "wheel_speeds", interrupted)
    with pytest.raises(SystemExit) as stopped:
        evaluate.main([*args, "--seed", "5"])
    assert stopped.value.code == 128 + signal.SIGTERM
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert [p.name for p in tmp_path.iterdir()] == ["eval"]  # no partial folder left
    monkeypatch.undo()
    evaluate.main([*args, "--seed", "5"])  # a finished run replaces it, the user's file stays
    assert (out / "notes.txt").read_text() == "mine"
    assert json.loads((out / "run.json").read_text())["seeds"] == [5, 5]


def test_a_signal_while_the_outputs_move_in_arrives_once_they_are_in(tmp_path, monkeypatch,
                                                                    capsys):
    out = tmp_path / "eval"
    args = ["--policies", "uniform", "--terrains", "flat", "--episodes", "1", "--workers", "1",
            "--out", str(out)]
    evaluate = _evaluate_module()
    evaluate.main(args)
    from smac_gym.evaluation import run_folder
    rename = Path.replace

    def interrupted_rename(self, target):  # SIGTERM as the first file moves in
        if not (out / ".signalled").exists():
            (out / ".signalled").touch()
            os.kill(os.getpid(), signal.SIGTERM)
        return rename(self, target)

    monkeypatch.setattr(run_folder.Path, "replace", interrupted_rename)
    with pytest.raises(SystemExit) as stopped:
        evaluate.main([*args, "--seed", "5"])
    assert stopped.value.code == 128 + signal.SIGTERM
    assert "the results are in" in capsys.readouterr().err
    assert json.loads((out / "run.json").read_text())["seeds"] == [5, 5]  # every file moved
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(".")) == [".signalled"]


def test_the_run_record_leaves_out_an_optional_package_that_is_absent(tmp_path, monkeypatch):
    """Without the fast extra (no numba) the main command records the rest and finishes."""
    evaluate = _evaluate_module()
    real = evaluate.metadata.version

    def version(name):
        if name == "numba":
            raise evaluate.metadata.PackageNotFoundError(name)
        return real(name)

    monkeypatch.setattr(evaluate.metadata, "version", version)
    evaluate.main(["--policies", "uniform", "--terrains", "flat", "--episodes", "1",
                   "--workers", "1", "--out", str(tmp_path)])
    versions = json.loads((tmp_path / "run.json").read_text())["versions"]
    assert "numba" not in versions and "pybullet" in versions


def test_the_current_folder_can_be_the_output_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notes.txt").write_text("mine")
    _evaluate_module().main(["--policies", "uniform", "--terrains", "flat", "--episodes", "1",
                             "--workers", "1", "--out", "."])
    names = {p.name for p in tmp_path.iterdir()}
    assert {"summary.md", "run.json", "notes.txt"} <= names
    assert not any(name.startswith(".partial") for name in names)


def test_courses_name_pairs_and_the_paper_suite_once_each(tmp_path):
    evaluate = _evaluate_module()
    args = evaluate.parse_args(["--courses", "paper", "random:high", "hill:high",
                                "--out", str(tmp_path)])
    assert evaluate.courses(args) == [*evaluate.PAPER_SUITE, ("random", "high")]
    args = evaluate.parse_args(["--courses", "pool", "brick_step:sand_slack", "--out",
                                str(tmp_path)])
    pool = evaluate.courses(args)
    assert pool == list(evaluate.POOL_SUITE) and len(pool) == 6
    assert {friction for _, friction in pool} == {"sand_smoothed", "sand_slack"}


def test_the_default_courses_are_the_indoor_suite_and_the_pool(tmp_path):
    evaluate = _evaluate_module()
    default = evaluate.courses(evaluate.parse_args(["--out", str(tmp_path)]))
    assert default == [*evaluate.INDOOR_SUITE, *evaluate.POOL_SUITE]
    named = evaluate.courses(evaluate.parse_args(["--courses", "default", "--out", str(tmp_path)]))
    assert named == default


@pytest.mark.slow
def test_a_run_on_the_sand_pool_draws_the_sand_figures_and_reports_the_soil(tmp_path):
    result = run("--policies", "smac", "--courses", "brick_step:sand_smoothed", "--episodes",
                 "1", "--workers", "1", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    for name in ("fig9_sand_profile.png", "fig10_brick_step_speeds.png"):
        assert (tmp_path / name).stat().st_size > 10_000, name
    (row,) = json.loads((tmp_path / "summary.json").read_text())
    assert row["peak_sinkage_mm"] > row["mean_sinkage_mm"] > 5.0
    assert 0.0 < row["deceleration_share"] < 1.5 and row["rut_rmse_cm"] > 0.0
    header = (tmp_path / "summary.md").read_text().splitlines()[0]
    assert "peak sinkage (mm)" in header and "RMSE to the rut (cm)" in header
