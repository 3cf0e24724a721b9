"""Keeping PyBullet's C-level chatter off the terminal."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator


@contextlib.contextmanager
def quiet(fd: int) -> Iterator[None]:
    """Silence the process's file descriptor ``fd`` (1: stdout, 2: stderr) for the duration.

    PyBullet's C code writes to the descriptors directly (its build time on
    import, ``argv[0]=`` on connect), past Python's ``sys.stdout``; in the
    evaluation's worker processes those lines landed in the middle of the
    progress bar.
    """
    stream = sys.stdout if fd == 1 else sys.stderr
    try:
        stream.flush()
        saved = os.dup(fd)
    except (OSError, ValueError):  # no real file descriptor (some notebooks): leave it
        yield
        return
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), fd)
            yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)
