"""Trainer commands on the monitor port, with the real 0.7.3 semantics (docs/server-facts.md §9,
fixtures/trainer_effects.txt)."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from server_stub.rules.game_state import StubGameState
from server_stub.rules.trainer_commands import TrainerCommands


class _Rec:
    def __init__(self, agent_id: int, robot_id: int | None, unum: int, side: str) -> None:
        self.agent_id, self.robot_id, self.unum, self.team_side = agent_id, robot_id, unum, side
        self.killed = False
        self.robot_type = 0
        self.connected_order = agent_id


class _World:
    def __init__(self) -> None:
        self.calls: list[tuple] = []
        self.ball_pos_m = np.array([1.0, 0.5, 0.042])
        self.torso = np.eye(4)
        self.torso[:3, 3] = (-1.0, 1.0, 0.38)

    def place_robot(self, rid: int, pos_m: tuple, yaw_deg: float | None = None) -> None:
        self.calls.append(("place", rid, tuple(pos_m), yaw_deg))

    def set_ball(self, pos_m: tuple | None = None, vel_m_s: tuple | None = None) -> None:
        self.calls.append(("ball", pos_m, vel_m_s))

    def body_poses(self, rid: int) -> dict[str, np.ndarray]:
        foot = self.torso.copy()
        foot[0, 3] += 0.1
        return {"torso": self.torso, "rfoot": foot}

    def save_state(self) -> bytes:
        return b"state"

    def restore_state(self, state: bytes) -> None:
        self.calls.append(("restore", state))


class _Server:
    def __init__(self) -> None:
        self.world = _World()
        self.game = StubGameState()
        self.agents = [_Rec(0, 5, 1, "left"), _Rec(1, 6, 2, "right")]
        self.killed: list[int] = []
        self.repositioned: list[int] = []
        self.stopped = False
        self.discards = 0

    def find_agent(self, unum: int, team: str) -> _Rec | None:
        side = team.lower()
        return next((r for r in self.agents if r.unum == unum and r.team_side == side), None)

    def kill_agent(self, rec: _Rec) -> None:
        self.killed.append(rec.agent_id)

    def reposition_agent(self, rec: _Rec) -> None:
        self.repositioned.append(rec.agent_id)

    def request_stop(self) -> None:
        self.stopped = True

    def discard_pre_restore_replies(self) -> None:
        self.discards += 1


@pytest.fixture
def setup() -> tuple[_Server, TrainerCommands, list[int]]:
    server = _Server()
    requests: list[int] = []
    return server, TrainerCommands(server, lambda: requests.append(1)), requests


def test_agent_pos_translates_keeping_orientation(setup) -> None:
    server, tc, _ = setup
    tc.apply_frame(b"(agent (unum 1)(team Left)(pos 1.5 -1 0.4))")
    assert server.world.calls == [("place", 5, (1.5, -1.0, 0.4), None)]


def test_agent_move_sets_pure_yaw_and_subcommands_apply_in_fixed_order(setup) -> None:
    server, tc, _ = setup
    tc.apply_frame("(agent (team Right) (move -1 1 0.4 90) (unum 2) (pos 3 3 0.4) (temperature 55) (battery 80))")
    assert server.world.calls == [("place", 6, (3.0, 3.0, 0.4), None), ("place", 6, (-1.0, 1.0, 0.4), 90.0)]
    assert tc.battery[1] == 55.0  # the 0.7.x bug: temperature overwrites the battery, after battery


def test_agent_without_team_or_unum_is_ignored_and_logged_once(setup, caplog) -> None:
    server, tc, _ = setup
    with caplog.at_level(logging.WARNING):
        assert tc.apply_frame("(agent (unum 1) (pos 0 0 0.4))(agent (unum 1) (pos 0 0 0.4))") == 0
    assert server.world.calls == []
    assert len([r for r in caplog.records if "unum and team" in r.getMessage()]) == 1


def test_ball_pos_and_vel_are_optional_and_independent(setup) -> None:
    server, tc, _ = setup
    tc.apply_frame("(ball (pos 2 0 0.042))(ball (vel 0 0 0))(ball (pos 0 -9 0) (vel 1 0 0))")
    assert server.world.calls == [("ball", (2.0, 0.0, 0.042), None), ("ball", None, (0.0, 0.0, 0.0)),
                                  ("ball", (0.0, -9.0, 0.0), (1.0, 0.0, 0.0))]


def test_play_mode_needs_the_exact_name(setup) -> None:
    server, tc, _ = setup
    tc.apply_frame("(playMode playon)")
    assert server.game.play_mode == "BeforeKickOff"
    tc.apply_frame("(playMode PlayOn) (ball (pos 0 -9 0) (vel 0 0 0))")  # UT's frame: several commands
    assert server.game.play_mode == "PlayOn"
    assert server.world.calls == [("ball", (0.0, -9.0, 0.0), (0.0, 0.0, 0.0))]


def test_kick_off_time_score(setup) -> None:
    server, tc, _ = setup
    tc.apply_frame("(kickOff Left)(time 100)(score (left 2)(right 1))")
    g = server.game
    assert (g.play_mode, g.game_time_s, g.score_left, g.score_right) == ("KickOff_Left", 100.0, 2, 1)
    tc.apply_frame("(time -1)(score (left 3))")
    assert (g.game_time_s, g.score_left) == (100.0, 2)


def test_drop_ball_moves_nearby_players_away_and_plays_on(setup) -> None:
    server, tc, _ = setup
    server.agents = server.agents[:1]
    tc.apply_frame("(dropBall)")
    assert server.game.play_mode == "PlayOn"
    assert server.world.calls[0] == ("ball", (1.0, 0.5, 0.042), None)
    place = server.world.calls[1]
    assert place[0] == "place" and place[1] == 5 and place[3] is None
    assert np.hypot(place[2][0] - 1.0, place[2][1] - 0.5) > 2.0  # observed: (-1, 1) -> (-1.5, 1)


def test_select_kill_repos(setup) -> None:
    server, tc, _ = setup
    tc.apply_frame("(select (unum 2) (team Right))(repos)")
    assert server.repositioned == [1]
    tc.apply_frame("(kill)")
    assert server.killed == [1]
    tc.apply_frame("(select (unum -1))(kill)")
    assert server.killed == [1]
    tc.apply_frame("(kill (unum 1) (team Left))(repos (unum 1) (team Left))")
    assert server.killed == [1, 0] and server.repositioned == [1, 0]


def test_reqfullstate_killsim_getack(setup) -> None:
    server, tc, requests = setup
    tc.apply_frame("(getAck)(reqfullstate)")
    assert requests == [1] and not server.stopped
    tc.apply_frame("(killsim)")
    assert server.stopped


@pytest.mark.parametrize("frame", [b"(playMode PlayOn", b"(((", b"garbage", b"\xff\xfe", b"", b"(ball (pos a b c))",
                                   b"(agent (unum x) (team Left) (pos 0 0 0))", b"(ball (pos 1 2))", b"(unknownCmd 1)"])
def test_malformed_or_unknown_input_is_ignored_without_raising(setup, frame: bytes) -> None:
    server, tc, _ = setup
    assert tc.apply_frame(frame) == 0
    assert server.world.calls == [] and server.game.play_mode == "BeforeKickOff"


def test_tfswalk_state_extension_saves_and_restores_by_name(setup) -> None:
    server, tc, _ = setup
    tc.apply_frame("(tfswalkSaveState start)")
    assert tc.saved_state_names == ("start",)
    tc.apply_frame("(tfswalkRestoreState nope)(tfswalkRestoreState start)")
    assert server.world.calls == [("restore", b"state")]
    assert server.discards == 1  # the agents' replies to the old state are dropped


def test_tfswalk_restore_gives_a_bit_identical_world() -> None:
    from server_stub.physics.world import NaoWorld

    server = _Server()
    world = NaoWorld()
    rid = world.add_robot(0, (0.0, 0.0, 0.4), yaw_deg=-90.0)
    server.world = world
    tc = TrainerCommands(server, lambda: None)
    world.set_joint_velocity(rid, "rlj3", 1.0)
    world.step_cycle()
    tc.apply_frame("(tfswalkSaveState t0)")
    for _ in range(5):
        world.step_cycle()
    after_first = {k: v.copy() for k, v in world.body_poses(rid).items()}
    world.set_joint_velocity(rid, "rlj3", -1.0)
    world.step_cycle()
    tc.apply_frame("(tfswalkRestoreState t0)")
    for _ in range(5):
        world.step_cycle()
    again = world.body_poses(rid)
    assert all(np.array_equal(after_first[k], again[k]) for k in after_first)


def test_a_malformed_agent_part_is_ignored_after_the_valid_parts_before_it_applied(setup) -> None:
    server, tc, _ = setup
    assert tc.apply_frame("(agent (unum 1)(team Left)(pos 1 2 0.4)(move a b c d))") == 0
    assert server.world.calls == [("place", 5, (1.0, 2.0, 0.4), None)]


def test_a_bad_select_clears_the_selection(setup) -> None:
    server, tc, _ = setup
    tc.apply_frame("(select (unum 2)(team Right))")
    assert tc.selected_agent_id == 1
    tc.apply_frame("(select (unum 2))")
    assert tc.selected_agent_id is None
