"""Soccer game state of the stub: play mode, game time, half, scores, teams, fouls.

Play modes and their indices follow rcssserver3d 0.7.3 (docs/server-facts.md §3.3); the index is what the
monitor reports as ``play_mode``. Game time only runs outside ``BeforeKickOff`` and
``GameOver`` (docs/server-facts.md §3.2 ``t``). Sim time (the agents' ``now``) is kept by the server, not
here. The optional automatic referee (:class:`Referee`, a subset of the 0.7.3 rules) is off
by default.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from agent.field import (
    BALL_RADIUS_M,
    FIELD_HALF_LENGTH_M,
    FIELD_HALF_WIDTH_M,
    GOAL_HALF_WIDTH_M,
    GOAL_HEIGHT_M,
    GOAL_KICK_DIST_M,
)
from agent.protocol.play_modes import PLAY_MODE_INDEX

__all__ = [
    "StubGameState",
    "Referee",
]

log = logging.getLogger(__name__)

#: Play modes in which game time is frozen.
_TIME_FROZEN = frozenset({"BeforeKickOff", "GameOver"})


@dataclass
class StubGameState:
    """The stub's own game state (what it sends), mutable. Team names: ``team_left``/``team_right`` (None until
    an agent claims the side).

    ``fouls``: (index, type, team 1 = left / 2 = right, unum), appended by the referee (none
    are produced while it is off). ``kickoff_side`` remembers who kicked off the first half
    (used by ``kickOff None`` and the second half).
    """

    play_mode: str = "BeforeKickOff"
    game_time_s: float = 0.0
    half: int = 1
    score_left: int = 0
    score_right: int = 0
    team_left: str | None = None
    team_right: str | None = None
    fouls: list[tuple[int, int, int, int]] = field(default_factory=list)
    referee_enabled: bool = False
    #: Sim-time seconds spent in the current play mode (reset by every change).
    mode_time_s: float = 0.0
    kickoff_side: str | None = None

    def set_play_mode(self, name: str) -> bool:
        """Switch to play mode ``name`` (exact 0.7.3 string). Unknown names: False, nothing changes."""
        if name not in PLAY_MODE_INDEX:
            return False
        if name != self.play_mode:
            self.mode_time_s = 0.0
        self.play_mode = name
        return True

    def play_mode_index(self) -> int:
        """Index of the current play mode (the monitor's ``play_mode``)."""
        return PLAY_MODE_INDEX[self.play_mode]

    def advance(self, dt_s: float) -> None:
        """Let ``dt_s`` seconds pass: game time runs outside BeforeKickOff/GameOver."""
        self.mode_time_s += dt_s
        if self.play_mode not in _TIME_FROZEN:
            self.game_time_s += dt_s

    def set_game_time(self, t_s: float) -> bool:
        """Trainer ``(time T)``: T >= 0 and finite, else False."""
        if not (math.isfinite(t_s) and t_s >= 0.0):
            return False
        self.game_time_s = float(t_s)
        return True

    def set_score(self, left: int, right: int) -> bool:
        """Trainer ``(score (left L) (right R))``: both >= 0, else False."""
        if left < 0 or right < 0:
            return False
        self.score_left, self.score_right = int(left), int(right)
        return True

    def kick_off(self, side: str) -> bool:
        """Trainer ``(kickOff Left|Right|None)``. ``None``: the side that did not kick off last, else Left."""
        if side == "None":
            side = "Right" if self.kickoff_side == "Left" else "Left"
        if side not in ("Left", "Right"):
            return False
        self.kickoff_side = side
        return self.set_play_mode(f"KickOff_{side}")

    # --- teams -----------------------------------------------------------------------------
    def team_side_for(self, team_name: str) -> str | None:
        """Side for ``team_name``: the first name seen gets 'left', the second 'right', a third None.

        Claims a free side for a new name (docs/server-facts.md §2.2 ``GetTeamIndex``).
        """
        if team_name == self.team_left:
            return "left"
        if team_name == self.team_right:
            return "right"
        if self.team_left is None:
            self.team_left = team_name
            return "left"
        if self.team_right is None:
            self.team_right = team_name
            return "right"
        return None

    def release_team(self, side: str) -> None:
        """Forget the team name of ``side`` (called when its last agent left)."""
        if side == "left":
            self.team_left = None
        elif side == "right":
            self.team_right = None


@dataclass(frozen=True, slots=True)
class RobotView:
    """What the referee needs to know of one robot: team side and torso position (world, m)."""

    side: str | None
    pos_m: tuple[float, float, float]


@dataclass
class Referee:
    """A small subset of the 0.7.3 automatic referee (docs/server-facts.md §10.2), used only with ``--referee``.

    Implemented: half time at ``half_time_s`` game time (-> BeforeKickOff, half 2) and GameOver at
    twice that; goals (ball fully behind a goal line between the posts, under the bar) ->
    Goal_X for 3 s, then KickOff of the other team with the ball at the centre; ball out of the
    field after a robot "touched" it (a torso within ``touch_dist_m`` of the ball, an
    approximation: the world exposes no contact list) -> KickIn / goal kick / corner of the
    other team with the ball put back on the line; KickOff/KickIn/free kicks -> PlayOn once a
    robot touches the ball, or a drop ball (PlayOn) after 15 s. Not implemented: fouls
    (incapable, crowding, charging, self collision), offside, pushing robots out of the
    opponent half or the centre circle, pass mode.
    """

    half_time_s: float = 300.0
    goal_pause_s: float = 3.0
    drop_ball_time_s: float = 15.0
    touch_dist_m: float = 0.35
    last_toucher: str | None = None
    _goal_kickoff: str | None = None

    def update(self, game: StubGameState, ball_pos_m: Sequence[float], robots: Sequence[RobotView]
               ) -> tuple[float, float, float] | None:
        """Apply the rules after a physics step. Returns a new ball position to set, or None."""
        bx, by, bz = float(ball_pos_m[0]), float(ball_pos_m[1]), float(ball_pos_m[2])
        mode = game.play_mode
        touched_by = self._toucher(bx, by, bz, robots)
        if touched_by is not None:
            self.last_toucher = touched_by
        if mode not in ("BeforeKickOff", "GameOver") and game.game_time_s >= 2 * self.half_time_s:
            game.set_play_mode("GameOver")
            return None
        if game.half == 1 and game.game_time_s >= self.half_time_s and mode not in ("BeforeKickOff", "GameOver"):
            game.half = 2
            game.set_play_mode("BeforeKickOff")
            log.info("referee: half time at game time %.2f", game.game_time_s)
            return (0.0, 0.0, BALL_RADIUS_M)
        if mode in ("Goal_Left", "Goal_Right"):
            if game.mode_time_s >= self.goal_pause_s:
                game.set_play_mode("KickOff_Right" if mode == "Goal_Left" else "KickOff_Left")
                return (0.0, 0.0, BALL_RADIUS_M)
            return None
        if mode in ("BeforeKickOff", "GameOver"):
            return None
        if mode != "PlayOn":
            if touched_by is not None:
                game.set_play_mode("PlayOn")
            elif game.mode_time_s >= self.drop_ball_time_s:
                log.info("referee: drop ball after %.0f s in %s", self.drop_ball_time_s, mode)
                game.set_play_mode("PlayOn")
            return None
        half_l, half_w = FIELD_HALF_LENGTH_M, FIELD_HALF_WIDTH_M
        # Goal: the whole ball behind the goal line, between the posts, under the bar.
        if abs(bx) > half_l + BALL_RADIUS_M and abs(by) < GOAL_HALF_WIDTH_M and bz < GOAL_HEIGHT_M:
            if bx > 0:
                game.score_left += 1
                game.set_play_mode("Goal_Left")
            else:
                game.score_right += 1
                game.set_play_mode("Goal_Right")
            log.info("referee: %s, score %d:%d", game.play_mode, game.score_left, game.score_right)
            return None
        if self.last_toucher is None:
            return None  # an untouched ball outside the field triggers nothing (docs/server-facts.md §15)
        other = "Right" if self.last_toucher == "left" else "Left"
        if abs(by) > half_w + BALL_RADIUS_M:
            game.set_play_mode(f"KickIn_{other}")
            return (max(-half_l, min(half_l, bx)), math.copysign(half_w, by), BALL_RADIUS_M)
        if abs(bx) > half_l + BALL_RADIUS_M:
            # Behind the goal line of the side ``defending``: goal kick if the attackers touched last.
            defending = "left" if bx < 0 else "right"
            corner_x = math.copysign(half_l, bx)
            if self.last_toucher != defending:
                game.set_play_mode(f"goal_kick_{defending}")
                return (math.copysign(half_l - GOAL_KICK_DIST_M, bx), 0.0, BALL_RADIUS_M)
            game.set_play_mode(f"corner_kick_{'right' if defending == 'left' else 'left'}")
            return (corner_x, math.copysign(half_w, by), BALL_RADIUS_M)
        return None

    def _toucher(self, bx: float, by: float, bz: float, robots: Sequence[RobotView]) -> str | None:
        best: tuple[float, str | None] | None = None
        for r in robots:
            if r.side is None:
                continue
            d = math.dist((bx, by), r.pos_m[:2])
            if d <= self.touch_dist_m and (best is None or d < best[0]):
                best = (d, r.side)
        return None if best is None else best[1]
