"""Trainer commands received on the monitor port, applied with rcssserver3d 0.7.3 semantics.

docs/server-facts.md §9 and ``tests/fixtures/trainer_effects.txt`` (the real server's effect of each
command). The wire format, built and parsed, is :mod:`agent.protocol.trainer_commands`; this
module is what a command does to the game. A frame may hold several commands; they are applied
in order. Unknown or malformed commands are logged (once per kind) and ignored, like the real
server ignores them; nothing in a frame can raise out of :meth:`TrainerCommands.apply_frame`.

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
from collections.abc import Callable
from typing import Any

import numpy as np

from agent import field
from agent.protocol.errors import ProtocolError
from agent.protocol.sexp import SExpr, parse
from agent.protocol.trainer_commands import (
    AgentCommand,
    AgentTarget,
    BallCommand,
    DropBallCommand,
    GetAckCommand,
    KickOffCommand,
    KillCommand,
    KillSimCommand,
    PlayModeCommand,
    ReposCommand,
    ReqFullStateCommand,
    RestoreStateCommand,
    SaveStateCommand,
    ScoreCommand,
    SelectCommand,
    StandResetCommand,
    TimeCommand,
    TrainerCommandSyntaxError,
    parse_trainer_command,
)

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


class _Refused(ValueError):
    """A well-formed command the game refuses (no such agent, unknown play mode, ...); ``kind`` names it."""

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


class TrainerCommands:
    """Applies trainer command frames to a :class:`server_stub.server.StubServer`.

    The wire format (parsing into typed commands) is :mod:`agent.protocol.trainer_commands`;
    this class holds what each command does to the game and the world.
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
        self._handlers: dict[type, Callable[[Any], None]] = {
            AgentCommand: self._agent,
            BallCommand: self._ball,
            PlayModeCommand: self._play_mode,
            KickOffCommand: self._kick_off,
            DropBallCommand: self._drop_ball,
            SelectCommand: self._select,
            KillCommand: self._kill,
            ReposCommand: self._repos,
            TimeCommand: self._time,
            ScoreCommand: self._score,
            ReqFullStateCommand: self._reqfullstate,
            KillSimCommand: self._killsim,
            GetAckCommand: lambda command: None,
            SaveStateCommand: self._save_state,
            RestoreStateCommand: self._restore_state,
            StandResetCommand: self._stand_reset,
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
        try:
            command = parse_trainer_command(expr)
        except TrainerCommandSyntaxError as exc:
            if exc.kind == "malformed-command":
                self._log_once(exc.kind, f"trainer command ignored (not a command): {expr!r}"[:200])
            elif exc.kind.startswith("unknown:"):
                self._log_once(exc.kind, f"unknown trainer command ignored: ({expr[0]} ...)")
            else:
                self._log_once(f"bad:{expr[0]}:{exc.kind}", f"trainer command ({expr[0]} ...) ignored: {exc}")
            return False
        try:
            self._handlers[type(command)](command)
        except (_Refused, TrainerCommandSyntaxError) as exc:
            self._log_once(f"bad:{expr[0]}:{exc.kind}", f"trainer command ({expr[0]} ...) ignored: {exc}")
            return False
        return True

    # --- helpers -----------------------------------------------------------------------------
    def _log_once(self, kind: str, message: str) -> None:
        if kind in self._logged_kinds:
            log.debug("%s", message)
            return
        self._logged_kinds.add(kind)
        log.warning("%s (further messages of this kind at debug level)", message)

    def _find(self, target: AgentTarget, kind: str) -> Any:
        """The agent record of ``target``; refused if there is none."""
        rec = self._server.find_agent(target.unum, target.team)
        if rec is None:
            raise _Refused(kind, f"no agent with unum {target.unum} in team {target.team}")
        return rec

    @staticmethod
    def _robot_id(rec: Any, kind: str) -> int:
        if rec.robot_id is None or rec.killed:
            raise _Refused(kind, f"agent {rec.agent_id} has no robot")
        return int(rec.robot_id)

    def _record_by_id(self, agent_id: int | None) -> Any | None:
        if agent_id is None:
            return None
        for rec in self._server.agents:
            if rec.agent_id == agent_id:
                return rec
        return None

    # --- commands ----------------------------------------------------------------------------
    def _agent(self, command: AgentCommand) -> None:
        """The valid parts in the fixed order pos, move, battery, temperature; then a malformed part refuses."""
        rec = self._find(command.target, "agent")
        world = self._server.world
        if command.pos_m is not None:
            world.place_robot(self._robot_id(rec, "pos"), command.pos_m, yaw_deg=None)
        if command.move is not None:
            x, y, z, rot = command.move
            world.place_robot(self._robot_id(rec, "move"), (x, y, z), yaw_deg=rot)
        if command.battery is not None:
            self.battery[rec.agent_id] = command.battery
        if command.temperature is not None:
            # rcssserver3d 0.7.x bug kept on purpose: (temperature V) sets the battery.
            self.battery[rec.agent_id] = command.temperature
        if command.malformed is not None:
            raise command.malformed

    def _ball(self, command: BallCommand) -> None:
        self._server.world.set_ball(pos_m=command.pos_m, vel_m_s=command.vel_m_s)

    def _play_mode(self, command: PlayModeCommand) -> None:
        if not self._server.game.set_play_mode(command.name):
            raise _Refused(f"name:{command.name}", f"unknown play mode {command.name!r}")

    def _kick_off(self, command: KickOffCommand) -> None:
        if not self._server.game.kick_off(command.team):
            raise _Refused("kickOff", f"kick-off {command.team} refused")

    def _drop_ball(self, command: DropBallCommand) -> None:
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

    def _select(self, command: SelectCommand) -> None:
        if command.clear:
            self.selected_agent_id = None
            return
        if command.malformed is not None:
            self.selected_agent_id = None  # the real parser clears the selection on a bad select
            raise command.malformed
        if command.target is None:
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
            self.selected_agent_id = self._find(command.target, "select").agent_id
        except _Refused:
            self.selected_agent_id = None  # the real parser clears the selection on a bad select
            raise

    def _target(self, target: AgentTarget | None, kind: str) -> Any:
        if target is None:
            rec = self._record_by_id(self.selected_agent_id)
            if rec is None:
                raise _Refused(kind, "no agent selected")
            return rec
        return self._find(target, kind)

    def _kill(self, command: KillCommand) -> None:
        rec = self._target(command.target, "kill")
        self._robot_id(rec, "kill")
        if rec.agent_id == self.selected_agent_id:
            self.selected_agent_id = None
        self._server.kill_agent(rec)

    def _repos(self, command: ReposCommand) -> None:
        rec = self._target(command.target, "repos")
        self._robot_id(rec, "repos")
        self._server.reposition_agent(rec)

    def _time(self, command: TimeCommand) -> None:
        if not self._server.game.set_game_time(command.game_time_s):
            raise _Refused("time", f"time must be >= 0, got {command.game_time_s}")

    def _score(self, command: ScoreCommand) -> None:
        if not self._server.game.set_score(command.left, command.right):
            raise _Refused("score", "scores must be >= 0")

    def _reqfullstate(self, command: ReqFullStateCommand) -> None:
        self._request_full_state()

    def _killsim(self, command: KillSimCommand) -> None:
        log.info("trainer (killsim): stopping the server")
        self._server.request_stop()

    def _save_state(self, command: SaveStateCommand) -> None:
        self._saved_states[command.name] = self._server.world.save_state()

    def _restore_state(self, command: RestoreStateCommand) -> None:
        name = command.name
        state = self._saved_states.get(name)
        if state is None:
            raise _Refused("tfswalkRestoreState", f"no saved state named {name!r}")
        self._server.world.restore_state(state)
        self._server.discard_pre_restore_replies()
        self._request_full_state()  # a fresh cache: the next deltas depend on the restored state alone

    def _stand_reset(self, command: StandResetCommand) -> None:
        """``(tfswalkStandReset NAME (unum N) (team Left) (pos X Y) (rot DEG) [(settle CYCLES)]
        [(ball X Y Z)] [(joints (NAME DEG) ...)])``: a canonical standing start, saved as NAME.

        The robot gets the joint angles (others 0), zero velocities and motor commands, the
        torso at (X, Y) with the soles on the ground and rotation Rz(DEG) (the ``move``
        convention: 0 faces +y), the ball at rest at (X, Y, Z); the world runs CYCLES cycles
        (default 50) with the motors holding still, and the result is saved as NAME — the
        same state on every stub, whatever ran before. Like a restore, it drops the agents'
        replies to the perception of the old state and sends a full state to the monitors.
        """
        rec = self._find(command.target, "tfswalkStandReset")
        rid = self._robot_id(rec, "tfswalkStandReset")
        world = self._server.world
        unknown = sorted(set(command.joints_deg) - set(world.joint_names(rid)))
        if unknown:
            raise _Refused("joints", f"unknown joints for this robot: {', '.join(unknown)}")
        world.stand_reset(rid, command.joints_deg, (command.x_m, command.y_m), command.rot_deg,
                          settle_cycles=command.settle_cycles, ball_pos_m=command.ball_m)
        self._saved_states[command.name] = world.save_state()
        self._server.discard_pre_restore_replies()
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
