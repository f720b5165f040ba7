"""Effector commands the agent sends (docs/server-facts.md §4).

Every function returns the S-expression text of one command (or several back to back for
:func:`hinge_commands`); the caller concatenates all commands of a cycle into ONE frame.
Numbers are written in fixed point (never exponent notation: FCP-style parsers read numbers
by scanning digits, '.', '-'), trailing zeros stripped.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from functools import cache

from agent.protocol.errors import EffectorError
from agent.robot_types import ROBOT_TYPES, joints_for_type, scene_path

__all__ = [
    "HINGE_DECIMALS",
    "SAY_MAX_CHARS",
    "SYN",
    "beam_command",
    "compact_fixed",
    "hinge_commands",
    "init_command",
    "is_valid_say_message",
    "joint_speed_limits",
    "say_command",
    "scene_command",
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


@cache
def _hinge_table(robot_type: int) -> dict[str, tuple[str, float]]:
    """name (perceptor or effector) -> (effector name, max speed rad/s rounded down to the written digits)."""
    table: dict[str, tuple[str, float]] = {}
    scale = 10**HINGE_DECIMALS
    for j in joints_for_type(robot_type):
        vmax = math.floor(j.max_speed_rad_s * scale) / scale  # so the written text never exceeds the limit
        table[j.perceptor] = (j.effector, vmax)
        table[j.effector] = (j.effector, vmax)
    return table


def joint_speed_limits(robot_type: int) -> dict[str, float]:
    """Perceptor name -> maximum motor speed (rad/s) for ``robot_type``."""
    return {j.perceptor: j.max_speed_rad_s for j in joints_for_type(robot_type)}


def hinge_commands(robot_type: int, speeds_rad_s: Mapping[str, float]) -> str:
    """``(he1 V)(rle3 V)...`` for every entry, speeds clamped to each joint's maximum.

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
        if speed > vmax:
            speed = vmax
        elif speed < -vmax:
            speed = -vmax
        elif speed != speed:
            raise EffectorError(f"speed for {name} is nan")
        s = f"{speed:.4f}".rstrip("0")
        if s.endswith("."):
            s = s[:-1]
        if s == "-0":
            s = "0"
        parts.append(f"({eff} {s})")
    return "".join(parts)
