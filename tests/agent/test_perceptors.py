"""Perception parsing: every captured frame, hand-read values, fast path == generic path, bad input."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agent.protocol.errors import PerceptorError, ProtocolError
from agent.protocol.perceptors import (
    parse_perception,
    parse_perception_fast,
    parse_perception_generic,
)

FIXTURES = Path(__file__).parents[1] / "fixtures"
FRAMES = (FIXTURES / "agent_perceptors.txt").read_text().splitlines()
HETERO4 = [ln for ln in (FIXTURES / "agent_perceptors_hetero4.txt").read_text().splitlines() if ln.startswith("(")]


def test_fixture_sizes() -> None:
    assert len(FRAMES) == 80
    assert len(HETERO4) == 2


@pytest.mark.parametrize("index", range(len(FRAMES) + len(HETERO4)))
def test_fast_path_handles_every_captured_frame_and_equals_the_generic_path(index: int) -> None:
    frame = (FRAMES + HETERO4)[index]
    fast = parse_perception_fast(frame)
    assert fast is not None
    assert repr(fast) == repr(parse_perception_generic(frame))
    assert repr(parse_perception(frame.encode("ascii"))) == repr(fast)


def test_every_frame_has_time_gs_gyro_acc_and_22_joints() -> None:
    times = []
    for frame in FRAMES:
        p = parse_perception(frame)
        assert p.gyro is not None and p.gyro.name == "torso"
        assert p.accel is not None and p.game_state is not None
        assert len(p.joint_angles_deg) == 22
        times.append(p.sim_time_s)
    assert all(b - a == pytest.approx(0.02) for a, b in zip(times, times[1:], strict=False))


def test_first_frame_values_read_by_hand() -> None:
    p = parse_perception(FRAMES[0])
    assert p.sim_time_s == 142.01
    assert p.game_state is not None and p.game_state.play_mode == "BeforeKickOff"
    assert p.game_state.game_time_s == 0.0 and p.game_state.score_left == 0
    assert p.game_state.unum is None and p.game_state.team is None
    assert p.accel is not None and p.accel.accel_m_s2 == (0.0, 0.0, 0.0)
    v = p.vision
    assert v is not None
    f1l = v.flags["F1L"]
    assert (f1l.distance_m, f1l.horizontal_deg, f1l.vertical_deg) == (18.67, 53.99, -5.03)
    assert v.ball is not None and v.ball.pol == (1.88, -0.19, -58.14)
    assert v.lines[0].start == (1.90, -0.24, -59.91) and v.lines[0].end == (11.12, 0.07, -8.54)
    assert len(v.lines) == FRAMES[0].count("(L ") == 9
    assert math.copysign(1.0, p.joint_angles_deg["hj1"]) == -1.0  # "-0.00" keeps its sign


def test_line_3_carries_unum_and_team() -> None:
    gs = parse_perception(FRAMES[2]).game_state
    assert gs is not None and gs.unum == 1 and gs.team == "left"
    others = [parse_perception(f).game_state for f in FRAMES[:2] + FRAMES[3:]]
    assert all(g is not None and g.unum is None for g in others)


def test_line_4_sees_its_own_arms_as_a_player() -> None:
    v = parse_perception(FRAMES[3]).vision
    assert v is not None
    player = v.players[0]
    assert player.team == "Probe" and player.unum == 1
    assert player.parts["rlowerarm"] == (0.18, -35.68, -23.27)
    assert v.goal_posts["G2R"].distance_m == 30.98


def test_line_6_foot_forces() -> None:
    p = parse_perception(FRAMES[5])
    assert p.foot_forces["rf"].force_n[2] == 106.87
    assert set(p.foot_forces) == {"lf", "rf"}
    assert all(not parse_perception(f).foot_forces for f in FRAMES[:5])


def test_play_mode_switches_to_play_on_at_line_55() -> None:
    modes = [parse_perception(f).game_state.play_mode for f in FRAMES]  # type: ignore[union-attr]
    assert set(modes[:54]) == {"BeforeKickOff"} and set(modes[54:]) == {"PlayOn"}


def test_hetero4_toes() -> None:
    p = parse_perception(HETERO4[0])
    assert {"rlj7", "llj7"} <= set(p.joint_angles_deg)
    assert len(p.joint_angles_deg) == 24
    assert {"rf", "rf1", "lf", "lf1"} == set(p.foot_forces)
    total = sum(f.force_n[2] for f in p.foot_forces.values())
    assert total == pytest.approx(4.607 * 9.81, rel=0.02)
    assert p.vision is not None and parse_perception(HETERO4[1]).vision is None


def test_unknown_play_mode_kept_as_text() -> None:
    p = parse_perception("(time (now 1.00))(GS (sl 0) (sr 0) (t 0.00) (pm NewMode))")
    assert p.game_state is not None and p.game_state.play_mode == "NewMode"
    assert p.game_state.play_mode_index is None


@pytest.mark.parametrize("frame", [
    "(time (now 1.00))(hear Probe 12.30 self hello)(HJ (n hj1) (ax 1.00))",
    "(time  (now 1.00))(hear 12.30 -45.67 hi)",
])
def test_hear_forms(frame: str) -> None:
    p = parse_perception(frame)
    assert repr(p) == repr(parse_perception_generic(frame))
    h = p.heard[0]
    assert h.game_time_s == 12.3
    if "self" in frame:
        assert h.team == "Probe" and h.is_self and h.direction_deg is None and h.message == "hello"
    else:
        assert h.team is None and not h.is_self and h.direction_deg == -45.67 and h.message == "hi"


def test_see_extras_and_other_spacing_take_the_generic_path() -> None:
    frame = "(time (now 1.00)) (See (mypos 1.00 2.00 0.50)(myorien 30.00) (ballpos 0 0 0.04) (B (pol 1 2 3)))"
    assert parse_perception_fast(frame) is None
    v = parse_perception(frame).vision
    assert v is not None and v.my_pos_m == (1.0, 2.0, 0.5) and v.my_orien_deg == 30.0
    assert v.ball_pos_m == (0.0, 0.0, 0.04) and v.ball is not None


def test_nan_and_scientific_values_are_numbers() -> None:
    p = parse_perception("(HJ (n hj1) (ax nan))(HJ (n hj2) (ax -4.37114e-08))")
    assert math.isnan(p.joint_angles_deg["hj1"]) and p.joint_angles_deg["hj2"] == -4.37114e-08


def test_unknown_perceptor_is_kept_raw_not_fatal(caplog: pytest.LogCaptureFixture) -> None:
    frame = "(time (now 1.00))(AgentState (battery 100) (temp 20))(TCH (n bumper) (val 0))(TCH (n x) (val 1))"
    p = parse_perception(frame)
    assert p.unknown["AgentState"] == [["AgentState", ["battery", "100"], ["temp", "20"]]]
    assert len(p.unknown["TCH"]) == 2
    assert p.sim_time_s == 1.0


@pytest.mark.parametrize("frame", [
    "(HJ (n hj1))",
    "(HJ (n hj1) (ax abc))",
    "(time (now))",
    "(time 1)",
    "(GYR (n torso) (rt 1 2))",
    "(ACC (n torso) (a x 0 0))",
    "(FRP (n lf) (c 0 0 0))",
    "(GS (unum one))",
    "(GS (sl))",
    "(See (B (pol 1 2)))",
    "(See (L (pol 1 2 3)))",
    "(See (P (id x)))",
    "(hear a b c d e)",
    "(hear 1.0 self)",
    "((HJ) 1)",
])
def test_wrong_shapes_raise_perceptor_error(frame: str) -> None:
    with pytest.raises(PerceptorError):
        parse_perception(frame)


@settings(max_examples=300)
@given(st.sampled_from(FRAMES + HETERO4), st.data())
def test_truncated_or_corrupted_frames_raise_only_protocol_errors(frame: str, data: st.DataObject) -> None:
    raw = bytearray(frame.encode("ascii"))
    cut = data.draw(st.integers(min_value=0, max_value=len(raw)))
    raw = raw[:cut]
    if raw and data.draw(st.booleans()):
        pos = data.draw(st.integers(min_value=0, max_value=len(raw) - 1))
        raw[pos] = data.draw(st.integers(min_value=0, max_value=255))
    try:
        p = parse_perception(bytes(raw))
    except ProtocolError:
        with pytest.raises(ProtocolError):  # both paths reject it
            parse_perception_generic(bytes(raw))
        return
    assert repr(p) == repr(parse_perception_generic(bytes(raw)))


@settings(max_examples=300)
@given(st.binary(max_size=300))
def test_random_bytes_raise_only_protocol_errors(data: bytes) -> None:
    try:
        parse_perception(data)
    except ProtocolError:
        pass


def test_a_lazily_parsed_see_block_gives_the_same_vision_on_demand() -> None:
    from agent.protocol.perceptors import parse_perception as parse_p

    frames = [ln for ln in (Path(__file__).parents[1] / "fixtures" / "agent_perceptors.txt").read_text().splitlines()
              if "(See" in ln]
    assert frames
    for frame in frames:
        eager = parse_p(frame)
        lazy = parse_p(frame, vision=False)
        assert lazy.vision is None and lazy.vision_text is not None
        assert lazy.joint_angles_deg == eager.joint_angles_deg
        assert repr(lazy.parsed_vision()) == repr(eager.vision)  # repr: the captures hold nan (nan != nan)


def test_the_world_model_builds_a_lazy_see_block_when_read() -> None:
    from agent.protocol.perceptors import parse_perception as parse_p
    from agent.world_model import WorldModel

    frame = next(ln for ln in (Path(__file__).parents[1] / "fixtures" / "agent_perceptors.txt").read_text().splitlines()
                 if "(See" in ln)
    world = WorldModel(0)
    world.update(parse_p(frame, vision=False))
    assert repr(world.vision) == repr(parse_p(frame).vision)
    assert world.vision_time_s == parse_p(frame).sim_time_s
