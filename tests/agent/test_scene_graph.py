"""Monitor scene-graph model on the captured rcssserver3d 0.7.3 stream (tests/fixtures/monitor_stream.txt)."""

from __future__ import annotations

import math

import pytest
from captures import monitor_stream  # noqa: E402

from agent.protocol.errors import ProtocolError
from agent.protocol.play_modes import PLAY_MODES
from agent.protocol.scene_graph.reader import SceneGraph, SceneGraphError, SceneNode

# README example: torso SLT after (beam -2 1 0) (forward = +x with 3.3 deg of beam noise)
BEAM_SLT = "-0.05784 -0.9983 0 0 0.9983 -0.05784 4e-05 0 -4e-05 2e-06 1 0 -2.003 0.9571 0.3829 1"


def _stream() -> list[tuple[int, str]]:
    return monitor_stream()


def _frame(index: int) -> str:
    return dict(_stream())[index]


def _rds(root: SceneNode, slt: dict[tuple[int, ...], str] | None = None,
         visible: dict[tuple[int, ...], int] | None = None, predicates: str = "((time 1.5))") -> str:
    """A partial frame with the model's shape; SLT / setVisible at the given index paths."""
    slt = slt or {}
    visible = visible or {}

    def node(n: SceneNode, path: tuple[int, ...]) -> str:
        parts = ["(nd"]
        if n.kind in ("StaticMesh", "SMN"):
            parts.append(f" {n.kind}")
        if path in slt:
            parts.append(f" (SLT {slt[path]})")
        if path in visible:
            parts.append(f" (setVisible {visible[path]})")
        parts.extend(node(c, (*path, i)) for i, c in enumerate(n.children))
        parts.append(")")
        return "".join(parts)

    return predicates + "(RDS 0 1)(" + "".join(node(c, (i,)) for i, c in enumerate(root.children)) + ")"


def _model_at(index: int) -> SceneGraph:
    """Model after applying the captured frames in order up to ``index``."""
    sg = SceneGraph()
    for i, frame in _stream():
        if i > index:
            break
        sg.apply_frame(frame)
    return sg


def test_full_state_0_has_the_ball_at_node_35_and_no_robot() -> None:
    sg = SceneGraph()
    assert sg.apply_frame(_frame(0)) == "full"
    assert sg.root is not None and len(sg.root.children) == 36
    assert sg.root.children[35].children[0].mesh == "models/soccerball.obj"
    assert sg.ball_pos_m() == pytest.approx((0.0, 0.0, 0.0402764))
    assert sg.agents() == []
    g = sg.game
    assert g.play_mode == "BeforeKickOff" and g.half == 1 and (g.score_left, g.score_right) == (0, 0)
    assert g.play_modes == PLAY_MODES
    assert g.field_params["FieldLength"] == 30 and g.field_params["BallRadius"] == pytest.approx(0.042)


def test_full_state_9_has_an_uninitialised_robot_and_10_the_left_number_1() -> None:
    sg = _model_at(9)
    (pose,) = sg.agents()
    assert (pose.team, pose.unum, pose.robot_type, pose.top_index) == (None, None, 0, 36)
    assert sg.snapshot().agents == {} and len(sg.snapshot().unassigned_agents) == 1
    sg.apply_frame(_frame(10))
    snap = sg.snapshot()
    assert set(snap.agents) == {("Left", 1)}
    assert snap.agents[("Left", 1)].robot_type == 0


def test_deltas_in_order_give_the_beamed_then_settled_torso() -> None:
    # the probe beamed to (-3, 1, 30 deg) (agent_perceptors_sent.txt); beam noise 0.05 m / 10 deg
    sg = _model_at(12)
    pose = sg.agent("Left", 1)
    assert pose is not None
    assert pose.pos_m[0] == pytest.approx(-3.0, abs=0.06) and pose.pos_m[1] == pytest.approx(1.0, abs=0.06)
    assert pose.yaw_deg == pytest.approx(30.0, abs=10.0)
    assert pose.up_z == pytest.approx(1.0, abs=1e-3)
    sg.apply_frame(_frame(15))
    settled = sg.agent("Left", 1)
    assert settled is not None and settled.pos_m[2] == pytest.approx(0.3829, abs=0.002)  # README's settled height


def test_partial_updates_apply_by_child_index_to_the_moving_arms() -> None:
    sg = _model_at(89)
    assert sg.partial_updates_applied > 0 and sg.mismatches == 0 and not sg.needs_full_state
    assert sg.game.game_time_s == pytest.approx(2.16)
    # the arms' SLTs of frame 89 are near the origin (after the trainer's (agent ... (pos 0 0 0.4)))
    shoulder = sg.part_matrix(36, "rupperarm0.obj")
    assert shoulder is not None
    assert abs(shoulder[0, 3]) < 0.3 and abs(shoulder[1, 3]) < 0.3 and 0.3 < shoulder[2, 3] < 0.6


def test_readme_beam_example_torso_faces_plus_x_with_yaw_minus_3_3_deg() -> None:
    sg = _model_at(10)
    assert sg.root is not None
    sg.apply_frame(_rds(sg.root, slt={(36, 0): BEAM_SLT}))
    pose = sg.agent("Left", 1)
    assert pose is not None
    assert pose.pos_m == pytest.approx((-2.003, 0.9571, 0.3829))
    assert pose.forward[0] == pytest.approx(0.9983)  # forward = local +y column = +x
    assert pose.yaw_deg == pytest.approx(math.degrees(math.atan2(-0.05784, 0.9983)))
    assert pose.yaw_deg == pytest.approx(-3.3, abs=0.05)
    assert pose.up == pytest.approx((-4e-05, 2e-06, 1.0))


def test_torso_pose_composes_a_non_identity_agent_top_node() -> None:
    text = _frame(10)
    ball = text.index("soccerball.obj")
    identity_top = "(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1)"
    top = text.index(identity_top, ball)
    # agent top node rotated by +90 deg about z and shifted by (1, 2, 0)
    moved = text[:top] + "(nd TRF (SLT 0 1 0 0 -1 0 0 0 0 0 1 0 1 2 0 1)" + text[top + len(identity_top):]
    plain, shifted = SceneGraph(), SceneGraph()
    plain.apply_frame(text)
    shifted.apply_frame(moved)
    p, q = plain.agent("Left", 1), shifted.agent("Left", 1)
    assert p is not None and q is not None
    assert q.pos_m == pytest.approx((1.0 - p.pos_m[1], 2.0 + p.pos_m[0], p.pos_m[2]), abs=1e-9)
    assert q.yaw_deg == pytest.approx(math.remainder(p.yaw_deg + 90.0, 360.0), abs=1e-9)


def test_structure_mismatch_requests_a_full_state_and_never_raises() -> None:
    sg = _model_at(12)
    before = sg.agent("Left", 1)
    two_agents = _frame(15).replace("(RDS 0 1)(", "(RDS 0 1)((nd)", 1)  # one node too many
    assert sg.apply_frame(two_agents) == "skipped"
    assert sg.needs_full_state and sg.mismatches == 1
    assert sg.snapshot().stale
    assert sg.agent("Left", 1) == before
    # later deltas are ignored until a full state arrives, then the model is fresh again
    assert sg.apply_frame(_frame(18)) == "skipped"
    sg.apply_frame(_frame(10))
    assert not sg.needs_full_state and not sg.snapshot().stale
    assert sg.apply_frame(_frame(18)) == "partial"


def test_mesh_where_the_model_has_a_transform_is_a_mismatch() -> None:
    sg = _model_at(0)
    bad = _frame(1).replace("(nd(nd))", "(nd(nd SMN))", 1)  # node 0's child is a Light, not a mesh
    assert sg.apply_frame(bad) == "skipped" and sg.needs_full_state


def test_partial_update_before_any_full_state_is_skipped() -> None:
    sg = SceneGraph()
    assert sg.apply_frame(_frame(1)) == "skipped"
    assert sg.needs_full_state and not sg.has_full_state
    assert sg.game.game_time_s == 0.0


def test_nan_in_an_slt_keeps_the_previous_matrix_and_is_counted() -> None:
    sg = _model_at(12)
    assert sg.root is not None
    before = sg.agent("Left", 1)
    nan_slt = "nan 0 0 0 0 1 0 0 0 0 1 0 5 5 0.4 1"
    sg.apply_frame(_rds(sg.root, slt={(36, 0): nan_slt}, predicates="((time nan))"))
    assert sg.nan_count == 2
    after = sg.agent("Left", 1)
    assert after is not None and before is not None and after.pos_m == before.pos_m
    assert sg.game.game_time_s == 0.0


def test_set_visible_toggles_a_mesh() -> None:
    sg = _model_at(10)
    assert sg.root is not None
    marker = sg.root.children[36].children[0].children[1].children[0]
    assert marker.kind == "SMN" and not marker.visible  # the selection marker starts hidden
    sg.apply_frame(_rds(sg.root, visible={(36, 0, 1, 0): 1}))
    assert marker.visible
    sg.apply_frame(_rds(sg.root, visible={(36, 0, 1, 0): 0}))
    assert not marker.visible


def test_play_mode_uses_the_stream_list_and_falls_back_to_the_0_7_3_table() -> None:
    sg = SceneGraph()
    sg.apply_frame("((play_mode 3))(RDS 0 1)()")
    assert sg.game.play_mode == "PlayOn"
    custom = "((play_modes A B C D)(play_mode 2))(RSG 0 1)()"
    sg.apply_frame(custom)
    assert sg.game.play_mode == "C"
    sg.apply_frame("((play_mode 9))(RDS 0 1)()")
    assert sg.game.play_mode == "unknown"


def test_game_predicates_scores_teams_half_and_fouls() -> None:
    sg = _model_at(10)
    sg.apply_frame(_frame(12).replace("((time 0))", "((time 7.5)(team_left Probe)(half 2)(score_left 2)"
                                      "(score_right 1)(play_mode 13)(foul 1 4 1 1))", 1))
    snap = sg.snapshot()
    assert (snap.game_time_s, snap.half, snap.score_left, snap.score_right) == (7.5, 2, 2, 1)
    assert snap.play_mode == "Goal_Left" and sg.game.team_left == "Probe"
    assert [(f.index, f.foul_type, f.team, f.unum) for f in sg.new_fouls] == [(1, 4, "Left", 1)]


def test_malformed_frames_raise_typed_errors() -> None:
    sg = SceneGraph()
    with pytest.raises(SceneGraphError):
        sg.apply_frame("((time 0))(XYZ 0 1)()")
    with pytest.raises(SceneGraphError):
        sg.apply_frame("((time 0))")
    with pytest.raises(ProtocolError):
        sg.apply_frame("((time 0)(RSG 0 1)(")


def test_killed_robot_disappears_with_the_next_full_state() -> None:
    sg = _model_at(10)
    sg.apply_frame(_frame(0))  # the scene without the robot
    assert sg.agents() == [] and sg.snapshot().agents == {}
    assert sg.ball_pos_m() is not None
