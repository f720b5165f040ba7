"""Scene graph both ways: what the writer sends, the reader reads back (against the real 0.7.3 capture).

The poses and game state of the captured full state 10 (tests/fixtures/monitor_stream.txt) are
written by :mod:`agent.protocol.scene_graph.writer` and read by
:mod:`agent.protocol.scene_graph.reader`; the model read from the written frames equals the
model read from the captured ones, for the full state and for a partial update after motion.
"""

from __future__ import annotations

import numpy as np
import pytest
from captures import monitor_frames  # noqa: E402

from agent.protocol.scene_graph.reader import SceneGraph
from agent.protocol.scene_graph.writer import AgentSceneInfo, PredicateWriter, SceneGraphWriter, body_part_names
from agent.protocol.sexp import parse

FRAMES = monitor_frames()


class _Game:
    """The game state of captured frame 10: time 0, BeforeKickOff, left team Probe."""

    game_time_s = 0.0
    half = 1
    score_left = 0
    score_right = 0
    team_left: str | None = "Probe"
    team_right: str | None = None
    fouls: list[tuple[int, int, int, int]] = []

    def play_mode_index(self) -> int:
        return 0


def _slt(node: list) -> np.ndarray:
    slt = next(c for c in node if isinstance(c, list) and c and c[0] == "SLT")
    return np.array([float(v) for v in slt[1:]]).reshape(4, 4).T


def _captured_poses(frame: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    nodes = parse(FRAMES[frame])[2]
    parts = [c for c in nodes[36] if isinstance(c, list) and c and c[0] == "nd"]
    return _slt(nodes[35]), {name: _slt(n) for name, n in zip(body_part_names(0), parts, strict=True)}


def _read(*frames: str) -> SceneGraph:
    sg = SceneGraph()
    for frame in frames:
        sg.apply_frame(frame)
    return sg


def test_a_written_full_state_reads_back_as_the_captured_one() -> None:
    ball, parts = _captured_poses(10)
    writer, predicates = SceneGraphWriter(), PredicateWriter()
    writer.set_structure([AgentSceneInfo(0, 0, "left", 1)])
    frame = predicates.full(_Game()) + "(RSG 0 1)" + writer.full_state(writer.collect_matrices(ball, [parts]))
    written, captured = _read(frame), _read(FRAMES[10])
    assert written.snapshot() == captured.snapshot()
    (pose,) = written.agents()
    assert (pose.team, pose.unum, pose.robot_type) == ("Left", 1, 0)
    assert np.array_equal(pose.matrix, captured.agents()[0].matrix)
    assert written.game.field_params == captured.game.field_params
    assert written.game.team_left == "Probe"


def test_a_written_partial_update_moves_the_reader_like_the_values_written() -> None:
    ball, parts = _captured_poses(10)
    writer, predicates = SceneGraphWriter(), PredicateWriter()
    writer.set_structure([AgentSceneInfo(0, 0, "left", 1)])
    game = _Game()
    full = predicates.full(game) + "(RSG 0 1)" + writer.full_state(writer.collect_matrices(ball, [parts]))
    moved = {name: pose.copy() for name, pose in parts.items()}
    for pose in moved.values():
        pose[:3, 3] += (1.25, -0.5, 0.0)
    ball_moved = ball.copy()
    ball_moved[:3, 3] = (3.0, 2.0, 0.042)
    delta = predicates.delta(game) + "(RDS 0 1)" + writer.delta(writer.collect_matrices(ball_moved, [moved]))
    sg = _read(full, delta)
    assert sg.partial_updates_applied == 1 and not sg.needs_full_state
    assert sg.ball_pos_m() == pytest.approx((3.0, 2.0, 0.042))
    torso = sg.agent("Left", 1)
    assert torso is not None
    assert torso.pos_m == pytest.approx(tuple(moved["torso"][:3, 3]), abs=1e-5)  # %g: 6 significant digits
