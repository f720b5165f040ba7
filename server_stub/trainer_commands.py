"""Trainer commands received on the monitor port, applied with rcssserver3d 0.7.3 semantics.

Reference §9 and ``tests/fixtures/trainer_effects.txt`` (the real server's effect of each
command). A frame may hold several commands; they are applied in order. Unknown or malformed
commands are logged (once per kind) and ignored, like the real server ignores them; nothing in
a frame can raise out of :meth:`TrainerCommands.apply_frame`.

Team tokens are ``Left``/``Right``/``None`` (capitalised). World coordinates, metres, degrees.

**tfswalk extension** (not in the real server; a real rcssserver3d ignores these commands
silently as unknown, so a trainer may send them unconditionally but must know it talks to the
stub to rely on them): ``(tfswalkSaveState NAME)`` stores the exact physics state of the whole
world (``NaoWorld.save_state()``: bodies, joints, ball, the held joint velocity commands) under
NAME; ``(tfswalkRestoreState NAME)`` restores it bit for bit, so every trial can start from the
same state. The game state (play mode, times) is not part of it. The full-state predicate list
does not advertise the extension (it stays identical to the real server's).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from agent import field
from agent.protocol.errors import ProtocolError
from agent.protocol.sexp import SExpr, parse

__all__ = ["DROP_BALL_CLEAR_RADIUS_M", "TrainerCommands"]

log = logging.getLogger(__name__)

#: dropBall: robots with a body part closer than this to the ball are moved away (FreeKickDistance).
DROP_BALL_CLEAR_RADIUS_M = field.FREE_KICK_DISTANCE_M
#: dropBall: distance in x behind the ball at which a moved robot's torso is put
#: (FreeKickMoveDist; observed: 2.5 m).
DROP_BALL_MOVE_BACK_M = field.FREE_KICK_MOVE_DIST_M
_HALF_LENGTH_M = field.FIELD_HALF_LENGTH_M
_HALF_WIDTH_M = field.FIELD_HALF_WIDTH_M
_PENALTY_DEPTH_M = field.PENALTY_LENGTH_M
_PENALTY_HALF_WIDTH_M = field.PENALTY_AREA_HALF_WIDTH_M
_BALL_RADIUS_M = field.BALL_RADIUS_M


class _BadCommand(ValueError):
    """A command with the wrong shape; ``kind`` names it for once-per-kind logging."""

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


def _sub(args: Sequence[SExpr], name: str) -> list[str] | None:
    """Atoms of the first sub-list ``(name a b ...)`` in ``args``, or None if absent."""
    for a in args:
        if isinstance(a, list) and a and a[0] == name:
            if not all(isinstance(x, str) for x in a[1:]):
                raise _BadCommand(name, f"nested list inside ({name} ...)")
            return [x for x in a[1:] if isinstance(x, str)]
    return None


def _floats(kind: str, atoms: Sequence[str], n: int) -> tuple[float, ...]:
    if len(atoms) < n:
        raise _BadCommand(kind, f"({kind} ...) needs {n} numbers, got {len(atoms)}")
    try:
        values = tuple(float(a) for a in atoms[:n])
    except ValueError:
        raise _BadCommand(kind, f"({kind} ...) has a non-numeric value: {' '.join(atoms[:n])}") from None
    if not all(math.isfinite(v) for v in values):
        raise _BadCommand(kind, f"({kind} ...) has a non-finite value")
    return values


def _int(kind: str, atom: str) -> int:
    try:
        return int(float(atom))
    except ValueError:
        raise _BadCommand(kind, f"({kind} ...) expects an integer, got {atom!r}") from None


class TrainerCommands:
    """Parses and applies trainer command frames against a :class:`server_stub.server.StubServer`.

    ``request_full_state``: called for ``(reqfullstate)`` (the monitor port then sends a full
    state to every monitor). ``rng`` is only used where the real server draws at random.
    """

    def __init__(self, server: Any, request_full_state: Callable[[], None],
                 rng: np.random.Generator | None = None) -> None:
        self._server = server
        self._request_full_state = request_full_state
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self._logged_kinds: set[str] = set()
        self.selected_agent_id: int | None = None
        #: AgentState values by agent id (unused by the NAO; kept like the real server does).
        self.battery: dict[int, float] = {}
        self.temperature: dict[int, float] = {}
        self._saved_states: dict[str, bytes] = {}
        self._handlers: dict[str, Callable[[list[SExpr]], None]] = {
            "agent": self._agent,
            "ball": self._ball,
            "playMode": self._play_mode,
            "kickOff": self._kick_off,
            "dropBall": self._drop_ball,
            "select": self._select,
            "kill": self._kill,
            "repos": self._repos,
            "time": self._time,
            "score": self._score,
            "reqfullstate": self._reqfullstate,
            "killsim": self._killsim,
            "getAck": lambda args: None,
            "tfswalkSaveState": self._save_state,
            "tfswalkRestoreState": self._restore_state,
            "tfswalkStandReset": self._stand_reset,
        }

    @property
    def saved_state_names(self) -> tuple[str, ...]:
        """Names stored with ``(tfswalkSaveState NAME)``."""
        return tuple(self._saved_states)

    # --- entry points ------------------------------------------------------------------------
    def apply_frame(self, frame: bytes | str) -> int:
        """Apply every command of one frame, in order. Returns how many were applied.

        A frame that does not parse is ignored as a whole (logged); a bad command inside a
        good frame is skipped (logged) and the others still apply.
        """
        try:
            exprs = parse(frame)
        except ProtocolError as exc:
            self._log_once("malformed-frame", f"trainer frame ignored: {exc}")
            return 0
        applied = 0
        for expr in exprs:
            if self.apply_command(expr):
                applied += 1
        return applied

    def apply_command(self, expr: SExpr) -> bool:
        """Apply one parsed command. False (and a log line, once per kind) if it was ignored."""
        if not isinstance(expr, list) or not expr or not isinstance(expr[0], str):
            self._log_once("malformed-command", f"trainer command ignored (not a command): {expr!r}"[:200])
            return False
        name = expr[0]
        handler = self._handlers.get(name)
        if handler is None:
            self._log_once(f"unknown:{name}", f"unknown trainer command ignored: ({name} ...)")
            return False
        try:
            handler(expr[1:])
        except _BadCommand as exc:
            self._log_once(f"bad:{name}:{exc.kind}", f"trainer command ({name} ...) ignored: {exc}")
            return False
        return True

    # --- helpers -----------------------------------------------------------------------------
    def _log_once(self, kind: str, message: str) -> None:
        if kind in self._logged_kinds:
            log.debug("%s", message)
            return
        self._logged_kinds.add(kind)
        log.warning("%s (further messages of this kind at debug level)", message)

    def _find(self, args: Sequence[SExpr], kind: str) -> Any | None:
        """The agent record named by ``(unum N) (team Left|Right)``; raises if either is missing."""
        unum_atoms = _sub(args, "unum")
        team_atoms = _sub(args, "team")
        if not unum_atoms or not team_atoms:
            raise _BadCommand(kind, "unum and team are mandatory")
        unum = _int(kind, unum_atoms[0])
        team = team_atoms[0]
        if team not in ("Left", "Right"):
            raise _BadCommand(kind, f"team must be Left or Right, got {team!r}")
        rec = self._server.find_agent(unum, team)
        if rec is None:
            raise _BadCommand(kind, f"no agent with unum {unum} in team {team}")
        return rec

    @staticmethod
    def _robot_id(rec: Any, kind: str) -> int:
        if rec.robot_id is None or rec.killed:
            raise _BadCommand(kind, f"agent {rec.agent_id} has no robot")
        return int(rec.robot_id)

    def _record_by_id(self, agent_id: int | None) -> Any | None:
        if agent_id is None:
            return None
        for rec in self._server.agents:
            if rec.agent_id == agent_id:
                return rec
        return None

    # --- commands ----------------------------------------------------------------------------
    def _agent(self, args: list[SExpr]) -> None:
        rec = self._find(args, "agent")
        pos = _sub(args, "pos")
        move = _sub(args, "move")
        battery = _sub(args, "battery")
        temperature = _sub(args, "temperature")
        world = self._server.world
        if pos is not None:
            x, y, z = _floats("pos", pos, 3)
            world.place_robot(self._robot_id(rec, "pos"), (x, y, z), yaw_deg=None)
        if move is not None:
            x, y, z, rot = _floats("move", move, 4)
            world.place_robot(self._robot_id(rec, "move"), (x, y, z), yaw_deg=rot)
        if battery is not None:
            (self.battery[rec.agent_id],) = _floats("battery", battery, 1)
        if temperature is not None:
            # rcssserver3d 0.7.x bug kept on purpose: (temperature V) sets the battery.
            (value,) = _floats("temperature", temperature, 1)
            self.battery[rec.agent_id] = value

    def _ball(self, args: list[SExpr]) -> None:
        pos = _sub(args, "pos")
        vel = _sub(args, "vel")
        pos_m = _floats("pos", pos, 3) if pos is not None else None
        vel_m_s = _floats("vel", vel, 3) if vel is not None else None
        if pos_m is None and vel_m_s is None:
            raise _BadCommand("ball", "needs (pos X Y Z) and/or (vel VX VY VZ)")
        self._server.world.set_ball(pos_m=pos_m, vel_m_s=vel_m_s)

    def _play_mode(self, args: list[SExpr]) -> None:
        if not args or not isinstance(args[0], str):
            raise _BadCommand("playMode", "needs a play-mode name")
        if not self._server.game.set_play_mode(args[0]):
            raise _BadCommand(f"name:{args[0]}", f"unknown play mode {args[0]!r}")

    def _kick_off(self, args: list[SExpr]) -> None:
        if not args or args[0] not in ("Left", "Right", "None"):
            raise _BadCommand("kickOff", "needs Left, Right or None")
        if not self._server.game.kick_off(str(args[0])):
            raise _BadCommand("kickOff", f"kick-off {args[0]} refused")

    def _drop_ball(self, args: list[SExpr]) -> None:
        world = self._server.world
        bx, by, bz = (float(v) for v in world.ball_pos_m)
        bx, by = _drop_ball_position(bx, by)
        world.set_ball(pos_m=(bx, by, bz))
        for rec in self._server.agents:
            if rec.robot_id is None or rec.killed:
                continue
            poses = world.body_poses(rec.robot_id)
            nearest = min(math.hypot(p[0, 3] - bx, p[1, 3] - by) for p in poses.values())
            if nearest >= DROP_BALL_CLEAR_RADIUS_M:
                continue
            torso = poses["torso"]
            side = (rec.team_side or "left").lower()
            new_x = bx - DROP_BALL_MOVE_BACK_M if side != "right" else bx + DROP_BALL_MOVE_BACK_M
            world.place_robot(rec.robot_id, (new_x, float(torso[1, 3]), float(torso[2, 3])), yaw_deg=None)
        self._server.game.set_play_mode("PlayOn")

    def _select(self, args: list[SExpr]) -> None:
        unum_atoms = _sub(args, "unum")
        if unum_atoms and _int("select", unum_atoms[0]) == -1:
            self.selected_agent_id = None
            return
        if unum_atoms is None and _sub(args, "team") is None:
            candidates = [r for r in self._server.agents if r.robot_id is not None and not r.killed]
            if not candidates:
                self.selected_agent_id = None
                return
            ids = [r.agent_id for r in candidates]
            if self.selected_agent_id in ids:
                nxt = (ids.index(self.selected_agent_id) + 1) % len(ids)
            else:
                nxt = 0
            self.selected_agent_id = ids[nxt]
            return
        try:
            self.selected_agent_id = self._find(args, "select").agent_id
        except _BadCommand:
            self.selected_agent_id = None  # the real parser clears the selection on a bad select
            raise

    def _target(self, args: list[SExpr], kind: str) -> Any:
        if not args:
            rec = self._record_by_id(self.selected_agent_id)
            if rec is None:
                raise _BadCommand(kind, "no agent selected")
            return rec
        return self._find(args, kind)

    def _kill(self, args: list[SExpr]) -> None:
        rec = self._target(args, "kill")
        self._robot_id(rec, "kill")
        if rec.agent_id == self.selected_agent_id:
            self.selected_agent_id = None
        self._server.kill_agent(rec)

    def _repos(self, args: list[SExpr]) -> None:
        rec = self._target(args, "repos")
        self._robot_id(rec, "repos")
        self._server.reposition_agent(rec)

    def _time(self, args: list[SExpr]) -> None:
        if not args or not isinstance(args[0], str):
            raise _BadCommand("time", "needs a time")
        (t,) = _floats("time", [args[0]], 1)
        if not self._server.game.set_game_time(t):
            raise _BadCommand("time", f"time must be >= 0, got {t}")

    def _score(self, args: list[SExpr]) -> None:
        left = _sub(args, "left")
        right = _sub(args, "right")
        if not left or not right:
            raise _BadCommand("score", "needs (left L) and (right R)")
        if not self._server.game.set_score(_int("score", left[0]), _int("score", right[0])):
            raise _BadCommand("score", "scores must be >= 0")

    def _reqfullstate(self, args: list[SExpr]) -> None:
        self._request_full_state()

    def _killsim(self, args: list[SExpr]) -> None:
        log.info("trainer (killsim): stopping the server")
        self._server.request_stop()

    def _state_name(self, args: list[SExpr], kind: str) -> str:
        if len(args) != 1 or not isinstance(args[0], str):
            raise _BadCommand(kind, "needs exactly one NAME atom")
        return args[0]

    def _save_state(self, args: list[SExpr]) -> None:
        name = self._state_name(args, "tfswalkSaveState")
        self._saved_states[name] = self._server.world.save_state()

    def _restore_state(self, args: list[SExpr]) -> None:
        name = self._state_name(args, "tfswalkRestoreState")
        state = self._saved_states.get(name)
        if state is None:
            raise _BadCommand("tfswalkRestoreState", f"no saved state named {name!r}")
        self._server.world.restore_state(state)
        discard = getattr(self._server, "discard_pre_restore_replies", None)
        if discard is not None:
            discard()
        self._request_full_state()  # a fresh cache: the next deltas depend on the restored state alone


    def _stand_reset(self, args: list[SExpr]) -> None:
        """``(tfswalkStandReset NAME (unum N) (team Left) (pos X Y) (rot DEG) [(settle CYCLES)]
        [(ball X Y Z)] [(joints (NAME DEG) ...)])``: a canonical standing start, saved as NAME.

        The robot gets the joint angles (others 0), zero velocities and motor commands, the
        torso at (X, Y) with the soles on the ground and rotation Rz(DEG) (the ``move``
        convention: 0 faces +y), the ball at rest at (X, Y, Z); the world runs CYCLES cycles
        (default 50) with the motors holding still, and the result is saved as NAME — the
        same state on every stub, whatever ran before. Like a restore, it drops the agents'
        replies to the perception of the old state and sends a full state to the monitors.
        """
        if not args or not isinstance(args[0], str):
            raise _BadCommand("tfswalkStandReset", "needs a NAME first")
        name = args[0]
        rec = self._find(args[1:], "tfswalkStandReset")
        rid = self._robot_id(rec, "tfswalkStandReset")
        pos = _sub(args, "pos")
        rot = _sub(args, "rot")
        if pos is None or rot is None:
            raise _BadCommand("tfswalkStandReset", "needs (pos X Y) and (rot DEG)")
        x, y = _floats("pos", pos, 2)
        (yaw,) = _floats("rot", rot, 1)
        settle_atoms = _sub(args, "settle")
        settle = _int("settle", settle_atoms[0]) if settle_atoms else 50
        if not 0 <= settle <= 5000:
            raise _BadCommand("tfswalkStandReset", f"settle must be 0..5000 cycles, got {settle}")
        ball_atoms = _sub(args, "ball")
        ball = _floats("ball", ball_atoms, 3) if ball_atoms is not None else None
        joints: dict[str, float] = {}
        for a in args:
            if isinstance(a, list) and a and a[0] == "joints":
                for item in a[1:]:
                    if not (isinstance(item, list) and len(item) == 2 and all(isinstance(v, str) for v in item)):
                        raise _BadCommand("joints", "each joint is (NAME DEG)")
                    (joints[str(item[0])],) = _floats("joints", [str(item[1])], 1)
        world = self._server.world
        unknown = sorted(set(joints) - set(world.joint_names(rid)))
        if unknown:
            raise _BadCommand("joints", f"unknown joints for this robot: {', '.join(unknown)}")
        world.stand_reset(rid, joints, (x, y), yaw, settle_cycles=settle, ball_pos_m=ball)
        self._saved_states[name] = world.save_state()
        discard = getattr(self._server, "discard_pre_restore_replies", None)
        if discard is not None:
            discard()
        self._request_full_state()


def _drop_ball_position(x_m: float, y_m: float) -> tuple[float, float]:
    """Where dropBall puts the ball: inside the touch/goal lines and outside the penalty areas."""
    lim_x = _HALF_LENGTH_M - _BALL_RADIUS_M
    lim_y = _HALF_WIDTH_M - _BALL_RADIUS_M
    x = min(lim_x, max(-lim_x, x_m))
    y = min(lim_y, max(-lim_y, y_m))
    area_x = _HALF_LENGTH_M - _PENALTY_DEPTH_M
    if abs(x) > area_x and abs(y) < _PENALTY_HALF_WIDTH_M:
        x = math.copysign(area_x, x)
    return x, y
