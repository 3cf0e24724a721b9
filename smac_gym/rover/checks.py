"""Checks of the numbers users hand the environment, with errors that name what was wrong."""

from __future__ import annotations

import math
import numbers


def real(name: str, value: object, low: float | None = None, high: float | None = None,
         low_open: bool = True, high_open: bool = False) -> float:
    """``value`` as a finite float within the range, else an error naming ``name``.

    Python and numpy integers and floats are accepted; ``bool`` (a number to
    Python, rarely meant as one) and complex numbers are not.  The range is
    ``(low, high]`` by default (``low_open``, ``high_open`` choose the ends).

    Raises:
        TypeError: not a real number.
        ValueError: NaN, infinite, or out of range (the message gives the range).
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    number = float(value)
    below = low is not None and (number <= low if low_open else number < low)
    above = high is not None and (number >= high if high_open else number > high)
    if not math.isfinite(number) or below or above:
        lo = "(-inf" if low is None else f"{'(' if low_open else '['}{low:g}"
        hi = "inf)" if high is None else f"{high:g}{')' if high_open else ']'}"
        raise ValueError(f"{name} must be a finite number in {lo}, {hi}, got {value!r}")
    return number


def count(name: str, value: object, high: int) -> int:
    """``value`` as an int in [1, ``high``], else an error naming ``name``.

    Python and numpy integers are accepted, and floats that are whole numbers
    (``100.0``); ``bool`` is not.

    Raises:
        TypeError: not a real number.
        ValueError: not whole, or out of range (the message gives the range).
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be an integer, got {value!r}")
    number = float(value)
    if not math.isfinite(number) or number != int(number) or not 1 <= number <= high:
        raise ValueError(f"{name} must be an integer in [1, {high}], got {value!r}")
    return int(number)
