"""The atoms of perceptor expressions read as numbers, with the one set of error messages.

Shared by the perception reader (:mod:`agent.protocol.perceptors`) and the ``See`` reader
(:mod:`agent.protocol.see_perceptor`). Each function takes one item of a parsed expression
(an atom ``str`` or a list) and ``what``, the perceptor (and field) it belongs to, which starts
the message of the :class:`~agent.protocol.errors.PerceptorError` raised for a list or for
text that is not a number. Units are the perceptor's own; nothing is converted here.

:data:`ATOM_PATTERN`: the regex text of one atom in the server's canonical spelling (no space,
no parenthesis), used by the fast paths of both readers.
"""

from __future__ import annotations

import math

from agent.protocol.errors import PerceptorError

__all__ = ["ATOM_PATTERN", "atom_int", "atom_number", "atom_vec3"]

#: One atom in canonical spelling, as regex text.
ATOM_PATTERN = r"[^\s()]+"


def atom_number(s: object, what: str) -> float:
    """``float(s)`` of an atom (``nan``/``inf`` accepted); PerceptorError for a list or non-number."""
    if type(s) is not str:
        raise PerceptorError(f"{what}: expected a number, got a list")
    try:
        return float(s)
    except ValueError:
        raise PerceptorError(f"{what}: not a number: {s[:20]!r}") from None


def atom_int(s: object, what: str) -> int:
    """An integer atom (``3``, or a float spelling of a whole number such as ``3.0``); else PerceptorError."""
    if type(s) is not str:
        raise PerceptorError(f"{what}: expected an integer, got a list")
    try:
        return int(s)
    except ValueError:
        pass
    try:
        f = float(s)
    except ValueError:
        raise PerceptorError(f"{what}: not an integer: {s[:20]!r}") from None
    if not math.isfinite(f) or f != int(f):
        raise PerceptorError(f"{what}: not an integer: {s[:20]!r}")
    return int(f)


def atom_vec3(a: object, b: object, c: object, what: str) -> tuple[float, float, float]:
    """Three number atoms as a tuple (x, y, z), each read by :func:`atom_number`."""
    return (atom_number(a, what), atom_number(b, what), atom_number(c, what))
