"""Optional compilation by numba: the one module of the package that imports it.

`compiled` wraps a function that numba can compile in nopython mode.  Where numba
is installed (``pip install -e ".[fast]"``) the function is compiled at its first
call, together with the plain functions it calls (``calls``); without numba the
same function runs as Python.  Both give the same numbers to the bit (the tests
compare them), so installing numba changes speed only.

Nothing is compiled, and numba is not imported, until the first call: importing
the package stays fast.  Nothing is cached on disk either: a cache would have to
be keyed on every function the compiled code calls, across modules, and live
where the package may not be writable; compiling again in each process costs a
few seconds the first time a contact-angle policy runs.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable, Sequence
from typing import Any


def _numba_installed() -> bool:
    try:
        return importlib.util.find_spec("numba") is not None
    except (ImportError, ValueError):  # blocked (sys.modules["numba"] = None) or broken
        return False


#: Whether numba can be imported (the ``fast`` extra).
HAVE_NUMBA = _numba_installed()
#: The plain functions already made compilable (numba keeps one overload of each).
_REGISTERED: set[Callable[..., Any]] = set()


class Compiled:
    """``function``, compiled by numba at the first call where numba is installed.

    Args:
        function: the Python function (nopython-compatible: numbers, tuples, arrays).
        calls: the plain Python functions it calls, compiled with it.
    """

    def __init__(self, function: Callable[..., Any], calls: Sequence[Callable[..., Any]] = ()
                 ) -> None:
        self.py_func = function
        self.calls = tuple(calls)
        self.__doc__ = function.__doc__
        self.__name__ = function.__name__
        self._run: Callable[..., Any] | None = None

    @property
    def is_compiled(self) -> bool:
        """Whether calls run numba's machine code (false until the first call, and without
        numba)."""
        return self._run is not None and self._run is not self.py_func

    def __call__(self, *args: Any) -> Any:
        run = self._run
        if run is None:
            run = self._run = self._compile()
        return run(*args)

    def _compile(self) -> Callable[..., Any]:
        if not HAVE_NUMBA:
            return self.py_func
        import numba
        from numba.extending import register_jitable

        for function in self.calls:  # calls to these compile too (an overload of each)
            if function not in _REGISTERED:
                register_jitable(function)
                _REGISTERED.add(function)
        return numba.njit(self.py_func)


def compiled(calls: Sequence[Callable[..., Any]] = ()) -> Callable[[Callable[..., Any]], Compiled]:
    """Decorator: `Compiled` (``function`` compiled at its first call, with ``calls``)."""

    def wrap(function: Callable[..., Any]) -> Compiled:
        return Compiled(function, calls)

    return wrap
