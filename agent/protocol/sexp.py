"""S-expressions as written by rcssserver3d (agent and monitor ports).

``parse`` returns every top-level expression of a frame as nested lists of ``str`` atoms;
numbers stay text (the caller converts: ``float`` accepts ``-0.00``, ``nan`` and
``-4.37114e-08``). Grammar: ``frame := ws* (list ws*)+``, ``list := '(' ws* (item ws*)* ')'``,
``item := atom | list``, atom = one or more printable ASCII characters other than space
and parentheses; whitespace = space, tab, CR, LF, FF, VT. Anything else -- an empty frame,
unbalanced parentheses, a non-ASCII byte, another control character, an atom outside
parentheses, nesting deeper than :data:`MAX_DEPTH` -- raises :class:`ParseError` with the
byte position.

Speed: frames in the canonical form (printable ASCII, no ``"`` or ``\\``) are rewritten into
JSON with a few ``str.replace`` passes and decoded by the C JSON parser; everything else,
and every error, goes through the reference tokenizer (one compiled regex), which also
produces the error positions. Both give identical trees (tested).
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Sequence
from decimal import Decimal

from agent.protocol.errors import ParseError

__all__ = [
    "MAX_DEPTH",
    "SExpr",
    "dumps",
    "dumps_all",
    "format_fixed",
    "format_g",
    "format_number",
    "is_atom",
    "parse",
    "parse_reference",
]

SExpr = str | list["SExpr"]

#: Deepest nesting accepted (the server's frames nest <= 12 levels).
MAX_DEPTH = 200

_TOKEN_RE = re.compile(r"\(|\)|[^\s()]+", re.ASCII)
_BAD_CHAR_RE = re.compile(r"[^\x20-\x7e\t\n\r\f\v]")
_ATOM_RE = re.compile(r"[!-'*-~]+")
_NON_PAREN_RE = re.compile(r"[^()]+")
_json_loads = json.loads


def _to_text(data: bytes | bytearray | memoryview | str) -> str:
    if isinstance(data, str):
        if not data.isascii():
            pos = next(i for i, ch in enumerate(data) if ord(ch) > 0x7F)
            raise ParseError(f"non-ASCII character {data[pos]!r}", len(data[:pos].encode("utf-8")))
        return data
    raw = bytes(data)
    if not raw.isascii():
        pos = next(i for i, b in enumerate(raw) if b > 0x7F)
        raise ParseError(f"non-ASCII byte 0x{raw[pos]:02x}", pos)
    return raw.decode("ascii")


def _depth_within_limit(text: str) -> bool:
    """True if the parenthesis nesting of ``text`` is <= MAX_DEPTH (balanced text assumed)."""
    if text.count("(") <= MAX_DEPTH:
        return True
    parens = _NON_PAREN_RE.sub("", text)
    for _ in range(MAX_DEPTH):
        parens = parens.replace("()", "")
        if not parens:
            return True
    return False


def _parse_canonical(text: str) -> list[SExpr] | None:
    """JSON-rewrite fast path; None when it cannot decide (the reference parser then runs)."""
    if "  " in text:
        text = " ".join(text.split())  # printable text: the only whitespace is ' '
    else:
        text = text.strip(" ")
    s = text.replace("( ", "(").replace(" )", ")").replace(") ", ")").replace(" (", "(")
    # Every gap between two delimiters becomes a JSON string (possibly empty) ...
    s = s.replace(" ", '","').replace("(", '",["').replace(")", '"],"')
    # ... and the empty ones are dropped again.
    s = ('["' + s + '"]').replace('[""]', "[]").replace(',""', "").replace('"",', "")
    try:
        result = _json_loads(s)
    except (ValueError, RecursionError):
        return None
    if not result:
        return None
    for item in result:
        if type(item) is not list:
            return None
    if not _depth_within_limit(text):
        return None
    return result


def parse_reference(text: str) -> list[SExpr]:
    """Reference tokenizer/parser over ASCII text; raises ParseError with the position."""
    bad = _BAD_CHAR_RE.search(text)
    if bad is not None:
        raise ParseError(f"control character {bad.group()!r} in frame", bad.start())
    top: list[SExpr] = []
    cur: list[SExpr] = top
    stack: list[list[SExpr]] = []
    opens: list[int] = []
    for m in _TOKEN_RE.finditer(text):
        tok = m.group()
        if tok == "(":
            if len(stack) >= MAX_DEPTH:
                raise ParseError(f"nesting deeper than {MAX_DEPTH} levels", m.start())
            new: list[SExpr] = []
            cur.append(new)
            stack.append(cur)
            opens.append(m.start())
            cur = new
        elif tok == ")":
            if not stack:
                raise ParseError("unexpected ')' without a matching '('", m.start())
            cur = stack.pop()
            opens.pop()
        else:
            if not stack:
                raise ParseError(f"text outside parentheses: {tok[:20]!r}", m.start())
            cur.append(tok)
    if stack:
        raise ParseError(f"unbalanced parentheses: '(' at byte {opens[-1]} is never closed", len(text))
    if not top:
        raise ParseError("empty frame", 0)
    return top


def parse(data: bytes | bytearray | memoryview | str) -> list[SExpr]:
    """All top-level expressions of one frame, atoms as ``str``.

    Raises :class:`ParseError` (with ``position``) on malformed input, never anything else.
    """
    text = _to_text(data)
    if text.isprintable() and '"' not in text and "\\" not in text:
        result = _parse_canonical(text)
        if result is not None:
            return result
    return parse_reference(text)


def is_atom(s: str) -> bool:
    """True if ``s`` can be written as one atom (non-empty printable ASCII, no space or parens)."""
    return _ATOM_RE.fullmatch(s) is not None


def dumps(expr: SExpr | Sequence[object] | int | float) -> str:
    """Write one expression like the server does: ``(name item item ...)``, single spaces.

    Lists/tuples become parenthesised lists; ``str`` atoms are written as they are
    (``ValueError`` unless :func:`is_atom`); ints/floats via :func:`format_number`.
    """
    if isinstance(expr, str):
        if _ATOM_RE.fullmatch(expr) is None:
            raise ValueError(f"not a valid S-expression atom: {expr!r}")
        return expr
    if isinstance(expr, bool):
        raise ValueError("booleans have no S-expression form")
    if isinstance(expr, int | float):
        return format_number(expr)
    if isinstance(expr, list | tuple):
        return "(" + " ".join(dumps(e) for e in expr) + ")"  # type: ignore[arg-type]
    raise ValueError(f"cannot write {type(expr).__name__} as an S-expression")


def dumps_all(exprs: Sequence[SExpr]) -> str:
    """Several top-level expressions back to back, without separators (like a server frame)."""
    return "".join(dumps(e) for e in exprs)


def format_number(x: int | float, decimals: int | None = None) -> str:
    """Compact number text that never uses exponent notation.

    Integers (and integral floats) as integers (``-0.0`` -> ``-0``); other floats, when
    ``decimals`` is None, with the shortest digits that round-trip exactly
    (``float(format_number(x)) == x``), written positionally (``1e-08`` -> ``0.00000001``);
    with ``decimals`` given, fixed-point like the server's ``%.2f`` (see :func:`format_fixed`).
    ``nan``/``inf``/``-inf`` as such.
    """
    if isinstance(x, bool):
        raise ValueError("booleans are not numbers here")
    if isinstance(x, int):
        return str(x)
    if decimals is not None:
        return format_fixed(x, decimals)
    if not math.isfinite(x):
        return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")
    r = repr(x)
    if "e" in r or "E" in r:
        r = format(Decimal(r), "f")
    if r.endswith(".0"):
        r = r[:-2]
    return r


def format_fixed(x: float, decimals: int) -> str:
    """Fixed-point with exactly ``decimals`` digits (``%.{decimals}f``; ``-0.00`` kept, like the server)."""
    if decimals < 0:
        raise ValueError(f"decimals must be >= 0, got {decimals}")
    return f"{x:.{decimals}f}"


def format_g(x: float) -> str:
    """C++ default ``ostream`` formatting (``%g``, 6 significant digits) as the monitor port writes it.

    Examples: ``-4.37114e-08``, ``-0``, ``0.9983``, ``6.27999``, ``1e+06``.
    """
    return format(x, "g")
