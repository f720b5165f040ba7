"""Monitor scene-graph text as the real server writes it: full states (``RSG``) and partial states
(``RDS``); the stub's monitor port sends it.

Writes the third expression of a monitor frame (docs/server-facts.md §8.3/§8.4) in the real 0.7.3 node
order: the 35 static top-level nodes (recorded data, :mod:`agent.protocol.scene_graph.static_scene`), the ball
transform (top-level node 35), then one subtree per agent that has a robot, in connection order.
An agent's top node has an identity SLT; its children are the body parts in the real order
(:func:`body_part_names`), each a transform whose SLT is the part's **world** pose, column-major
(m12..m14 = translation), holding the same mesh/primitive children as the real server.

A partial state mirrors the last full state node for node; a transform's SLT is written only if
one of its 16 entries differs by more than :data:`SLT_CHANGE_THRESHOLD` from the value last sent
(one cache for all monitors, like the real server). Numbers use C++ default ``ostream``
formatting (``%g``, 6 significant digits: ``-4.37114e-08``, ``-0``).

Also here: the game-state predicate list (first expression of a frame), full and partial.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from agent.protocol.play_modes import PLAY_MODES_TEXT
from agent.protocol.scene_graph import static_scene
from agent.protocol.sexp import format_g  # C++ default ostream formatting (%g), re-exported

__all__ = [
    "SLT_CHANGE_THRESHOLD",
    "AgentSceneInfo",
    "GameStateLike",
    "PredicateWriter",
    "SceneGraphWriter",
    "body_part_names",
    "format_g",
    "team_material",
    "unum_material",
]

#: A transform is re-sent when an entry of its matrix moved more than this since it was last sent.
SLT_CHANGE_THRESHOLD = 0.005

_SLT_FMT = " ".join(["%g"] * 16)
#: SLT of an affine matrix (bottom row 0 0 0 1, i.e. column-major entries 3, 7, 11 = 0 and 15 = 1).
_SLT_AFFINE_FMT = "%g %g %g 0 %g %g %g 0 %g %g %g 0 %g %g %g 1"
_AFFINE_COLS = np.array([0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14])
_BOTTOM_COLS = np.array([3, 7, 11, 15])
_BOTTOM_ROW = np.array([0.0, 0.0, 0.0, 1.0])
_BODY_PARTS_TYPE0: tuple[str, ...] = tuple(name for name, _, _ in static_scene.AGENT_PARTS)


def body_part_names(robot_type: int) -> tuple[str, ...]:
    """Body parts of a NAO of ``robot_type`` in the real scene order (type 4: toes after the feet)."""
    if robot_type != 4:
        return _BODY_PARTS_TYPE0
    names = list(_BODY_PARTS_TYPE0)
    for toe, after, _, _ in static_scene.AGENT_TOE_PARTS:
        names.insert(names.index(after) + 1, toe)
    return tuple(names)


def team_material(team_side: str | None) -> str:
    """Material of the team colour: ``matLeft``/``matRight``; ``matTeam`` before ``init``."""
    side = (team_side or "").lower()
    if side == "left":
        return "matLeft"
    if side == "right":
        return "matRight"
    return "matTeam"


def unum_material(unum: int | None) -> str:
    """Material of the player number: ``matNum<unum>``; ``matNum`` before ``init``."""
    return "matNum" if unum is None else f"matNum{unum}"


@dataclass(frozen=True, slots=True)
class AgentSceneInfo:
    """What the scene structure depends on for one agent with a robot (team side 'left'/'right'/None)."""

    robot_id: int
    robot_type: int
    team_side: str | None
    unum: int | None


def _part_templates(info: AgentSceneInfo) -> list[tuple[str, str, str]]:
    """(part name, full-state children text, partial-state children text) for one agent, in order."""
    fmt = {"T": str(info.robot_type), "TEAM": team_material(info.team_side), "NUM": unum_material(info.unum)}
    parts = [(name, rsg.format(**fmt), rds) for name, rsg, rds in static_scene.AGENT_PARTS]
    if info.robot_type == 4:
        for toe, after, rsg, rds in static_scene.AGENT_TOE_PARTS:
            idx = next(i for i, p in enumerate(parts) if p[0] == after)
            parts.insert(idx + 1, (toe, rsg.format(**fmt), rds))
    return parts


_IDENTITY_SLT = "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1"


class SceneGraphWriter:
    """Builds the scene-graph expression of monitor frames for one fixed structure.

    Call :meth:`set_structure` whenever the set of agents (or their materials) changes; then
    pass the current matrices as produced by :meth:`collect_matrices`. Dynamic transforms are
    numbered: 0 = ball, then each agent's parts in order.
    """

    def __init__(self) -> None:
        self._agents: tuple[AgentSceneInfo, ...] = ()
        self._part_names: list[tuple[str, ...]] = []
        self._full_frags: list[str] = []
        self._full_slots: list[int] = []
        self._delta_frags: list[str] = []
        self._delta_slots: list[int] = []
        self._delta_changed: list[str] = []
        self._delta_changed_affine: list[str] = []
        self._delta_frags_escaped: list[str] = []
        self._last_sent = np.zeros((1, 16))
        self._cache_valid = False
        self.set_structure(())

    # --- structure ---------------------------------------------------------------------------
    @property
    def agents(self) -> tuple[AgentSceneInfo, ...]:
        return self._agents

    @property
    def dynamic_count(self) -> int:
        """Number of dynamic transforms (ball + every agent's body parts)."""
        return len(self._full_slots)

    def set_structure(self, agents: Sequence[AgentSceneInfo]) -> None:
        """Rebuild the text templates for ``agents`` (in scene order). Invalidates the sent cache."""
        self._agents = tuple(agents)
        self._part_names = []
        full: list[str] = ["(" + "".join(static_scene.STATIC_NODES_RSG)]
        full_slots: list[int] = []
        delta: list[str] = ["(" + "".join(static_scene.STATIC_NODES_RDS)]
        delta_slots: list[int] = []
        changed: list[str] = []
        changed_affine: list[str] = []

        def add_dynamic(rsg_children: str, rds_children: str, close: str = ")") -> None:
            full.append("(nd TRF (SLT ")
            full_slots.append(len(full))
            full.append("")  # numbers go here
            full.append(")" + rsg_children + close)
            delta_slots.append(len(delta))
            delta.append("(nd" + rds_children + close)
            changed.append("(nd (SLT %s)" + rds_children.replace("%", "%%") + close)
            changed_affine.append("(nd (SLT " + _SLT_AFFINE_FMT + ")" + rds_children.replace("%", "%%") + close)

        add_dynamic(static_scene.BALL_MESH_RSG, static_scene.BALL_MESH_RDS)
        for info in self._agents:
            templates = _part_templates(info)
            self._part_names.append(tuple(name for name, _, _ in templates))
            full.append(f"(nd TRF (SLT {_IDENTITY_SLT})")
            delta.append("(nd")
            for _, rsg, rds in templates:
                add_dynamic(rsg, rds)
            full.append(")")
            delta.append(")")
        full.append(")")
        delta.append(")")
        self._full_frags, self._full_slots = full, full_slots
        self._delta_frags, self._delta_slots, self._delta_changed = delta, delta_slots, changed
        self._delta_changed_affine = changed_affine
        self._delta_frags_escaped = [frag.replace("%", "%%") for frag in delta]
        self._last_sent = np.zeros((len(full_slots), 16))
        self._cache_valid = False

    # --- matrices ----------------------------------------------------------------------------
    def collect_matrices(self, ball_pose: np.ndarray, agent_poses: Sequence[Mapping[str, np.ndarray]]) -> np.ndarray:
        """Stack the current transforms into an (N, 16) array of column-major SLT rows.

        ``ball_pose``: 4x4 world pose of the ball; ``agent_poses``: for each agent of the structure,
        in order, the world pose (4x4) of each body part by name. A missing part raises ``KeyError``.
        """
        if len(agent_poses) != len(self._agents):
            raise ValueError(f"{len(agent_poses)} pose sets for {len(self._agents)} agents")
        mats = [np.asarray(ball_pose, dtype=float).reshape(1, 4, 4)]
        for names, poses in zip(self._part_names, agent_poses, strict=True):
            mats.append(np.asarray([poses[n] for n in names], dtype=float))
        stacked = np.concatenate(mats, axis=0)
        return stacked.transpose(0, 2, 1).reshape(-1, 16)

    def part_names(self, k: int) -> tuple[str, ...]:
        """Body part names of the ``k``-th agent of the structure, in scene order."""
        return self._part_names[k]

    def collect_arrays(self, ball_pose: np.ndarray, part_arrays: Sequence[np.ndarray]) -> np.ndarray:
        """As :meth:`collect_matrices`, from one (n, 4, 4) array per agent already in :meth:`part_names` order."""
        if len(part_arrays) != len(self._agents):
            raise ValueError(f"{len(part_arrays)} pose arrays for {len(self._agents)} agents")
        stacked = np.concatenate([np.asarray(ball_pose, dtype=float).reshape(1, 4, 4), *part_arrays], axis=0)
        return stacked.transpose(0, 2, 1).reshape(-1, 16)

    # --- text ----------------------------------------------------------------------------------
    def full_state(self, matrices: np.ndarray, update_cache: bool = True) -> str:
        """The RSG scene expression for ``matrices`` (from :meth:`collect_matrices`).

        ``update_cache`` False: a full state for a newly connected monitor only; the cache of
        values last sent to all monitors stays as it was.
        """
        frags = list(self._full_frags)
        for slot, numbers in zip(self._full_slots, _format_rows(matrices), strict=True):
            frags[slot] = numbers
        if update_cache:
            self._last_sent[:] = matrices
            self._cache_valid = True
        return "".join(frags)

    def delta(self, matrices: np.ndarray) -> str:
        """The RDS scene expression: SLTs only for transforms that changed since last sent."""
        last = self._last_sent
        if not self._cache_valid:
            changed_idx = np.arange(len(self._delta_slots))
        else:
            diff = matrices - last
            moved = np.abs(diff) > SLT_CHANGE_THRESHOLD
            if math.isnan(diff.sum()):  # only then can a NaN have appeared or disappeared
                # NaN compares False: a NaN appearing or disappearing counts as a change.
                moved |= np.isnan(matrices) != np.isnan(last)
            changed_idx = np.flatnonzero(moved.any(axis=1))
        if not len(changed_idx):
            return "".join(self._delta_frags)
        changed = matrices[changed_idx]
        last[changed_idx] = changed
        self._cache_valid = True
        slots = self._delta_slots
        idx = changed_idx.tolist()
        if (changed[:, _BOTTOM_COLS] == _BOTTOM_ROW).all():
            # one format operation for the whole expression: constant text escaped, %g slots for the numbers
            frags = list(self._delta_frags_escaped)
            templates = self._delta_changed_affine
            for i in idx:
                frags[slots[i]] = templates[i]
            return "".join(frags) % tuple(changed[:, _AFFINE_COLS].ravel().tolist())
        frags = list(self._delta_frags)
        templates = self._delta_changed
        for i, numbers in zip(idx, _format_rows(changed), strict=True):
            frags[slots[i]] = templates[i] % numbers
        return "".join(frags)


def _format_rows(rows: np.ndarray) -> list[str]:
    """``%g`` text of each (16,) column-major row; affine rows skip formatting the constant 0 0 0 1."""
    affine = (rows[:, _BOTTOM_COLS] == _BOTTOM_ROW).all(axis=1)
    if affine.all():
        fmt = _SLT_AFFINE_FMT
        return [fmt % tuple(r) for r in rows[:, _AFFINE_COLS].tolist()]
    return [_SLT_FMT % tuple(r) for r in rows.tolist()]


class GameStateLike(Protocol):
    """The part of :class:`server_stub.rules.game_state.StubGameState` the predicate writer reads."""

    game_time_s: float
    half: int
    score_left: int
    score_right: int
    team_left: str | None
    team_right: str | None
    fouls: list[tuple[int, int, int, int]]

    def play_mode_index(self) -> int: ...


class PredicateWriter:
    """Game-state predicate lists (docs/server-facts.md §8.2), with one "last sent" record for all monitors."""

    def __init__(self) -> None:
        self._sent_team_left: str | None = None
        self._sent_team_right: str | None = None
        self._sent_half: int | None = None
        self._sent_scores: tuple[int, int] | None = None
        self._sent_play_mode: int | None = None
        self._sent_fouls = 0

    def full(self, game: GameStateLike, update_sent: bool = True) -> str:
        """Full-state list: parameters, play modes, then every game-state item forced."""
        parts = [
            "(",
            static_scene.GAME_PARAMETERS_TEXT,
            PLAY_MODES_TEXT,
            f"(time {game.game_time_s:g})",
        ]
        if game.team_left is not None:
            parts.append(f"(team_left {game.team_left})")
        if game.team_right is not None:
            parts.append(f"(team_right {game.team_right})")
        mode = game.play_mode_index()
        parts.append(f"(half {game.half})(score_left {game.score_left})(score_right {game.score_right})")
        parts.append(f"(play_mode {mode}))")
        if update_sent:
            self._sent_team_left, self._sent_team_right = game.team_left, game.team_right
            self._sent_half = game.half
            self._sent_scores = (game.score_left, game.score_right)
            self._sent_play_mode = mode
            self._sent_fouls = len(game.fouls)
        return "".join(parts)

    def delta(self, game: GameStateLike) -> str:
        """Partial list: ``time`` always; team names once known; half/scores/play mode on change; new fouls."""
        parts = [f"((time {game.game_time_s:g})"]
        if game.team_left is not None and game.team_left != self._sent_team_left:
            parts.append(f"(team_left {game.team_left})")
        if game.team_right is not None and game.team_right != self._sent_team_right:
            parts.append(f"(team_right {game.team_right})")
        self._sent_team_left, self._sent_team_right = game.team_left, game.team_right
        if game.half != self._sent_half:
            parts.append(f"(half {game.half})")
            self._sent_half = game.half
        scores = (game.score_left, game.score_right)
        if self._sent_scores is None or scores[0] != self._sent_scores[0]:
            parts.append(f"(score_left {scores[0]})")
        if self._sent_scores is None or scores[1] != self._sent_scores[1]:
            parts.append(f"(score_right {scores[1]})")
        self._sent_scores = scores
        mode = game.play_mode_index()
        if mode != self._sent_play_mode:
            parts.append(f"(play_mode {mode})")
            self._sent_play_mode = mode
        fouls = game.fouls
        if len(fouls) < self._sent_fouls:
            self._sent_fouls = len(fouls)  # list was reset
        for foul in fouls[self._sent_fouls:]:
            index, kind, team, unum = foul
            parts.append(f"(foul {index} {kind} {team} {unum})")
        self._sent_fouls = len(fouls)
        parts.append(")")
        return "".join(parts)
