# ruff: noqa: UP031  (printf-style formatting on purpose: it is the C %.2f of the real server, and fast)
"""Writes the agent's perception frame exactly as rcssserver3d 0.7.3 does (docs/server-facts.md §3.1-§3.2, §3.4).

The writing direction of the perception protocol (the stub's agent port, in-process trials);
:mod:`agent.protocol.perceptors` (with :mod:`agent.protocol.see_perceptor` for ``See``) is the
reading direction.

Order: ``time, GS, [hear...], GYR, ACC, HJ hj1, HJ hj2, [See], HJ raj1..laj4, HJ rlj1..rlj5,
[FRP rf], HJ rlj6, ([FRP rf1], HJ rlj7), HJ llj1..llj5, [FRP lf], HJ llj6, ([FRP lf1], HJ llj7)``.
Top-level predicates are concatenated without separators; inside a predicate sub-lists are
separated by one space; every float has exactly 2 decimals (C ``%.2f``: ``-0.00`` for small
negatives, Python's ``%`` formatting rounds identically). Per robot type the constant text is
pre-computed into a few ``%``-format segments, so one frame is a handful of format operations.

Units: ``now``/``t`` s, GYR deg/s (torso frame), ACC m/s^2 (torso frame), HJ deg, FRP centre m
and force N in the foot frame; See (:func:`format_see`) polar coordinates in the head frame:
distance m, horizontal and vertical angle deg. What is seen, and where, is the server's to decide
(the stub's vision); this module only writes it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import cache

from agent.robot_types import joints_for_type

__all__ = ["PerceptionTemplate", "format_gs", "format_hear", "format_see", "template_for_type"]

_FRP = "(FRP (n %s) (c %%.2f %%.2f %%.2f) (f %%.2f %%.2f %%.2f))"
_GYR_ACC = "(GYR (n torso) (rt %.2f %.2f %.2f))(ACC (n torso) (a %.2f %.2f %.2f))"
_LINE_POL = "(L (pol %.2f %.2f %.2f) (pol %.2f %.2f %.2f))"


class _NamedPolFormats(dict[str, str]):
    """``(NAME (pol %.2f %.2f %.2f))`` per name, made on first use (a name's ``%`` escaped)."""

    def __missing__(self, name: str) -> str:
        fmt = "(" + name.replace("%", "%%") + " (pol %.2f %.2f %.2f))"
        self[name] = fmt
        return fmt


_NAMED_POL = _NamedPolFormats()
#: ``(P (team T) (id N) (PART (pol ...)) ...)`` formats by (team, unum, *parts), at most _MAX_PLAYER_FORMATS
_PLAYER_FORMATS: dict[tuple[object, ...], str] = {}
_MAX_PLAYER_FORMATS = 4096


def format_gs(score_left: int, score_right: int, game_time_s: float, play_mode: str,
              unum: int | None = None, team_side: str | None = None) -> str:
    """``(GS [(unum N) (team left)] (sl L) (sr R) (t T) (pm MODE))``.

    Pass ``unum``/``team_side`` only for the one GS after a successful init that reports them.
    """
    if unum is not None:
        return "(GS (unum %d) (team %s) (sl %d) (sr %d) (t %.2f) (pm %s))" % (
            unum, team_side or "none", score_left, score_right, game_time_s, play_mode)
    return "(GS (sl %d) (sr %d) (t %.2f) (pm %s))" % (score_left, score_right, game_time_s, play_mode)


def format_hear(team_name: str, game_time_s: float, direction_deg: float | None, message: str) -> str:
    """``(hear TEAM T self MSG)`` (direction None = own message) or ``(hear TEAM T DIR MSG)``."""
    if direction_deg is None:
        return "(hear %s %.2f self %s)" % (team_name, game_time_s, message)
    return "(hear %s %.2f %.2f %s)" % (team_name, game_time_s, direction_deg, message)


def format_see(objects: Sequence[str], players: Sequence[tuple[str, int, Sequence[str]]], n_lines: int,
               values: Sequence[float]) -> str:
    """``(See (NAME (pol d h v)) ... (P (team T) (id N) (PART (pol d h v)) ...) ... (L (pol ..) (pol ..)) ...)``.

    ``objects``: the names of the seen landmarks and the ball, in report order; ``players``:
    (team name, unum, the names of its seen body parts) in report order (one with no parts is not
    written); ``n_lines``: the seen field lines. ``values``: the polar coordinates (head
    frame: distance m, horizontal deg + left, vertical deg + up) in the same order, 3 per object,
    3 per player part, then 6 per line (start, end). Every number with 2 decimals (C ``%.2f``),
    one space between items; ``(See)`` when nothing is seen.
    """
    named = _NAMED_POL
    fmts = [named[name] for name in objects]
    player_formats = _PLAYER_FORMATS
    for team, unum, parts in players:
        if parts:
            key = (team, unum, *parts)
            fmt = player_formats.get(key)
            if fmt is None:
                if len(player_formats) >= _MAX_PLAYER_FORMATS:
                    player_formats.clear()
                fmt = f"(P (team {team}) (id {unum}) ".replace("%", "%%") + " ".join([named[p] for p in parts]) + ")"
                player_formats[key] = fmt
            fmts.append(fmt)
    if n_lines:
        fmts.extend([_LINE_POL] * n_lines)
    if not fmts:
        return "(See)"
    return ("(See " + " ".join(fmts) + ")") % tuple(values)


class PerceptionTemplate:
    """Pre-computed text of one robot type's perception; :meth:`body` fills in the numbers.

    ``joint_names``: HJ names in server order. The HJ block is split into segments at the places
    where optional perceptors go: See after hj2, the foot FRPs after lj5 (and the toe FRPs after
    lj6 for type 4).
    """

    __slots__ = ("robot_type", "joint_names", "_segments", "_inserts", "_formats")

    def __init__(self, robot_type: int) -> None:
        joints = joints_for_type(robot_type)
        self.robot_type = robot_type
        self.joint_names: tuple[str, ...] = tuple(j.perceptor for j in joints)
        # insertion key after each joint name
        after = {"hj2": "see", "rlj5": "rf", "llj5": "lf"}
        if robot_type == 4:
            after.update({"rlj6": "rf1", "llj6": "lf1"})
        segments: list[tuple[str, int, int]] = []  # (format, start index, end index)
        inserts: list[str] = []
        start = 0
        fmt = ""
        for i, name in enumerate(self.joint_names):
            fmt += "(HJ (n %s) (ax %%.2f))" % name
            key = after.get(name)
            if key is not None:
                segments.append((fmt, start, i + 1))
                inserts.append(key)
                fmt = ""
                start = i + 1
        segments.append((fmt, start, len(self.joint_names)))
        self._segments = tuple(segments)
        self._inserts = tuple(inserts)
        #: whole-body format per tuple of optional perceptors present (See, feet)
        self._formats: dict[tuple[str, ...], str] = {}

    def body(self, gyro_deg_s: Sequence[float], accel_m_s2: Sequence[float], angles_deg: Sequence[float],
             see: str, foot_forces: Mapping[str, tuple[Sequence[float], Sequence[float]]]) -> str:
        """GYR, ACC, the HJs with See and FRP in place. ``angles_deg`` in :attr:`joint_names` order.

        ``foot_forces`` maps 'lf'/'rf'('lf1'/'rf1') to (centre_m, force_n); a missing key = no contact.
        """
        fmt, args = self._body_format_args(gyro_deg_s, accel_m_s2, angles_deg, see, foot_forces)
        return fmt % tuple(args)

    def _body_format_args(self, gyro_deg_s: Sequence[float], accel_m_s2: Sequence[float],
                          angles_deg: Sequence[float], see: str,
                          foot_forces: Mapping[str, tuple[Sequence[float], Sequence[float]]]) -> tuple[str, list]:
        """The body's format string (cached per combination of See/feet present) and its arguments."""
        g = gyro_deg_s
        a = accel_m_s2
        args: list = [g[0], g[1], g[2], a[0], a[1], a[2]]
        angles = angles_deg if isinstance(angles_deg, (list, tuple)) else list(angles_deg)
        inserts = self._inserts
        present: list[str] = []
        for k, (_, lo, hi) in enumerate(self._segments):
            args.extend(angles[lo:hi])
            if k < len(inserts):
                key = inserts[k]
                if key == "see":
                    if see:
                        args.append(see)
                        present.append(key)
                else:
                    ff = foot_forces.get(key)
                    if ff is not None:
                        c, f = ff
                        args.extend((c[0], c[1], c[2], f[0], f[1], f[2]))
                        present.append(key)
        shape = tuple(present)
        fmt = self._formats.get(shape)
        if fmt is None:
            parts = [_GYR_ACC]
            for k, (seg, _, _) in enumerate(self._segments):
                parts.append(seg)
                if k < len(inserts) and inserts[k] in shape:
                    parts.append("%s" if inserts[k] == "see" else _frp_format(inserts[k]))
            fmt = "".join(parts)
            self._formats[shape] = fmt
        return fmt, args

    def frame(self, now_s: float, gs: str, hears: Sequence[str], gyro_deg_s: Sequence[float],
              accel_m_s2: Sequence[float], angles_deg: Sequence[float], see: str,
              foot_forces: Mapping[str, tuple[Sequence[float], Sequence[float]]]) -> str:
        """The whole perception string (time, GS, hear..., body)."""
        fmt, args = self._body_format_args(gyro_deg_s, accel_m_s2, angles_deg, see, foot_forces)
        return ("(time (now %.2f))%s" + fmt) % (now_s, "".join((gs, *hears)) if hears else gs, *args)


@cache
def _frp_format(name: str) -> str:
    return _FRP % name


@cache
def template_for_type(robot_type: int) -> PerceptionTemplate:
    """The (shared, immutable) template of ``robot_type``."""
    return PerceptionTemplate(robot_type)
