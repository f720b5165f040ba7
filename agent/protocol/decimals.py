"""Python's ``round(x, decimals)`` for many floats at once, bit for bit: the floats a reader of the
protocol's fixed-decimal numbers (``%.2f`` perceptions, ``%.4f`` hinge effectors) ends up with.

``round(x, n)`` rounds the exact binary value of ``x`` half-to-even to ``n`` decimals and returns
the double nearest that decimal (a zero keeps the sign of ``x``). The fast path here: ``y = x *
10**n`` (one rounding error, at most 2^-53 |y|), ``round(y)`` (half-to-even, an int), divided by
``10**n`` (correctly rounded: the double nearest the decimal). ``round(y)`` can differ from the
exact answer only where ``x * 10**n`` lies within that error of a half-integer; those values, and
NaN, infinities and ``|y| >= 2^20``, go to ``round(x, n)`` itself.

``round(y)`` is taken as ``(y + 1.5 * 2^52) - 1.5 * 2^52``: for ``|y| < 2^20`` the sum lies in
``[2^52, 2^53)``, where the doubles are the integers, so the addition rounds ``y`` half-to-even to
an integer, as ``round(y)`` does, and the subtraction is exact; the same integer as a float (its
division by ``10**n`` is the int's), without a call per value.
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = ["clamp_round_decimals", "round_decimals"]

_FAST_LIMIT = 1048576.0  # 2^20: below it the error of y is < 2^-33, far inside the margin below
_HALF_MARGIN = 0.4999999995  # |y - round(y)| below this: y is not near a half-integer
_ROUND_MAGIC = 6755399441055744.0  # 1.5 * 2^52: (y + it) - it is y rounded half-to-even, |y| < 2^51


def round_decimals(values: Iterable[float], decimals: int, signed_zero: bool = True) -> list[float]:
    """``[round(v, decimals) for v in values]``, the same floats (``-0.0`` included), for Python
    floats and ``0 <= decimals <= 15``; ``signed_zero`` False: ``[round(v, decimals) + 0.0 ...]``
    (a zero comes back ``0.0`` whatever the sign of ``v``, as a writer prints it)."""
    scale = 10.0**decimals
    lim, margin, magic = _FAST_LIMIT, _HALF_MARGIN, _ROUND_MAGIC
    if not signed_zero:
        # r is never -0.0 (a sum's zero rounds to +0.0), so only the slow path needs the + 0.0
        return [(r / scale if -margin < y - (r := (y + magic) - magic) < margin else round(x, decimals) + 0.0)
                if -lim < (y := x * scale) < lim else round(x, decimals) + 0.0
                for x in values]
    # per value: y = x * scale; r = y rounded half-to-even (exact below lim); r / scale where y is
    # not near a half-integer (a zero keeps x's sign: x * 0.0), else round(x, decimals) itself
    return [((r / scale if r else x * 0.0) if -margin < y - (r := (y + magic) - magic) < margin
             else round(x, decimals))
            if -lim < (y := x * scale) < lim else round(x, decimals)
            for x in values]


def clamp_round_decimals(values: Iterable[float], limits: Iterable[float], decimals: int) -> list[float]:
    """``round_decimals(clamped, decimals, signed_zero=False)`` of each value clamped to +-its limit
    (``limit if v > limit else -limit if v < -limit else v``; NaN stays NaN) in one pass: the
    same floats as the two steps."""
    scale = 10.0**decimals
    fast, margin, magic = _FAST_LIMIT, _HALF_MARGIN, _ROUND_MAGIC
    return [(r / scale if -margin < y - (r := (y + magic) - magic) < margin else round(c, decimals) + 0.0)
            if -fast < (y := (c := (lim if v > lim else -lim if v < -lim else v)) * scale) < fast
            else round(c, decimals) + 0.0
            for v, lim in zip(values, limits, strict=True)]
