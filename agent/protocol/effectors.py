"""Effector commands (docs/server-facts.md §4), both directions: built by an agent, read by a server.

Building: every function returns the S-expression text of one command (or several back to back for
:func:`hinge_commands`); the caller concatenates all commands of a cycle into ONE frame.
Numbers are written in fixed point (never exponent notation: FCP-style parsers read numbers
by scanning digits, '.', '-'), trailing zeros stripped.

Reading: :func:`parse_effector_frame` splits a frame the way rcssserver3d 0.7.3 realises it (a flat
hinge frame by a regex fast path, anything else by the S-expression parser; an unbalanced ``(``
drops the frame, an extra ``)`` keeps the part before it); the stub's agent port applies the result.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from functools import cache
from typing import Any

from agent.protocol import sexp
from agent.protocol.errors import EffectorError, ParseError
from agent.robot_types import ROBOT_TYPES, joint_by_effector, joints_for_type, scene_path

__all__ = [
    "FAST_EFFECTOR_FRAME",
    "FAST_EFFECTOR_ITEM",
    "HINGE_DECIMALS",
    "SAY_MAX_CHARS",
    "SYN",
    "beam_command",
    "clamp_hinge_speed",
    "EffectorCommand",
    "atom_float",
    "compact_fixed",
    "hinge_commands",
    "hinge_effector_table",
    "init_command",
    "is_valid_say_message",
    "joint_speed_limits",
    "written_speed_limit",
    "written_speed_limits",
    "parse_effector_frame",
    "say_command",
    "scene_command",
    "sub_values",
]

#: The sync-mode "I am done with this cycle" command.
SYN = "(syn)"
#: Decimals written for hinge speeds (1e-4 rad/s is far below anything the motor resolves).
HINGE_DECIMALS = 4
#: Longest ``say`` message the server accepts.
SAY_MAX_CHARS = 20

_SAY_RE = re.compile(r"[!-'*-~]{1,20}")
_NAME_RE = re.compile(r"[!-'*-~]+")


def compact_fixed(x: float, decimals: int = HINGE_DECIMALS) -> str:
    """Fixed-point text with at most ``decimals`` digits, trailing zeros and '-0' removed.

    ``compact_fixed(0.10000) == '0.1'``, ``compact_fixed(-0.00001) == '0'``, ``compact_fixed(2.0) == '2'``.
    Raises :class:`EffectorError` for nan/inf (the server would write them into ODE).
    """
    if not math.isfinite(x):
        raise EffectorError(f"number must be finite, got {x!r}")
    s = f"{x:.{decimals}f}"
    if "." in s:
        s = s.rstrip("0").rstrip(".")
    if s == "-0":
        s = "0"
    return s


def scene_command(robot_type: int = 0) -> str:
    """``(scene rsg/agent/nao/nao_hetero.rsg T)``; EffectorError for a type outside 0-4."""
    if robot_type not in ROBOT_TYPES:
        raise EffectorError(f"robot type must be one of {ROBOT_TYPES}, got {robot_type!r}")
    return f"(scene {scene_path(robot_type)})"


def init_command(unum: int, team: str) -> str:
    """``(init (unum N)(teamname NAME))``; unum 0 lets the server choose; NAME one token."""
    if isinstance(unum, bool) or not isinstance(unum, int) or not 0 <= unum <= 11:
        raise EffectorError(f"unum must be an integer 0-11 (0 = server assigns), got {unum!r}")
    if not isinstance(team, str) or _NAME_RE.fullmatch(team) is None:
        raise EffectorError(
            f"team name must be one token of printable ASCII without spaces or parentheses, got {team!r}"
        )
    return f"(init (unum {unum})(teamname {team}))"


def beam_command(x_m: float, y_m: float, rot_deg: float) -> str:
    """``(beam X Y ROT)`` in the team's own frame (own goal at -x), ROT 0 = facing the opponent goal.

    The server obeys it only in BeforeKickOff/Goal_Left/Goal_Right; the agent loop warns otherwise.
    """
    return f"(beam {compact_fixed(x_m)} {compact_fixed(y_m)} {compact_fixed(rot_deg)})"


def is_valid_say_message(message: str) -> bool:
    """The ``say`` rule (docs/server-facts.md §3.2): 1-20 chars of printable ASCII 0x21-0x7E except '(' and ')'.

    The server drops any other message; :func:`say_command` refuses it.
    """
    return isinstance(message, str) and _SAY_RE.fullmatch(message) is not None


def say_command(message: str) -> str:
    """``(say MSG)`` for a message that passes :func:`is_valid_say_message`, else EffectorError."""
    if not is_valid_say_message(message):
        raise EffectorError(
            f"say message must be 1-{SAY_MAX_CHARS} printable ASCII characters without space or "
            f"parentheses, got {message!r}"
        )
    return f"(say {message})"


def written_speed_limit(max_speed_rad_s: float) -> float:
    """The largest hinge speed (rad/s) an agent writes for a joint whose motor takes ``max_speed_rad_s``:
    the limit rounded down to :data:`HINGE_DECIMALS` decimals, so the written text never exceeds it
    (type 2's ankle pitch: 8.80667 -> 8.8066; the 6.13954 of the other joints -> 6.1395)."""
    scale = 10**HINGE_DECIMALS
    return math.floor(max_speed_rad_s * scale) / scale


def clamp_hinge_speed(speed_rad_s: float, limit_rad_s: float) -> float:
    """``speed_rad_s`` clamped to +-``limit_rad_s`` (a :func:`written_speed_limit`); +-inf clamps,
    nan -> :class:`EffectorError`. The one clamp of a hinge command: :func:`hinge_commands` writes
    it and the trainer's in-process engine (``trainer.engines.inprocess.wire_speeds``) applies it."""
    if speed_rad_s > limit_rad_s:
        return limit_rad_s
    if speed_rad_s < -limit_rad_s:
        return -limit_rad_s
    if speed_rad_s != speed_rad_s:
        raise EffectorError("hinge speed is nan")
    return speed_rad_s


@cache
def _hinge_table(robot_type: int) -> dict[str, tuple[str, float]]:
    """name (perceptor or effector) -> (effector name, :func:`written_speed_limit` of the joint, rad/s)."""
    table: dict[str, tuple[str, float]] = {}
    for j in joints_for_type(robot_type):
        vmax = written_speed_limit(j.max_speed_rad_s)
        table[j.perceptor] = (j.effector, vmax)
        table[j.effector] = (j.effector, vmax)
    return table


def joint_speed_limits(robot_type: int) -> dict[str, float]:
    """Perceptor name -> maximum motor speed (rad/s) for ``robot_type``."""
    return {j.perceptor: j.max_speed_rad_s for j in joints_for_type(robot_type)}


def written_speed_limits(robot_type: int) -> dict[str, float]:
    """Perceptor name -> :func:`written_speed_limit` (rad/s) of every hinge of ``robot_type``."""
    return {j.perceptor: written_speed_limit(j.max_speed_rad_s) for j in joints_for_type(robot_type)}


def hinge_commands(robot_type: int, speeds_rad_s: Mapping[str, float]) -> str:
    """``(he1 V)(rle3 V)...`` for every entry, speeds clamped by :func:`clamp_hinge_speed` to each
    joint's :func:`written_speed_limit`.

    Keys: perceptor names (``rlj3``) or effector names (``rle3``). Unknown joint or a
    nan speed -> :class:`EffectorError` (+-inf is clamped). Order = the mapping's order.
    Written with :data:`HINGE_DECIMALS` (4) decimals, trailing zeros stripped.
    """
    if robot_type not in ROBOT_TYPES:
        raise EffectorError(f"robot type must be one of {ROBOT_TYPES}, got {robot_type!r}")
    table = _hinge_table(robot_type)
    parts = []
    for name, speed in speeds_rad_s.items():
        entry = table.get(name)
        if entry is None:
            raise EffectorError(f"robot type {robot_type} has no joint {name!r}")
        eff, vmax = entry
        if speed != speed:
            raise EffectorError(f"speed for {name} is nan")
        s = f"{clamp_hinge_speed(speed, vmax):.4f}".rstrip("0")
        if s.endswith("."):
            s = s[:-1]
        if s == "-0":
            s = "0"
        parts.append(f"({eff} {s})")
    return "".join(parts)


# ----------------------------------------------------------------- the other direction: reading a frame
# Fast path for the common frame ``(he1 0.1)(lle3 -0.2)...(syn)``: a full match guarantees
# balanced, flat expressions, so a regex scan gives exactly what the general parser would.
FAST_EFFECTOR_FRAME = re.compile(rb"(?:\([a-z]+[0-9]* [-+0-9.eE]+\)|\((?:syn|pass)\))*")
FAST_EFFECTOR_ITEM = re.compile(rb"\(([a-z]+[0-9]*)(?: ([-+0-9.eE]+))?\)")


@cache
def hinge_effector_table(robot_type: int) -> dict[bytes, str]:
    """Effector name (bytes) -> perceptor name of every hinge of ``robot_type``."""
    return {name.encode("ascii"): joint.perceptor for name, joint in joint_by_effector(robot_type).items()}


#: one effector of a frame: (predicate, arguments)
EffectorCommand = tuple[str, list[Any]]


def _balance_error(text: str) -> tuple[str, int] | None:
    """('extra', position) for a ``)`` without its ``(``; ('open', depth) if ``(`` stay open; None if balanced."""
    depth = 0
    for i, ch in enumerate(text):
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
            if depth < 0:
                return ("extra", i)
    return ("open", depth) if depth else None


def parse_effector_frame(data: bytes) -> tuple[list[EffectorCommand], str | None]:
    """Split one agent frame into ``(predicate, arguments)`` commands.

    Returns the commands to apply and a problem description (None if the frame was clean).
    Arguments are atoms (``str``) or nested lists, as :func:`agent.protocol.sexp.parse` gives them.
    Unbalanced ``(``: nothing applied. Extra ``)``: the part before it applied.
    """
    if FAST_EFFECTOR_FRAME.fullmatch(data):
        return [(m.group(1).decode("ascii"), [] if m.group(2) is None else [m.group(2).decode("ascii")])
                for m in FAST_EFFECTOR_ITEM.finditer(data)], None
    problem: str | None = None
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError as exc:
        return [], f"non-ASCII byte at {exc.start}: frame ignored"
    bal = _balance_error(text)
    if bal is not None and bal[0] == "open":
        return [], f"unbalanced '(' ({bal[1]} left open): frame ignored"
    if bal is not None:
        problem = f"badly formed s-expression: extra ')' at byte {bal[1]}; the part before it applied"
        text = text[: bal[1]]
    if not text.strip():
        return [], problem or "empty frame"
    try:
        exprs = sexp.parse(text)
    except ParseError as exc:
        return [], f"{exc}: frame ignored"
    commands: list[EffectorCommand] = []
    for expr in exprs:
        if isinstance(expr, list) and expr and isinstance(expr[0], str):
            commands.append((expr[0], expr[1:]))
        else:
            problem = problem or f"ignored expression {sexp.dumps(expr)!r} without a predicate name"
    return commands, problem


def atom_float(atom: Any) -> float | None:
    """A finite number from an atom, else None."""
    if not isinstance(atom, str):
        return None
    try:
        value = float(atom)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def sub_values(args: list[Any], key: str) -> list[Any] | None:
    """The values of sub-list ``(key v...)`` in ``args`` (first match), or None."""
    for a in args:
        if isinstance(a, list) and a and a[0] == key:
            return a[1:]
    return None
