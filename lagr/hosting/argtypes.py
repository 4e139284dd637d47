"""Argparse types for every command's numbers: finite, bounded, and refused in one line.

``type=float`` takes ``nan``, ``inf`` and ``-3`` for a rate or a timeout, and the
error comes much later, or never. Every number a command reads goes through
:func:`bounded` (or one of the names made from it), so each refusal reads the
same: ``argument --rate: expected a positive number, got '-2'``.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


def bounded(
    low: float | None = None,
    high: float | None = None,
    *,
    integer: bool = False,
    above: bool = False,
) -> Callable[[str], float]:
    """An argparse type: a finite number (a whole one if ``integer``) from ``low`` to ``high``.

    ``above`` makes ``low`` itself refused (``bounded(0, above=True)``: greater than zero).
    """
    kind = "whole number" if integer else "number"
    wanted = _describe(kind, low, high, above)

    def parse(text: str) -> float:
        try:
            value: float = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a {kind}, got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
        too_low = low is not None and (value <= low if above else value < low)
        too_high = high is not None and value > high
        if too_low or too_high:
            raise argparse.ArgumentTypeError(f"expected {wanted}, got {text!r}")
        return value

    return parse


def _describe(kind: str, low: float | None, high: float | None, above: bool) -> str:
    if low == 0 and above and high is None:
        return f"a positive {kind}"
    if low == 0 and not above and high is None:
        return f"zero or a positive {kind}"
    if high is None:
        return f"a {kind} {'above' if above else 'of at least'} {low:g}"
    if low is None:
        return f"a {kind} of at most {high:g}"
    return f"a {kind} from {low:g} to {high:g}"


positive = bounded(0, above=True)
non_negative = bounded(0)
positive_int = bounded(1, integer=True)
non_negative_int = bounded(0, integer=True)
port = bounded(0, 65535, integer=True)


def float_tuple(count: int, what: str) -> Callable[[str], tuple[float, ...]]:
    """An argparse type: ``count`` finite comma-separated numbers, named ``what`` in its error."""
    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(v) for v in text.split(","))
        except ValueError:
            values = ()
        if len(values) != count or not all(math.isfinite(v) for v in values):
            raise argparse.ArgumentTypeError(f"{what} must be {count} comma-separated numbers, got {text!r}")
        return values
    return parse


def image_size(
    low: tuple[int, int], high: tuple[int, int], what: str = "image size"
) -> Callable[[str], tuple[int, int]]:
    """An argparse type: ``WxH`` pixels, each within ``low`` .. ``high``."""
    def parse(text: str) -> tuple[int, int]:
        try:
            w, h = (int(v) for v in text.lower().split("x"))
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} must be WxH, e.g. 320x240, got {text!r}") from None
        if not (low[0] <= w <= high[0] and low[1] <= h <= high[1]):
            raise argparse.ArgumentTypeError(
                f"{what} {w}x{h} is outside {low[0]}x{low[1]} .. {high[0]}x{high[1]}")
        return w, h
    return parse
