"""Perceptions both ways: the writer (agent/protocol/perception_text.py) writes, from the values the parser
(agent/protocol/perceptors.py) read out of each perception the real 0.7.3 server sent, the same bytes."""

from __future__ import annotations

import pytest
from captures import FIXTURES  # noqa: E402

from agent.protocol.perception_text import format_gs, format_hear, format_see, template_for_type
from agent.protocol.perceptors import Perception, parse_perception
from agent.protocol.sexp import parse


def _captured(name: str) -> list[str]:
    return [line for line in (FIXTURES / name).read_text().splitlines() if line.startswith("(")]


CAPTURED = [*(("agent_perceptors.txt", i, f) for i, f in enumerate(_captured("agent_perceptors.txt"))),
            *(("agent_perceptors_hetero4.txt", i, f) for i, f in enumerate(_captured("agent_perceptors_hetero4.txt")))]


def _written(p: Perception, robot_type: int) -> str:
    """The perception text of the values in ``p``, as the stub writes it."""
    gs = p.game_state
    assert gs is not None and p.gyro is not None and p.accel is not None and p.sim_time_s is not None
    assert gs.game_time_s is not None and gs.play_mode is not None
    gs_text = format_gs(gs.score_left or 0, gs.score_right or 0, gs.game_time_s, gs.play_mode, gs.unum, gs.team)
    hears = [format_hear(h.team or "", h.game_time_s, None if h.is_self else h.direction_deg, h.message)
             for h in p.heard]
    tpl = template_for_type(robot_type)
    angles = [p.joint_angles_deg[name] for name in tpl.joint_names]
    feet = {name: (f.centre_m, f.force_n) for name, f in p.foot_forces.items()}
    return tpl.frame(p.sim_time_s, gs_text, hears, p.gyro.rate_deg_s, p.accel.accel_m_s2, angles,
                     p.vision_text or "", feet)


@pytest.mark.parametrize(("name", "index", "frame"), CAPTURED, ids=[f"{n}:{i}" for n, i, _ in CAPTURED])
def test_the_values_parsed_from_a_real_perception_are_written_back_byte_for_byte(name: str, index: int,
                                                                                 frame: str) -> None:
    p = parse_perception(frame, vision=False)
    robot_type = 4 if "llj7" in p.joint_angles_deg else 0
    assert _written(p, robot_type) == frame


SEES = [(n, i, p.vision_text) for n, i, f in CAPTURED if (p := parse_perception(f, vision=False)).vision_text]


@pytest.mark.parametrize(("name", "index", "see"), SEES, ids=[f"{n}:{i}" for n, i, _ in SEES])
def test_the_see_writer_writes_each_real_see_block_byte_for_byte(name: str, index: int, see: str) -> None:
    """format_see given the items of a captured See block, in its order, writes that block."""
    objects: list[str] = []
    players: list[tuple[str, int, list[str]]] = []
    values: list[float] = []
    line_values: list[float] = []
    for item in parse(see)[0][1:]:
        if item[0] == "P":
            parts = [part[0] for part in item[3:]]
            players.append((item[1][1], int(item[2][1]), parts))
            values += [float(v) for part in item[3:] for v in part[1][1:]]
        elif item[0] == "L":
            line_values += [float(v) for v in item[1][1:] + item[2][1:]]
        else:
            assert not players and not line_values  # objects, then players, then lines
            objects.append(item[0])
            values += [float(v) for v in item[1][1:]]
    assert format_see(objects, players, len(line_values) // 6, values + line_values) == see


def test_format_see_of_nothing_and_of_odd_names() -> None:
    assert format_see([], [], 0, []) == "(See)"
    assert format_see([], [("T", 1, [])], 0, []) == "(See)"
    assert format_see(["B"], [("a%sb", 2, ["head"])], 1, [1, 2, 3, 4, 5, 6, 0.004, -0.004, 7, 8, 9, 10.005]) == (
        "(See (B (pol 1.00 2.00 3.00)) (P (team a%sb) (id 2) (head (pol 4.00 5.00 6.00)))"
        " (L (pol 0.00 -0.00 7.00) (pol 8.00 9.00 10.01)))")


def test_a_written_perception_parses_back_to_the_values_written_at_two_decimals() -> None:
    tpl = template_for_type(0)
    angles = [0.01 * i - 0.1 for i in range(len(tpl.joint_names))]
    feet = {"lf": ((0.01, -0.02, -0.015), (0.5, -1.25, 22.5))}
    text = tpl.frame(12.34, format_gs(1, 2, 3.5, "PlayOn", 7, "left"), [format_hear("Probe", 3.5, None, "hi")],
                     (0.5, -0.25, 1.0), (0.0, 0.125, 9.81), angles, "", feet)
    p = parse_perception(text)
    assert p.sim_time_s == 12.34
    gs = p.game_state
    assert gs is not None and (gs.unum, gs.team, gs.score_left, gs.score_right) == (7, "left", 1, 2)
    assert (gs.game_time_s, gs.play_mode) == (3.5, "PlayOn")
    assert p.gyro is not None and p.gyro.rate_deg_s == (0.5, -0.25, 1.0)
    assert p.accel is not None and p.accel.accel_m_s2 == (0.0, 0.12, 9.81)  # %.2f, like the server
    assert [p.joint_angles_deg[n] for n in tpl.joint_names] == [round(a, 2) for a in angles]
    assert p.foot_forces["lf"].force_n == (0.5, -1.25, 22.5) and "rf" not in p.foot_forces
    assert [(h.team, h.is_self, h.message) for h in p.heard] == [("Probe", True, "hi")]
