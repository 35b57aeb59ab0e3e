"""Range-checked argument types for the command line.

A bad number on the command line is an ``argparse`` error naming the value and
the range (exit code 2), never a traceback from deep inside a run.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


def number(
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
) -> Callable[[str], float]:
    """A finite float within [lo, hi] (or open at either end)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{text!r} must be finite")
        if lo is not None and (value < lo or (lo_open and value == lo)):
            raise argparse.ArgumentTypeError(f"{text!r} must be {'>' if lo_open else '>='} {lo}")
        if hi is not None and (value > hi or (hi_open and value == hi)):
            raise argparse.ArgumentTypeError(f"{text!r} must be {'<' if hi_open else '<='} {hi}")
        return value

    return parse


def integer(lo: int | None = None, hi: int | None = None) -> Callable[[str], int]:
    """An int within [lo, hi]."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            lo_s = "" if lo is None else str(lo)
            hi_s = "" if hi is None else str(hi)
            raise argparse.ArgumentTypeError(f"{text!r} must be in {lo_s}..{hi_s}")
        return value

    return parse


positive = number(0.0, lo_open=True)
non_negative = number(0.0)
finite = number()
