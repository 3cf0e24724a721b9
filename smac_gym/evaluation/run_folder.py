"""A run folder written whole: every file of a run, or none of them.

A script writes its outputs (tables, JSON, figures, ``run.json``) into the hidden
folder `RunFolder` opens inside the run folder; when the block ends without an
error, every file is moved into place by a rename, with SIGINT and SIGTERM held back
meanwhile (they arrive once the files are in), so that no signal falls between two
renames.  A run that fails or is interrupted before that leaves the earlier run's
files as they were, each of them whole, and no hidden folder behind: within the block
a SIGTERM whose action is the default (to die on the spot) exits through
``SystemExit(143)`` instead, which cleans up on its way out.  Only a run killed
outright (SIGKILL) can leave one (``.partial.*``)::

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
from types import FrameType, TracebackType
from typing import Any

#: The signals held back while the files move in.
HELD = (signal.SIGINT, signal.SIGTERM)
#: Tries at setting a handler back where pending signals' handlers raise in the way.
RETRIES = 8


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
        self._terminate: Any = None  # SIGTERM's handler before the block, where replaced

    def __enter__(self) -> Path:
        self.out.mkdir(parents=True, exist_ok=True)
        self._partial = Path(tempfile.mkdtemp(prefix=".partial.", dir=self.out))
        if _main_thread() and signal.getsignal(signal.SIGTERM) == signal.SIG_DFL:
            self._terminate = signal.signal(signal.SIGTERM, _exit_on_sigterm)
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
            if self._terminate is not None:
                _restore({signal.SIGTERM: self._terminate})

    def _move(self, partial: Path) -> None:
        written = {path.name for path in partial.iterdir()}
        held = None
        try:
            held = _hold_signals()
            for name in self.replaces:  # an earlier run's outputs this run does not make
                if name not in written:
                    (self.out / name).unlink(missing_ok=True)
            for path in sorted(partial.iterdir()):
                path.replace(self.out / path.name)
            partial.rmdir()  # empty now: gone before a signal held back can end the process
            self.moved = True
        finally:
            _release_signals(held)  # a signal held back arrives now, the files in place


def _main_thread() -> bool:
    """Whether this is the main thread, the only one that may set signal handlers."""
    return threading.current_thread() is threading.main_thread()


def _exit_on_sigterm(number: int, frame: FrameType | None) -> None:
    """SIGTERM within a `RunFolder` block: exit as the default action would (status 143),
    but through `SystemExit`, so that the hidden folder is removed."""
    raise SystemExit(128 + number)


def _hold_signals() -> Any:
    """Hold `HELD` back: their handlers replaced by one that notes them (Python runs
    handlers in the main thread only, whichever thread the signal reaches, so masking the
    signals in this thread would not do); returns what `_release_signals` needs.  Outside
    the main thread, where handlers cannot be set, nothing is held; nor is a signal whose
    handler was set outside Python (it could not be put back)."""
    if not _main_thread():
        return None
    arrived: list[int] = []

    def note(number: int, frame: FrameType | None) -> None:
        arrived.append(number)

    previous: dict[int, Any] = {}
    try:
        for number in HELD:
            handler = signal.getsignal(number)
            if handler is not None:
                signal.signal(number, note)  # runs a pending signal's handler first
                previous[number] = handler
    except BaseException:
        _restore(previous)
        raise
    return previous, arrived


def _release_signals(held: Any) -> None:
    """Put back the handlers `_hold_signals` replaced, then raise each signal held back,
    once, in the order they came (an ignored one stays ignored)."""
    if held is None:
        return
    previous, arrived = held
    _restore(previous)
    error: BaseException | None = None
    for number in dict.fromkeys(arrived):
        try:
            signal.raise_signal(number)
        except BaseException as raised:  # the handler's exception: the next signal still comes
            error = error or raised
    if error is not None:
        raise error


def _restore(previous: dict[int, Any]) -> None:
    """Set each signal's handler back to ``previous``'s, every one of them even where a
    pending signal's handler raises on the way (`signal.signal` runs it before setting
    the new handler, and then does not set it: it is set again); the first such exception
    is raised once all are back (after `RETRIES` tries at one, it is left)."""
    error: BaseException | None = None
    for number, handler in previous.items():
        for _ in range(RETRIES):
            try:
                signal.signal(number, handler)
                break
            except BaseException as raised:
                error = error or raised
    if error is not None:
        raise error
