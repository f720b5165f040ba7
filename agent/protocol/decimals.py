"""Python's ``round(x, decimals)`` for many floats at once, bit for bit: the floats a reader of the
protocol's fixed-decimal numbers (``%.2f`` perceptions, ``%.4f`` hinge effectors) ends up with.

``round(x, n)`` rounds the exact binary value of ``x`` half-to-even to ``n`` decimals and returns
the double nearest that decimal (a zero keeps the sign of ``x``). The fast path here: ``y = x *
10**n`` (one rounding error, at most 2^-53 |y|), ``round(y)`` (half-to-even, an int), divided by
``10**n`` (correctly rounded: the double nearest the decimal). ``round(y)`` can differ from the
exact answer only where ``x * 10**n`` lies within that error of a half-integer; those values, and
NaN, infinities and ``|y| >= 2^20``, go to ``round(x, n)`` itself.
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = ["round_decimals"]

_FAST_LIMIT = 1048576.0  # 2^20: below it the error of y is < 2^-33, far inside the margin below
_HALF_MARGIN = 0.4999999995  # |y - round(y)| below this: y is not near a half-integer


def round_decimals(values: Iterable[float], decimals: int) -> list[float]:
    """``[round(v, decimals) for v in values]``, the same floats (``-0.0`` included), for Python
    floats and ``0 <= decimals <= 15``."""
    scale = 10.0**decimals
    out: list[float] = []
    append = out.append
    for x in values:
        y = x * scale
        if -_FAST_LIMIT < y < _FAST_LIMIT:
            r = round(y)
            if -_HALF_MARGIN < y - r < _HALF_MARGIN:
                append(r / scale if r else x * 0.0)
                continue
        append(round(x, decimals))
    return out
