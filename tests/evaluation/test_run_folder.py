"""RunFolder: a run's files all land, or none do; the scripts write through it."""

import importlib.util
import os
import signal
from pathlib import Path

import pytest

from smac_gym.evaluation import run_folder
from smac_gym.evaluation.run_folder import RunFolder
from tests.helpers import ROOT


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

    monkeypatch.setattr(run_folder.Path, "replace", interrupted_rename)
    before = signal.signal(signal.SIGINT, stop)
    folder = RunFolder(out)
    try:
        with pytest.raises(Stopped), folder as partial:
            for name in ("a.json", "b.json", "summary.md"):
                (partial / name).write_text("new\n")
    finally:
        signal.signal(signal.SIGINT, before)
    assert renames == ["a.json", "b.json", "summary.md"]
    assert folder.moved
    assert all((out / name).read_text() == "new\n" for name in renames)


def _script(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "baselines" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("name", ["slip_floor", "contact_angles"])
def test_a_script_that_fails_while_writing_leaves_no_part_of_its_run(tmp_path, monkeypatch, name):
    """The run record is written last: where it fails, the table written before it must not
    be in the folder either."""
    script = _script(name)
    monkeypatch.setattr(script, "measure", lambda *args, **kwargs: [])
    monkeypatch.setattr(script, "summary", lambda *args, **kwargs: "| a table |\n")

    def broken_record(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(script, "run_record", broken_record)
    out = tmp_path / "run"
    with pytest.raises(OSError, match="disk full"):
        script.main(["--seeds", "2", "--out", str(out)])
    assert list(out.iterdir()) == []
