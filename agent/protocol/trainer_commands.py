"""Trainer commands on the monitor port (docs/server-facts.md §9), both directions: built by a trainer,
parsed by a server.

Builders (``*_command``) return the text of one command; several commands may go into one frame.
Numbers are fixed point with at most 6 decimals (:func:`format_value`), except in the tfswalk
extension :func:`stand_reset_command`, which writes Python's shortest round-trip ``repr`` so the
stub gets every bit. Team tokens are ``Left``/``Right`` (``None`` for a coin-toss kick-off).
World coordinates in metres, angles in degrees.

:func:`parse_trainer_command` turns one parsed S-expression into a typed command
(:data:`TrainerCommand`) with the syntax rules of rcssserver3d 0.7.3: sub-commands are found by
name wherever they stand, the agent command's parts are read in the fixed order pos, move,
battery, temperature, and a malformed command raises :class:`TrainerCommandSyntaxError` (the
server ignores it). What a command does to the game is the server's business
(``server_stub.rules.trainer_commands``); this module knows only the wire format.

Yaw conventions: the ``move`` ROT sets the torso rotation to Rz(ROT): **ROT = 0 faces world +y,
ROT = -90 faces +x**. Headings (``heading_deg``, the monitor snapshots' ``yaw_deg``) use 0 = facing
+x, counter-clockwise, so ``ROT = heading_deg - 90`` (:func:`heading_to_move_rot`).

**tfswalk extensions** (stub only; a real rcssserver3d ignores them as unknown commands):
``(tfswalkSaveState NAME)``, ``(tfswalkRestoreState NAME)`` and ``(tfswalkStandReset NAME (unum N)
(team T) (pos X Y) (rot DEG) [(settle CYCLES)] [(ball X Y Z)] [(joints (NAME DEG) ...)])``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from agent.field import heading_to_yaw_deg
from agent.protocol.play_modes import PLAY_MODES
from agent.protocol.sexp import SExpr

__all__ = [
    "DEFAULT_SETTLE_CYCLES",
    "DROP_BALL",
    "GET_ACK",
    "KILL_SIM",
    "MAX_SETTLE_CYCLES",
    "REQ_FULL_STATE",
    "AgentCommand",
    "AgentTarget",
    "BallCommand",
    "DropBallCommand",
    "GetAckCommand",
    "KickOffCommand",
    "KillCommand",
    "KillSimCommand",
    "PlayModeCommand",
    "ReposCommand",
    "ReqFullStateCommand",
    "RestoreStateCommand",
    "SaveStateCommand",
    "ScoreCommand",
    "SelectCommand",
    "StandResetCommand",
    "TimeCommand",
    "TrainerCommand",
    "TrainerCommandError",
    "TrainerCommandSyntaxError",
    "agent_move_command",
    "agent_pos_command",
    "ball_command",
    "format_value",
    "heading_to_move_rot",
    "kick_off_command",
    "kill_command",
    "move_rot_to_heading",
    "normalize_team",
    "parse_trainer_command",
    "play_mode_command",
    "repos_command",
    "restore_state_command",
    "save_state_command",
    "score_command",
    "select_command",
    "stand_reset_command",
    "time_command",
    "wrap_deg",
]

REQ_FULL_STATE = "(reqfullstate)"
DROP_BALL = "(dropBall)"
KILL_SIM = "(killsim)"
GET_ACK = "(getAck)"
#: ``tfswalkStandReset``: cycles the world settles when the command gives no ``(settle N)``.
DEFAULT_SETTLE_CYCLES = 50
#: ``tfswalkStandReset``: the most settle cycles accepted.
MAX_SETTLE_CYCLES = 5000


class TrainerCommandError(ValueError):
    """A trainer command the server would ignore or misread (unknown play mode, bad team, NaN, …)."""


class TrainerCommandSyntaxError(ValueError):
    """A received trainer command with the wrong shape; ``kind`` names it (for once-per-kind logging)."""

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


# ----------------------------------------------------------------------------- building
def format_value(x: float) -> str:
    """A number as the trainer parser reads it: fixed point, at most 6 decimals, no exponent."""
    value = float(x)
    if not math.isfinite(value):
        raise TrainerCommandError(f"non-finite number {x!r} in a trainer command")
    text = f"{value:.6f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "", "-") else text


def normalize_team(team: str, allow_none: bool = False) -> str:
    """``Left``/``Right`` (also accepts ``left``, ``l``, …); ``None`` too where ``allow_none``."""
    key = str(team).strip().lower()
    if key in ("left", "l"):
        return "Left"
    if key in ("right", "r"):
        return "Right"
    if allow_none and key == "none":
        return "None"
    raise TrainerCommandError(f"team must be Left or Right{' or None' if allow_none else ''}, got {team!r}")


def _unum(unum: int) -> int:
    if isinstance(unum, bool) or not isinstance(unum, int) or not 1 <= unum <= 11:
        raise TrainerCommandError(f"unum must be an int in 1..11, got {unum!r}")
    return unum


def _agent_id(unum: int, team: str) -> str:
    return f"(unum {_unum(unum)})(team {normalize_team(team)})"


def wrap_deg(angle_deg: float) -> float:
    """``angle_deg`` wrapped to (-180, 180]."""
    wrapped = math.fmod(angle_deg + 180.0, 360.0)
    if wrapped <= 0.0:
        wrapped += 360.0
    return wrapped - 180.0


def heading_to_move_rot(heading_deg: float) -> float:
    """Trainer ``move`` ROT for a heading (0 = facing +x): ``heading - 90``, wrapped to (-180, 180]."""
    return wrap_deg(heading_to_yaw_deg(heading_deg))


def move_rot_to_heading(rot_deg: float) -> float:
    """Inverse of :func:`heading_to_move_rot`."""
    return wrap_deg(rot_deg + 90.0)


def agent_pos_command(unum: int, team: str, x_m: float, y_m: float, z_m: float) -> str:
    """``(agent (unum N)(team T)(pos X Y Z))``: torso to world (X, Y, Z), orientation kept."""
    return f"(agent {_agent_id(unum, team)}(pos {format_value(x_m)} {format_value(y_m)} {format_value(z_m)}))"


def agent_move_command(unum: int, team: str, x_m: float, y_m: float, z_m: float, rot_deg: float) -> str:
    """``(agent (unum N)(team T)(move X Y Z ROT))``: torso to (X, Y, Z), rotation Rz(ROT) (ROT 0 = +y)."""
    coords = " ".join(format_value(v) for v in (x_m, y_m, z_m, rot_deg))
    return f"(agent {_agent_id(unum, team)}(move {coords}))"


def ball_command(pos_m: Sequence[float] | None = None, vel_m_s: Sequence[float] | None = None) -> str:
    """``(ball (pos X Y Z)(vel VX VY VZ))``; either part optional (pos alone keeps the velocity!)."""
    if pos_m is None and vel_m_s is None:
        raise TrainerCommandError("ball command needs pos and/or vel")
    parts = []
    for name, vec in (("pos", pos_m), ("vel", vel_m_s)):
        if vec is None:
            continue
        values = list(vec)
        if len(values) != 3:
            raise TrainerCommandError(f"ball {name} needs 3 values, got {len(values)}")
        parts.append(f"({name} {' '.join(format_value(v) for v in values)})")
    return f"(ball {''.join(parts)})"


def play_mode_command(name: str, play_modes: Sequence[str] = PLAY_MODES) -> str:
    """``(playMode NAME)``; NAME must be one of ``play_modes`` exactly (the server ignores others)."""
    if name not in play_modes:
        raise TrainerCommandError(f"unknown play mode {name!r}; known: {', '.join(play_modes)}")
    return f"(playMode {name})"


def kick_off_command(team: str) -> str:
    """``(kickOff Left|Right|None)`` (None = coin toss)."""
    return f"(kickOff {normalize_team(team, allow_none=True)})"


def time_command(game_time_s: float) -> str:
    """``(time T)``: set the game time (T >= 0)."""
    if not game_time_s >= 0:
        raise TrainerCommandError(f"game time must be >= 0, got {game_time_s!r}")
    return f"(time {format_value(game_time_s)})"


def score_command(left: int, right: int) -> str:
    """``(score (left L)(right R))``; both >= 0."""
    for v in (left, right):
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise TrainerCommandError(f"scores must be ints >= 0, got {left!r}, {right!r}")
    return f"(score (left {left})(right {right}))"


def _targeted(verb: str, unum: int | None, team: str | None) -> str:
    if unum is None and team is None:
        return f"({verb})"
    if unum is None or team is None:
        raise TrainerCommandError(f"{verb}: give both unum and team, or neither")
    return f"({verb} {_agent_id(unum, team)})"


def select_command(unum: int | None = None, team: str | None = None) -> str:
    """``(select (unum N)(team T))``; ``unum=-1`` clears the selection; no args = select next."""
    if unum == -1 and team is None:
        return "(select (unum -1))"
    return _targeted("select", unum, team)


def kill_command(unum: int | None = None, team: str | None = None) -> str:
    """``(kill (unum N)(team T))`` or ``(kill)`` (the selected agent). The agent socket stays open."""
    return _targeted("kill", unum, team)


def repos_command(unum: int | None = None, team: str | None = None) -> str:
    """``(repos (unum N)(team T))`` or ``(repos)``: move to the referee's outside position."""
    return _targeted("repos", unum, team)


def _state_name_atom(name: str) -> str:
    if not name or any(c.isspace() or c in "()" for c in name) or not name.isascii():
        raise TrainerCommandError(f"a state name is one ASCII token without spaces or parentheses, got {name!r}")
    return name


def save_state_command(name: str) -> str:
    """tfswalk extension ``(tfswalkSaveState NAME)``: the stub stores its exact physics state as NAME."""
    return f"(tfswalkSaveState {_state_name_atom(name)})"


def restore_state_command(name: str) -> str:
    """tfswalk extension ``(tfswalkRestoreState NAME)``: the stub restores the state saved as NAME."""
    return f"(tfswalkRestoreState {_state_name_atom(name)})"


def stand_reset_command(name: str, unum: int, team: str, x_m: float, y_m: float, rot_deg: float,
                        joints_deg: Mapping[str, float], settle_cycles: int,
                        ball_m: tuple[float, float, float]) -> str:
    """tfswalk extension ``(tfswalkStandReset ...)``: a canonical standing start, saved as ``name``.

    Torso at world (x_m, y_m) with rotation Rz(rot_deg) (the ``move`` convention), the joints at
    ``joints_deg`` (degrees, perceptor names; written sorted by name), ``settle_cycles`` cycles of
    settling, the ball at rest at ``ball_m``. Numbers at full precision (``repr``).
    """
    joints = "".join(f"({n} {v!r})" for n, v in sorted(joints_deg.items()))
    return (f"(tfswalkStandReset {name} (unum {unum})(team {team})(pos {x_m!r} {y_m!r})(rot {rot_deg!r})"
            f"(settle {int(settle_cycles)})(ball {ball_m[0]!r} {ball_m[1]!r} {ball_m[2]!r})(joints {joints}))")


# ------------------------------------------------------------------------------ parsing
@dataclass(frozen=True, slots=True)
class AgentTarget:
    """``(unum N)(team Left|Right)``: one agent by its number and team."""

    unum: int
    team: str


@dataclass(frozen=True, slots=True)
class AgentCommand:
    """``(agent (unum N)(team T) [(pos X Y Z)] [(move X Y Z ROT)] [(battery B)] [(temperature T)])``.

    The parts are read in this fixed order, whatever their order in the text. ``malformed``: the
    first part whose values do not parse; the parts before it hold their values, the later ones
    are None. A server applies the valid parts, then ignores the rest (like rcssserver3d, which
    applies each part as it reads it).
    """

    target: AgentTarget
    pos_m: tuple[float, float, float] | None = None
    move: tuple[float, float, float, float] | None = None  # x_m, y_m, z_m, rot_deg
    battery: float | None = None
    temperature: float | None = None
    malformed: TrainerCommandSyntaxError | None = field(default=None, compare=False)


@dataclass(frozen=True, slots=True)
class BallCommand:
    """``(ball [(pos X Y Z)] [(vel VX VY VZ)])``, at least one of them."""

    pos_m: tuple[float, float, float] | None
    vel_m_s: tuple[float, float, float] | None


@dataclass(frozen=True, slots=True)
class PlayModeCommand:
    """``(playMode NAME)``; whether NAME is a play mode is the server's check."""

    name: str


@dataclass(frozen=True, slots=True)
class KickOffCommand:
    """``(kickOff Left|Right|None)``."""

    team: str


@dataclass(frozen=True, slots=True)
class DropBallCommand:
    """``(dropBall)``."""


@dataclass(frozen=True, slots=True)
class SelectCommand:
    """``(select (unum N)(team T))`` (``target``), ``(select (unum -1))`` (``clear``) or ``(select)`` (the next).

    ``malformed``: the agent named is not a valid target; a server clears the selection and
    ignores the command (the real parser does).
    """

    target: AgentTarget | None = None
    clear: bool = False
    malformed: TrainerCommandSyntaxError | None = field(default=None, compare=False)


@dataclass(frozen=True, slots=True)
class KillCommand:
    """``(kill (unum N)(team T))``, or ``(kill)`` (``target`` None: the selected agent)."""

    target: AgentTarget | None


@dataclass(frozen=True, slots=True)
class ReposCommand:
    """``(repos (unum N)(team T))``, or ``(repos)`` (``target`` None: the selected agent)."""

    target: AgentTarget | None


@dataclass(frozen=True, slots=True)
class TimeCommand:
    """``(time T)``: the game time, s (whether it is >= 0 is the server's check)."""

    game_time_s: float


@dataclass(frozen=True, slots=True)
class ScoreCommand:
    """``(score (left L)(right R))``."""

    left: int
    right: int


@dataclass(frozen=True, slots=True)
class ReqFullStateCommand:
    """``(reqfullstate)``."""


@dataclass(frozen=True, slots=True)
class KillSimCommand:
    """``(killsim)``."""


@dataclass(frozen=True, slots=True)
class GetAckCommand:
    """``(getAck)``."""


@dataclass(frozen=True, slots=True)
class SaveStateCommand:
    """tfswalk ``(tfswalkSaveState NAME)``."""

    name: str


@dataclass(frozen=True, slots=True)
class RestoreStateCommand:
    """tfswalk ``(tfswalkRestoreState NAME)``."""

    name: str


@dataclass(frozen=True, slots=True)
class StandResetCommand:
    """tfswalk ``(tfswalkStandReset NAME (unum N)(team T)(pos X Y)(rot DEG) ...)`` (see :func:`stand_reset_command`).

    ``joints_deg``: the ``(joints (NAME DEG) ...)`` values by name (unknown names are the
    server's check); ``ball_m`` None when the command has no ``(ball X Y Z)``.
    """

    name: str
    target: AgentTarget
    x_m: float
    y_m: float
    rot_deg: float
    settle_cycles: int = DEFAULT_SETTLE_CYCLES
    ball_m: tuple[float, float, float] | None = None
    joints_deg: dict[str, float] = field(default_factory=dict)


#: Every command :func:`parse_trainer_command` returns.
TrainerCommand = (
    AgentCommand | BallCommand | PlayModeCommand | KickOffCommand | DropBallCommand | SelectCommand | KillCommand
    | ReposCommand | TimeCommand | ScoreCommand | ReqFullStateCommand | KillSimCommand | GetAckCommand
    | SaveStateCommand | RestoreStateCommand | StandResetCommand
)


def _sub(args: Sequence[SExpr], name: str) -> list[str] | None:
    """Atoms of the first sub-list ``(name a b ...)`` in ``args``, or None if absent."""
    for a in args:
        if isinstance(a, list) and a and a[0] == name:
            if not all(isinstance(x, str) for x in a[1:]):
                raise TrainerCommandSyntaxError(name, f"nested list inside ({name} ...)")
            return [x for x in a[1:] if isinstance(x, str)]
    return None


def _floats(kind: str, atoms: Sequence[str], n: int) -> tuple[float, ...]:
    if len(atoms) < n:
        raise TrainerCommandSyntaxError(kind, f"({kind} ...) needs {n} numbers, got {len(atoms)}")
    try:
        values = tuple(float(a) for a in atoms[:n])
    except ValueError:
        raise TrainerCommandSyntaxError(kind, f"({kind} ...) has a non-numeric value: {' '.join(atoms[:n])}") from None
    if not all(math.isfinite(v) for v in values):
        raise TrainerCommandSyntaxError(kind, f"({kind} ...) has a non-finite value")
    return values


def _int(kind: str, atom: str) -> int:
    try:
        return int(float(atom))
    except ValueError:
        raise TrainerCommandSyntaxError(kind, f"({kind} ...) expects an integer, got {atom!r}") from None


def _target(args: Sequence[SExpr], kind: str) -> AgentTarget:
    """``(unum N) (team Left|Right)`` anywhere in ``args``; both are mandatory."""
    unum_atoms = _sub(args, "unum")
    team_atoms = _sub(args, "team")
    if not unum_atoms or not team_atoms:
        raise TrainerCommandSyntaxError(kind, "unum and team are mandatory")
    unum = _int(kind, unum_atoms[0])
    team = team_atoms[0]
    if team not in ("Left", "Right"):
        raise TrainerCommandSyntaxError(kind, f"team must be Left or Right, got {team!r}")
    return AgentTarget(unum, team)


def _parse_agent(args: list[SExpr]) -> AgentCommand:
    target = _target(args, "agent")
    atoms = {part: _sub(args, part) for part in ("pos", "move", "battery", "temperature")}
    values: dict[str, tuple[float, ...]] = {}
    malformed: TrainerCommandSyntaxError | None = None
    for part, n in (("pos", 3), ("move", 4), ("battery", 1), ("temperature", 1)):
        given = atoms[part]
        if given is None:
            continue
        try:
            values[part] = _floats(part, given, n)
        except TrainerCommandSyntaxError as exc:
            malformed = exc
            break
    pos, move, battery, temperature = (values.get(p) for p in ("pos", "move", "battery", "temperature"))
    return AgentCommand(target, pos,  # type: ignore[arg-type]
                        move,  # type: ignore[arg-type]
                        battery[0] if battery else None, temperature[0] if temperature else None, malformed)


def _parse_ball(args: list[SExpr]) -> BallCommand:
    pos = _sub(args, "pos")
    vel = _sub(args, "vel")
    pos_m = _floats("pos", pos, 3) if pos is not None else None
    vel_m_s = _floats("vel", vel, 3) if vel is not None else None
    if pos_m is None and vel_m_s is None:
        raise TrainerCommandSyntaxError("ball", "needs (pos X Y Z) and/or (vel VX VY VZ)")
    return BallCommand(pos_m, vel_m_s)  # type: ignore[arg-type]


def _parse_play_mode(args: list[SExpr]) -> PlayModeCommand:
    if not args or not isinstance(args[0], str):
        raise TrainerCommandSyntaxError("playMode", "needs a play-mode name")
    return PlayModeCommand(args[0])


def _parse_kick_off(args: list[SExpr]) -> KickOffCommand:
    if not args or args[0] not in ("Left", "Right", "None"):
        raise TrainerCommandSyntaxError("kickOff", "needs Left, Right or None")
    return KickOffCommand(str(args[0]))


def _parse_select(args: list[SExpr]) -> SelectCommand:
    unum_atoms = _sub(args, "unum")
    if unum_atoms and _int("select", unum_atoms[0]) == -1:
        return SelectCommand(clear=True)
    if unum_atoms is None and _sub(args, "team") is None:
        return SelectCommand()
    try:
        return SelectCommand(target=_target(args, "select"))
    except TrainerCommandSyntaxError as exc:
        return SelectCommand(malformed=exc)


def _optional_target(args: list[SExpr], kind: str) -> AgentTarget | None:
    return _target(args, kind) if args else None


def _parse_time(args: list[SExpr]) -> TimeCommand:
    if not args or not isinstance(args[0], str):
        raise TrainerCommandSyntaxError("time", "needs a time")
    (t,) = _floats("time", [args[0]], 1)
    return TimeCommand(t)


def _parse_score(args: list[SExpr]) -> ScoreCommand:
    left = _sub(args, "left")
    right = _sub(args, "right")
    if not left or not right:
        raise TrainerCommandSyntaxError("score", "needs (left L) and (right R)")
    return ScoreCommand(_int("score", left[0]), _int("score", right[0]))


def _state_name(args: list[SExpr], kind: str) -> str:
    if len(args) != 1 or not isinstance(args[0], str):
        raise TrainerCommandSyntaxError(kind, "needs exactly one NAME atom")
    return args[0]


def _parse_stand_reset(args: list[SExpr]) -> StandResetCommand:
    kind = "tfswalkStandReset"
    if not args or not isinstance(args[0], str):
        raise TrainerCommandSyntaxError(kind, "needs a NAME first")
    name = args[0]
    target = _target(args[1:], kind)
    pos = _sub(args, "pos")
    rot = _sub(args, "rot")
    if pos is None or rot is None:
        raise TrainerCommandSyntaxError(kind, "needs (pos X Y) and (rot DEG)")
    x, y = _floats("pos", pos, 2)
    (rot_deg,) = _floats("rot", rot, 1)
    settle_atoms = _sub(args, "settle")
    settle = _int("settle", settle_atoms[0]) if settle_atoms else DEFAULT_SETTLE_CYCLES
    if not 0 <= settle <= MAX_SETTLE_CYCLES:
        raise TrainerCommandSyntaxError(kind, f"settle must be 0..{MAX_SETTLE_CYCLES} cycles, got {settle}")
    ball_atoms = _sub(args, "ball")
    ball = _floats("ball", ball_atoms, 3) if ball_atoms is not None else None
    joints: dict[str, float] = {}
    for a in args:
        if isinstance(a, list) and a and a[0] == "joints":
            for item in a[1:]:
                if not (isinstance(item, list) and len(item) == 2 and all(isinstance(v, str) for v in item)):
                    raise TrainerCommandSyntaxError("joints", "each joint is (NAME DEG)")
                (joints[str(item[0])],) = _floats("joints", [str(item[1])], 1)
    return StandResetCommand(name, target, x, y, rot_deg, settle, ball, joints)  # type: ignore[arg-type]


_PARSERS = {
    "agent": _parse_agent,
    "ball": _parse_ball,
    "playMode": _parse_play_mode,
    "kickOff": _parse_kick_off,
    "dropBall": lambda args: DropBallCommand(),
    "select": _parse_select,
    "kill": lambda args: KillCommand(_optional_target(args, "kill")),
    "repos": lambda args: ReposCommand(_optional_target(args, "repos")),
    "time": _parse_time,
    "score": _parse_score,
    "reqfullstate": lambda args: ReqFullStateCommand(),
    "killsim": lambda args: KillSimCommand(),
    "getAck": lambda args: GetAckCommand(),
    "tfswalkSaveState": lambda args: SaveStateCommand(_state_name(args, "tfswalkSaveState")),
    "tfswalkRestoreState": lambda args: RestoreStateCommand(_state_name(args, "tfswalkRestoreState")),
    "tfswalkStandReset": _parse_stand_reset,
}


def parse_trainer_command(expr: SExpr) -> TrainerCommand:
    """The typed command of one parsed expression ``(NAME ...)``.

    Raises :class:`TrainerCommandSyntaxError`: kind ``malformed-command`` for something that
    is not ``(NAME ...)``, ``unknown:NAME`` for a name no server here knows, else the part
    that is wrong (``pos``, ``agent``, ``joints``, ...).
    """
    if not isinstance(expr, list) or not expr or not isinstance(expr[0], str):
        raise TrainerCommandSyntaxError("malformed-command", f"not a command: {expr!r}"[:200])
    name = expr[0]
    parser = _PARSERS.get(name)
    if parser is None:
        raise TrainerCommandSyntaxError(f"unknown:{name}", f"unknown trainer command ({name} ...)")
    return parser(expr[1:])  # type: ignore[no-any-return]
