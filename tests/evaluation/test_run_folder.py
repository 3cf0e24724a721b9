"""RunFolder: a run's files all land, or none do; the scripts write through it."""

import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from smac_gym.evaluation import run_folder
from smac_gym.evaluation.run_folder import RunFolder
from tests.helpers import ROOT, load_script


def _earlier_run(out: Path) -> None:
    out.mkdir()
    (out / "summary.md").write_text("earlier\n")
    (out / "figure.png").write_text("earlier figure\n")
    (out / "notes.txt").write_text("the user's\n")


def test_a_finished_run_replaces_the_earlier_files_and_leaves_others_alone(tmp_path):
    out = tmp_path / "run"
    _earlier_run(out)
    with RunFolder(out) as folder:
        assert folder.parent == out and folder.name.startswith(".")  # hidden, same disk
        (folder / "summary.md").write_text("new\n")
        (folder / "run.json").write_text("{}\n")
        assert (out / "summary.md").read_text() == "earlier\n"  # nothing moves before the end
    assert (out / "summary.md").read_text() == "new\n"
    assert (out / "run.json").read_text() == "{}\n"
    assert (out / "figure.png").read_text() == "earlier figure\n"  # not in `replaces`
    assert sorted(p.name for p in out.iterdir()) == [
        "figure.png", "notes.txt", "run.json", "summary.md"]  # no hidden folder left


def test_a_failed_run_leaves_the_earlier_files_whole(tmp_path):
    out = tmp_path / "run"
    _earlier_run(out)
    before = {p.name: p.read_text() for p in out.iterdir()}
    with pytest.raises(RuntimeError, match="mid-run"), RunFolder(out) as folder:
        (folder / "summary.md").write_text("half")
        raise RuntimeError("mid-run")
    assert {p.name: p.read_text() for p in out.iterdir()} == before


def test_outputs_this_run_does_not_make_are_removed_only_when_named(tmp_path):
    out = tmp_path / "run"
    _earlier_run(out)
    with RunFolder(out, replaces=("summary.md", "figure.png")) as folder:
        (folder / "summary.md").write_text("new\n")
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "summary.md"]


def test_a_missing_folder_is_made(tmp_path):
    out = tmp_path / "a" / "b"
    with RunFolder(out) as folder:
        (folder / "run.json").write_text("{}\n")
    assert (out / "run.json").is_file()


class Stopped(Exception):
    """What the test's SIGINT handler raises."""


def test_a_signal_during_the_renames_arrives_after_the_last(tmp_path, monkeypatch):
    out = tmp_path / "run"
    _earlier_run(out)
    renames = []
    rename = Path.replace

    def interrupted_rename(self, target):
        if not renames:
            os.kill(os.getpid(), signal.SIGINT)  # held back: the renames go on
        renames.append(self.name)
        return rename(self, target)

    def stop(number, frame):  # the script's own handler (an earlier test may have left another)
        raise Stopped

    # a second thread, which a signal sent to the process may reach: masking the signal in
    # the main thread alone does not hold it back then
    idle = threading.Event()
    other = threading.Thread(target=idle.wait)
    other.start()
    monkeypatch.setattr(run_folder.Path, "replace", interrupted_rename)
    before = signal.signal(signal.SIGINT, stop)
    terminate = signal.getsignal(signal.SIGTERM)
    folder = RunFolder(out)
    try:
        with pytest.raises(Stopped), folder as partial:
            for name in ("a.json", "b.json", "summary.md"):
                (partial / name).write_text("new\n")
        assert signal.getsignal(signal.SIGINT) is stop  # the handlers put back
        assert signal.getsignal(signal.SIGTERM) == terminate
    finally:
        signal.signal(signal.SIGINT, before)
        idle.set()
        other.join()
    assert renames == ["a.json", "b.json", "summary.md"]
    assert folder.moved
    assert all((out / name).read_text() == "new\n" for name in renames)
    assert not any(path.name.startswith(".") for path in out.iterdir())


#: A script that sends itself SIGTERM inside its RunFolder block (``during``: while writing)
#: or while the files move in (``renames``), SIGTERM at its default action.
TERMINATED = """
import os, signal, sys
from pathlib import Path
from smac_gym.evaluation import run_folder
out, when = Path(sys.argv[1]), sys.argv[2]
signal.signal(signal.SIGTERM, signal.SIG_DFL)
if when == "renames":
    rename = Path.replace
    def replace(self, target):
        os.kill(os.getpid(), signal.SIGTERM)
        return rename(self, target)
    run_folder.Path.replace = replace
with run_folder.RunFolder(out) as folder:
    (folder / "summary.md").write_text("new\\n")
    (folder / "run.json").write_text("{}\\n")
    if when == "during":
        os.kill(os.getpid(), signal.SIGTERM)
        signal.pause()  # the default action would end the process here, leaving the folder
"""


@pytest.mark.parametrize("when", ["during", "renames"])
def test_sigterm_at_its_default_leaves_no_hidden_folder(tmp_path, when):
    out = tmp_path / "run"
    _earlier_run(out)
    done = subprocess.run([sys.executable, "-c", TERMINATED, str(out), when], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 128 + signal.SIGTERM, done.stderr  # exited, not killed (-15)
    assert not any(path.name.startswith(".") for path in out.iterdir())
    expected = "new\n" if when == "renames" else "earlier\n"
    assert (out / "summary.md").read_text() == expected


@pytest.mark.parametrize("name", ["slip_floor", "contact_angles"])
def test_a_script_that_fails_while_writing_leaves_no_part_of_its_run(tmp_path, monkeypatch, name):
    """The run record is written last: where it fails, the table written before it must not
    be in the folder either."""
    script = load_script(ROOT / "baselines" / f"{name}.py")
    monkeypatch.setattr(script, "measure", lambda *args, **kwargs: [])
    monkeypatch.setattr(script, "summary", lambda *args, **kwargs: "| a table |\n")

    def broken_record(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(script, "run_record", broken_record)
    out = tmp_path / "run"
    with pytest.raises(OSError, match="disk full"):
        script.main(["--seeds", "2", "--out", str(out)])
    assert list(out.iterdir()) == []
