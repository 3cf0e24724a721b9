"""A run folder written whole: every file of a run, or none of them.

A script writes its outputs (tables, JSON, figures, ``run.json``) into the hidden
folder `RunFolder` opens inside the run folder; when the block ends without an
error, every file is moved into place by a rename, with SIGINT and SIGTERM held back
meanwhile (they arrive once the files are in), so that no signal falls between two
renames.  A run that fails or is interrupted before that leaves the earlier run's
files as they were, each of them whole, and no hidden folder behind (a run killed
outright, SIGKILL, can leave one: ``.partial.*``)::

    with RunFolder(args.out) as folder:
        (folder / "summary.md").write_text(table)
        plots.climb_limits(cells, seeds, folder / "climb_limit.png")

Files in the run folder that the run does not write are left alone, except those
named in ``replaces``: an earlier run's outputs that this run no longer makes (a
figure it does not draw) are removed with the renames.
"""

from __future__ import annotations

import shutil
import signal
import tempfile
import threading
from collections.abc import Iterable
from pathlib import Path
from types import TracebackType
from typing import Any


class RunFolder:
    """A context manager: the hidden folder to write a run into, moved into ``out`` at the end.

    Args:
        out: the run folder (made if missing).
        replaces: names of files in ``out`` that belong to this kind of run: those the run
            does not write are removed when the others move in.

    Attributes:
        moved: whether the files have been moved into ``out`` (true even where a signal
            held back during the renames arrives as they end).
    """

    def __init__(self, out: Path, replaces: Iterable[str] = ()) -> None:
        self.out = Path(out)
        self.replaces = tuple(replaces)
        self.moved = False
        self._partial: Path | None = None

    def __enter__(self) -> Path:
        self.out.mkdir(parents=True, exist_ok=True)
        self._partial = Path(tempfile.mkdtemp(prefix=".partial.", dir=self.out))
        return self._partial

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 traceback: TracebackType | None) -> None:
        partial = self._partial
        assert partial is not None, "RunFolder's block was not entered"
        try:
            if kind is None:
                self._move(partial)
        finally:
            shutil.rmtree(partial, ignore_errors=True)

    def _move(self, partial: Path) -> None:
        written = {path.name for path in partial.iterdir()}
        held = _hold_signals()
        try:
            for name in self.replaces:  # an earlier run's outputs this run does not make
                if name not in written:
                    (self.out / name).unlink(missing_ok=True)
            for path in sorted(partial.iterdir()):
                path.replace(self.out / path.name)
            self.moved = True
        finally:
            _release_signals(held)  # a signal held back arrives now, the files in place


#: The signals held back while the files move in.
HELD = (signal.SIGINT, signal.SIGTERM)


def _hold_signals() -> Any:
    """Hold `HELD` back: their handlers replaced by one that notes them (Python runs
    handlers in the main thread only, whichever thread the signal reaches, so masking the
    signals in this thread would not do); returns what `_release_signals` needs.  Outside
    the main thread, where handlers cannot be set, nothing is held."""
    if threading.current_thread() is not threading.main_thread():
        return None
    arrived: list[int] = []
    previous = {number: signal.signal(number, lambda number, frame: arrived.append(number))
                for number in HELD}
    return previous, arrived


def _release_signals(held: Any) -> None:
    """Restore the handlers `_hold_signals` replaced; the first signal held back arrives now."""
    if held is None:
        return
    previous, arrived = held
    for number, handler in previous.items():
        signal.signal(number, signal.SIG_DFL if handler is None else handler)
    if arrived:
        signal.raise_signal(arrived[0])
