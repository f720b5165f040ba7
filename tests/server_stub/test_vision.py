"""The stub's See perceptor (RestrictedVisionPerceptor geometry, docs/server-facts.md §3.4) against hand geometry
and a capture."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from agent.protocol.scene_graph.writer import body_part_names
from agent.protocol.sexp import parse
from server_stub.perception.vision import LANDMARKS_M, VisionSensor, clip_segments, see_text

FIXTURES = Path(__file__).parents[1] / "fixtures"


def _head_pose(pos: tuple[float, float, float], yaw_deg: float) -> np.ndarray:
    """Head pose with rotation Rz(yaw): yaw 0 looks along world +y, -90 along +x."""
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    pose = np.eye(4)
    pose[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    pose[:3, 3] = pos
    return pose


def _objects(see: str) -> dict[str, tuple[float, float, float]]:
    expr = parse(see)[0]
    assert expr[0] == "See"
    out = {}
    for item in expr[1:]:
        if item[0] not in ("P", "L"):
            assert item[1][0] == "pol"
            out[item[0]] = tuple(float(v) for v in item[1][1:])
    return out


def _lines(see: str) -> list:
    return [item for item in parse(see)[0][1:] if item[0] == "L"]


def test_flag_seen_at_the_hand_computed_distance_and_angles() -> None:
    head = _head_pose((0.0, 0.0, 0.5), -90.0)  # looking along +x
    see = see_text(head, np.array([50.0, 0.0, 0.0]), [])
    f1r = _objects(see)["F1R"]  # (15, 10, 0): to the front-left, below
    assert f1r[0] == pytest.approx(math.sqrt(15**2 + 10**2 + 0.5**2), abs=0.006)
    assert f1r[1] == pytest.approx(math.degrees(math.atan2(10, 15)), abs=0.006)
    assert f1r[2] == pytest.approx(-math.degrees(math.atan2(0.5, math.hypot(15, 10))), abs=0.006)
    f2r = _objects(see)["F2R"]
    assert f2r[1] == pytest.approx(-math.degrees(math.atan2(10, 15)), abs=0.006)  # right = negative
    assert "F1L" not in _objects(see) and "G1L" not in _objects(see)  # behind


def test_ball_straight_ahead_has_zero_horizontal_angle() -> None:
    head = _head_pose((1.0, 2.0, 0.5), 0.0)  # looking along +y
    ball = _objects(see_text(head, np.array([1.0, 4.0, 0.042]), []))["B"]
    assert ball[0] == pytest.approx(math.hypot(2.0, 0.458), abs=0.006)
    assert ball[1] == pytest.approx(0.0, abs=0.006)
    assert ball[2] == pytest.approx(-math.degrees(math.atan2(0.458, 2.0)), abs=0.006)


def test_objects_outside_the_view_cones_or_too_close_are_not_reported() -> None:
    head = _head_pose((0.0, 0.0, 0.5), 0.0)
    assert "B" not in _objects(see_text(head, np.array([2.0, 0.5, 0.5]), []))  # h = -76 deg
    assert "B" not in _objects(see_text(head, np.array([0.0, 0.3, -0.5]), []))  # v = -73 deg
    assert "B" not in _objects(see_text(head, np.array([0.0, 0.05, 0.5]), []))  # 5 cm away
    assert "B" in _objects(see_text(head, np.array([0.0, 0.3, 0.0]), []))  # v = -59 deg


def test_lines_are_clipped_to_the_view_cone_edges() -> None:
    head = _head_pose((0.0, -5.0, 0.5), 0.0)  # looking along +y from y = -5
    lines = _lines(see_text(head, np.array([0.0, 50.0, 0.0]), []))
    hs = [float(p[2]) for line in lines for p in line[1:]]
    assert all(abs(h) <= 60.005 for h in hs)
    assert any(abs(abs(h) - 60.0) < 0.006 for h in hs)  # the touch/centre-circle lines cut at the edge
    visible, clipped = clip_segments(np.array([[[-10.0, 1.0, 0.0], [10.0, 1.0, 0.0]]]))
    assert visible.tolist() == [True]
    assert np.allclose(np.abs(clipped[0, :, 0]), math.tan(math.radians(60.0)))


def test_own_arms_are_seen_as_a_player_with_own_team_and_number() -> None:
    head = _head_pose((0.0, 0.0, 0.5), 0.0)
    parts = {n: np.eye(4) for n in body_part_names(0)}
    parts["head"] = head
    parts["rlowerarm"] = _head_pose((0.1, 0.15, 0.35), 0.0)
    parts["llowerarm"] = _head_pose((-0.1, 0.15, 0.35), 0.0)
    for foot in ("rfoot", "lfoot"):
        parts[foot] = _head_pose((0.0, -0.02, 0.0), 0.0)  # straight below: v = -90, not seen
    see = see_text(head, np.array([0.0, 3.0, 0.0]), [("Probe", 1, parts)])
    players = [item for item in parse(see)[0][1:] if item[0] == "P"]
    assert players == [["P", ["team", "Probe"], ["id", "1"],
                        ["rlowerarm", ["pol", *players[0][3][1][1:]]], ["llowerarm", ["pol", *players[0][4][1][1:]]]]]
    assert float(players[0][3][1][2]) < 0 < float(players[0][4][1][2])  # right arm right, left arm left


def test_text_uses_two_decimals_and_single_spaces_like_the_real_server() -> None:
    see = see_text(_head_pose((0.0, 0.0, 0.5), -90.0), np.array([2.0, 0.0, 0.042]), [])
    assert see.startswith("(See (")
    assert ")(" not in see and "  " not in see
    assert all(re.fullmatch(r"-?\d+\.\d\d", n) for n in re.findall(r"\(pol ([^)]*)\)", see)[0].split())


def test_captured_see_matches_the_geometry_of_the_captured_pose() -> None:
    """Line 4 of agent_perceptors.txt was seen from the pose of monitor frame 10 (robot not yet moved)."""
    frame = next(line.split("\t", 1)[1] for line in (FIXTURES / "monitor_stream.txt").read_text().splitlines()
                 if line.startswith("10\t"))
    nodes = parse(frame)[2]

    def slt(node: list) -> np.ndarray:
        return np.array([float(v) for v in node[2][1:]]).reshape(4, 4).T

    agent = [c for c in nodes[36] if isinstance(c, list) and c[0] == "nd"]
    parts = {n: slt(c) for n, c in zip(body_part_names(0), agent, strict=True)}
    ours = see_text(parts["head"], slt(nodes[35])[:3, 3], [("Probe", 1, parts)])
    line4 = (FIXTURES / "agent_perceptors.txt").read_text().splitlines()[3]
    captured = "(See " + line4.split("(See ", 1)[1].split(")(HJ", 1)[0] + ")"
    ours_obj, real_obj = _objects(ours), _objects(captured)
    assert set(ours_obj) == set(real_obj)
    for name, real in real_obj.items():
        mine = ours_obj[name]
        assert mine[0] == pytest.approx(real[0], rel=0.01, abs=0.05), name
        assert mine[1] == pytest.approx(real[1], abs=0.6), name
        assert mine[2] == pytest.approx(real[2], abs=0.6), name
    assert len(_lines(ours)) == len(_lines(captured))


class _Rec:
    def __init__(self, agent_id: int, robot_id: int | None, team: str | None, unum: int | None) -> None:
        self.agent_id, self.robot_id, self.team_name, self.unum, self.killed = agent_id, robot_id, team, unum, False


class _World:
    def __init__(self) -> None:
        self.ball_pos_m = np.array([1.0, 0.0, 0.042])
        self.poses = {n: np.eye(4) for n in body_part_names(0)}
        self.poses["head"] = _head_pose((0.0, 0.0, 0.5), -90.0)

    def body_part_names(self, rid: int) -> tuple[str, ...]:
        return tuple(self.poses)

    def body_pose_array(self, rid: int) -> np.ndarray:
        return np.array(list(self.poses.values()))

    def ball_pose(self) -> np.ndarray:
        pose = np.eye(4)
        pose[:3, 3] = self.ball_pos_m
        return pose


class _Server:
    def __init__(self, recs: list[_Rec]) -> None:
        self.agents = recs
        self.cycle = 0
        self.structure_version = 0


def test_sensor_noise_is_seedable_small_and_switchable() -> None:
    rec = _Rec(0, 0, "Probe", 1)
    server = _Server([rec])
    exact = VisionSensor(_World(), np.random.default_rng(1), noise=False).see(server, rec)
    a = VisionSensor(_World(), np.random.default_rng(7), noise=True).see(server, rec)
    b = VisionSensor(_World(), np.random.default_rng(7), noise=True).see(server, rec)
    assert a == b != exact
    ball_exact, ball_noisy = _objects(exact)["B"], _objects(a)["B"]
    assert ball_noisy[0] == pytest.approx(ball_exact[0], abs=0.03)
    assert ball_noisy[1] == pytest.approx(ball_exact[1], abs=1.5)


def test_sensor_returns_nothing_for_an_agent_without_robot_and_skips_uninitialised_players() -> None:
    world = _World()
    sensor = VisionSensor(world, np.random.default_rng(0), noise=False)
    viewer, ghost = _Rec(0, 0, None, None), _Rec(1, None, None, None)
    assert sensor.see(_Server([viewer, ghost]), ghost) == ""
    see = sensor.see(_Server([viewer, ghost]), viewer)
    assert "(P " not in see and "(B (pol" in see
    assert set(_objects(see)) <= set(LANDMARKS_M) | {"B"}


class _CycleServer:
    def __init__(self, recs: list[_Rec]) -> None:
        self.agents = recs
        self.cycle = 0
        self.structure_version = 0


def _player_heads(see: str) -> dict[tuple[str, int], float]:
    """(team, id) -> distance of that player's head in a See text."""
    out = {}
    for item in parse(see)[0][1:]:
        if item[0] == "P":
            team, unum = item[1][1], int(item[2][1])
            heads = [x for x in item[3:] if x[0] == "head"]  # a viewer sees its own arms, not its head
            if heads:
                out[(team, unum)] = float(heads[0][1][1])
    return out


def test_two_robots_see_each_other_in_one_cycle_and_a_move_shows_in_the_next() -> None:
    from server_stub.physics.world import NaoWorld

    world = NaoWorld()
    a = world.add_robot(0, (-1.0, 0.0, 0.385), yaw_deg=-90.0)  # faces +x, towards b
    b = world.add_robot(0, (1.0, 0.0, 0.385), yaw_deg=90.0)  # faces -x, towards a
    ra, rb = _Rec(0, a, "Alpha", 1), _Rec(1, b, "Beta", 2)
    server = _CycleServer([ra, rb])
    sensor = VisionSensor(world, np.random.default_rng(0), noise=False)
    seen_by_a, seen_by_b = _player_heads(sensor.see(server, ra)), _player_heads(sensor.see(server, rb))
    assert seen_by_a[("Beta", 2)] == pytest.approx(2.0, abs=0.05)
    assert seen_by_b[("Alpha", 1)] == pytest.approx(2.0, abs=0.05)
    world.place_robot(b, (2.0, 0.0, 0.385))
    server.cycle += 1  # the server's next perception cycle
    assert _player_heads(sensor.see(server, ra))[("Beta", 2)] == pytest.approx(3.0, abs=0.05)
