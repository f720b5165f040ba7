"""Scene-graph text of the stub's monitor port against the real 0.7.3 capture (tests/fixtures/monitor_stream.txt)."""

from __future__ import annotations

import re

import numpy as np
import pytest
from captures import monitor_frames  # noqa: E402

from agent.protocol.scene_graph import static_scene
from agent.protocol.scene_graph.writer import (
    SLT_CHANGE_THRESHOLD,
    AgentSceneInfo,
    PredicateWriter,
    SceneGraphWriter,
    body_part_names,
)
from agent.protocol.sexp import parse


def _frames() -> dict[int, str]:
    return monitor_frames()


FRAMES = _frames()


def _slt(node: list) -> np.ndarray:
    """Row-major 4x4 of a parsed (nd TRF (SLT ...) ...) node."""
    slt = next(c for c in node if isinstance(c, list) and c and c[0] == "SLT")
    return np.array([float(v) for v in slt[1:]]).reshape(4, 4).T


def _children(node: list) -> list[list]:
    return [c for c in node if isinstance(c, list) and c and c[0] == "nd"]


def _shape(node: list) -> list:
    """Structure of a parsed node without SLT values."""
    return [c if isinstance(c, str) else ("SLT" if c[0] == "SLT" else _shape(c)) for c in node]


def _captured_poses(frame: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    nodes = parse(FRAMES[frame])[2]
    ball = _slt(nodes[35])
    parts = {name: _slt(n) for name, n in zip(body_part_names(0), _children(nodes[36]), strict=True)}
    return ball, parts


def _writer(agents: list[AgentSceneInfo]) -> SceneGraphWriter:
    w = SceneGraphWriter()
    w.set_structure(agents)
    return w


class _Game:
    def __init__(self) -> None:
        self.game_time_s = 0.0
        self.half = 1
        self.score_left = 0
        self.score_right = 0
        self.team_left: str | None = None
        self.team_right: str | None = None
        self.fouls: list[tuple[int, int, int, int]] = []
        self.mode = 0

    def play_mode_index(self) -> int:
        return self.mode


def test_full_state_reproduces_the_captured_scene_after_init_byte_for_byte() -> None:
    ball, parts = _captured_poses(10)
    w = _writer([AgentSceneInfo(0, 0, "left", 1)])
    text = w.full_state(w.collect_matrices(ball, [parts]))
    captured_scene = FRAMES[10][FRAMES[10].index("(RSG 0 1)") + len("(RSG 0 1)"):]
    assert text == captured_scene


def test_full_state_before_init_uses_team_and_number_placeholders_like_the_capture() -> None:
    ball, parts = _captured_poses(9)
    w = _writer([AgentSceneInfo(0, 0, None, None)])
    text = w.full_state(w.collect_matrices(ball, [parts]))
    assert _shape(parse(text)[0]) == _shape(parse(FRAMES[9])[2])
    assert "matTeam" in text and "matNum " in text and "matLeft" not in text


def test_full_state_has_35_static_nodes_then_ball_then_agents_in_order() -> None:
    ball, parts = _captured_poses(10)
    w = _writer([AgentSceneInfo(0, 0, "left", 1), AgentSceneInfo(1, 0, "right", 7)])
    nodes = parse(w.full_state(w.collect_matrices(ball, [parts, parts])))[0]
    assert len(nodes) == static_scene.STATIC_NODE_COUNT + 1 + 2
    assert "models/soccerball.obj" in str(nodes[35])
    first, second = str(nodes[36]), str(nodes[37])
    assert "matLeft" in first and "matNum1" in first
    assert "matRight" in second and "matNum7" in second and "matLeft" not in second
    assert np.allclose(_slt(nodes[36]), np.eye(4))
    assert np.allclose(_slt(_children(nodes[36])[0]), parts["torso"])


def test_every_mesh_is_visible_in_the_full_state_except_the_selection_marker() -> None:
    ball, parts = _captured_poses(10)
    w = _writer([AgentSceneInfo(0, 0, "left", 1)])
    text = w.full_state(w.collect_matrices(ball, [parts]))
    meshes = re.findall(r"\(nd (?:StaticMesh|SMN) \(setVisible (\d)\)[^)]*\)(?: \(setTransparent\))? \(load ([^ )]+)",
                        text)
    assert meshes
    for visible, model in meshes:
        assert visible == ("0" if model == "StdUnitCylinder" else "1"), model


def test_type4_agent_has_toes_after_the_feet_and_type4_meshes() -> None:
    names = body_part_names(4)
    assert names.index("rtoe") == names.index("rfoot") + 1
    assert names.index("ltoe") == names.index("lfoot") + 1
    poses = {n: np.eye(4) for n in names}
    w = _writer([AgentSceneInfo(0, 4, "left", 2)])
    nodes = parse(w.full_state(w.collect_matrices(np.eye(4), [poses])))[0]
    assert len(_children(nodes[36])) == 25
    text = str(nodes[36])
    assert "models/naobody4.obj" in text and "models/rshank4.obj" in text and "matType4" in text


def test_unchanged_delta_equals_a_captured_delta_with_its_slts_removed() -> None:
    ball, parts = _captured_poses(10)
    w = _writer([AgentSceneInfo(0, 0, "left", 1)])
    m = w.collect_matrices(ball, [parts])
    w.full_state(m)
    captured = FRAMES[89][FRAMES[89].index("(RDS 0 1)") + len("(RDS 0 1)"):]
    assert "SLT" in captured
    assert w.delta(m) == re.sub(r" \(SLT [^)]*\)", "", captured)


def test_delta_tree_mirrors_the_full_state_tree() -> None:
    ball, parts = _captured_poses(10)
    w = _writer([AgentSceneInfo(0, 0, "left", 1), AgentSceneInfo(1, 4, "right", 3)])
    poses4 = {n: np.eye(4) for n in body_part_names(4)}
    m = w.collect_matrices(ball, [parts, poses4])
    full = parse(w.full_state(m))[0]
    m2 = m.copy()
    m2[:, 12] += 1.0  # everything moved: every transform carries an SLT

    def tree(node: list) -> list:
        return [tree(c) for c in _children(node)]

    delta = parse(w.delta(m2))[0]
    assert [tree(n) for n in delta] == [tree(n) for n in full]


def test_delta_after_motion_contains_only_the_moved_nodes() -> None:
    ball, parts = _captured_poses(10)
    w = _writer([AgentSceneInfo(0, 0, "left", 1)])
    w.full_state(w.collect_matrices(ball, [parts]))
    moved = dict(parts)
    moved["rfoot"] = parts["rfoot"].copy()
    moved["rfoot"][0, 3] += 0.02
    nodes = parse(w.delta(w.collect_matrices(ball, [moved])))[0]
    agent_children = _children(nodes[36])
    with_slt = [i for i, c in enumerate(agent_children) if any(isinstance(x, list) and x[0] == "SLT" for x in c)]
    assert with_slt == [body_part_names(0).index("rfoot")]
    assert np.allclose(_slt(agent_children[with_slt[0]]), moved["rfoot"], atol=1e-4)
    assert "SLT" not in str(nodes[35])


def test_delta_threshold_is_relative_to_the_value_last_sent() -> None:
    ball, parts = _captured_poses(10)
    w = _writer([AgentSceneInfo(0, 0, "left", 1)])
    w.full_state(w.collect_matrices(ball, [parts]))
    step = 0.6 * SLT_CHANGE_THRESHOLD
    b1 = ball.copy()
    b1[0, 3] += step
    assert "SLT" not in w.delta(w.collect_matrices(b1, [parts]))  # 0.003 since last sent
    b2 = ball.copy()
    b2[0, 3] += 2 * step
    assert "SLT" in str(parse(w.delta(w.collect_matrices(b2, [parts])))[0][35])  # 0.006 since last sent
    assert "SLT" not in w.delta(w.collect_matrices(b2, [parts]))


def test_full_state_for_one_new_monitor_leaves_the_shared_cache_alone() -> None:
    ball, parts = _captured_poses(10)
    w = _writer([AgentSceneInfo(0, 0, "left", 1)])
    w.full_state(w.collect_matrices(ball, [parts]))
    b = ball.copy()
    b[1, 3] += 0.1
    w.full_state(w.collect_matrices(b, [parts]), update_cache=False)
    assert "SLT" in str(parse(w.delta(w.collect_matrices(b, [parts])))[0][35])


def test_slt_numbers_use_cpp_default_stream_format() -> None:
    pose = np.eye(4)
    pose[:3, 3] = (-4.37114e-08, -0.0, 0.9983)
    w = _writer([])
    text = w.full_state(w.collect_matrices(pose, []))
    assert "(SLT 1 0 0 0 0 1 0 0 0 0 1 0 -4.37114e-08 -0 0.9983 1)" in text


def test_predicates_of_a_full_state_equal_the_captured_list() -> None:
    game = _Game()
    game.team_left = "Probe"
    captured = FRAMES[10][: FRAMES[10].index("(RSG 0 1)")]
    assert PredicateWriter().full(game) == captured
    game.team_left = None
    assert PredicateWriter().full(game) == FRAMES[0][: FRAMES[0].index("(RSG 0 1)")]


def test_delta_predicates_send_time_always_and_other_items_only_on_change() -> None:
    game = _Game()
    pw = PredicateWriter()
    pw.full(game)
    assert pw.delta(game) == "((time 0))"
    game.game_time_s = 6.28
    game.mode = 3
    game.team_left = "Probe"
    assert pw.delta(game) == "((time 6.28)(team_left Probe)(play_mode 3))"
    assert pw.delta(game) == "((time 6.28))"
    game.score_left, game.half = 2, 2
    game.fouls.append((0, 4, 1, 3))
    assert pw.delta(game) == "((time 6.28)(half 2)(score_left 2)(foul 0 4 1 3))"
    assert pw.delta(game) == "((time 6.28))"


@pytest.mark.parametrize("frame", [0, 9, 10, 89])
def test_stub_frames_parse_as_three_expressions_like_the_real_ones(frame: int) -> None:
    assert len(parse(FRAMES[frame])) == 3
    ball, parts = _captured_poses(10)
    w = _writer([AgentSceneInfo(0, 0, "left", 1)])
    m = w.collect_matrices(ball, [parts])
    game = _Game()
    full = PredicateWriter().full(game) + "(RSG 0 1)" + w.full_state(m)
    delta = PredicateWriter().delta(game) + "(RDS 0 1)" + w.delta(m)
    assert [len(parse(full)), len(parse(delta))] == [3, 3]
