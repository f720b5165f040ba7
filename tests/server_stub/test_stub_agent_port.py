"""The stub's agent port, over real loopback sockets, with a kinematic fake world (protocol behaviour only)."""

from __future__ import annotations

import copy
import re
import struct
from pathlib import Path

import pytest
from stub_client import NUMBER, Client, Harness, fake_stub, hj, now_of, top_names

from agent.protocol import sexp
from agent.protocol.effectors import parse_effector_frame as parse_agent_frame

FIXTURES = Path(__file__).parents[1] / "fixtures"


def captured(name: str = "agent_perceptors.txt") -> list[str]:
    return [line for line in (FIXTURES / name).read_text().splitlines() if line.startswith("(")]


class FakeVision:
    def __init__(self) -> None:
        self.calls = 0

    def see(self, server: object, rec: object) -> str:
        self.calls += 1
        return "(See (B (pol 1.00 2.00 3.00)))"


def _strip_see(names: list[str]) -> list[str]:
    return [n for n in names if n != "See"]


# --- frame parsing --------------------------------------------------------------------------
def test_parse_agent_frame_fast_path_gives_commands_in_order() -> None:
    cmds, problem = parse_agent_frame(b"(he1 0.5)(lle3 -1e-2)(syn)")
    assert problem is None
    assert cmds == [("he1", ["0.5"]), ("lle3", ["-1e-2"]), ("syn", [])]


def test_parse_agent_frame_unbalanced_open_paren_ignores_whole_frame() -> None:
    cmds, problem = parse_agent_frame(b"(he1 0.5)(he2 1")
    assert cmds == [] and problem is not None


def test_parse_agent_frame_extra_close_paren_applies_part_before_it() -> None:
    cmds, problem = parse_agent_frame(b"(he1 0.5))(he2 1)")
    assert cmds == [("he1", ["0.5"])] and problem is not None


def test_parse_agent_frame_binary_junk_is_ignored() -> None:
    cmds, problem = parse_agent_frame(b"\xff\x00(syn)")
    assert cmds == [] and problem is not None


def test_parse_agent_frame_nested_init() -> None:
    cmds, _ = parse_agent_frame(b"(init (unum 7)(teamname Foo))")
    assert cmds == [("init", [["unum", "7"], ["teamname", "Foo"]])]


# --- handshake and format -------------------------------------------------------------------
def test_nothing_is_sent_before_the_scene_command_and_a_silent_connection_stalls_sync_mode() -> None:
    # rcssserver3d 0.7.3 measured: a connection that never sends its scene gets nothing, counts as
    # synced for its first 4 cycles only, and then holds the whole simulation until it disconnects
    with fake_stub() as stub:
        h = Harness(stub.agent_port)
        h.join()
        h.tick()  # the joined agent's reply is in before the silent one connects
        silent = Client(stub.agent_port)
        agent = h.clients[0]
        got = 0
        while True:  # answer every perception until none comes
            try:
                agent.conn.recv_frame(1.5)
            except TimeoutError:
                break
            agent.send("(syn)")
            got += 1
            assert got < 20, "the silent connection did not hold the simulation"
        assert got in (5, 6)  # rcssserver3d 0.7.3: 5 (the one already on its way may come too)
        assert not silent.has_data()
        silent.close()
        agent.conn.recv_frame(5.0)  # going on once it left
        h.close()


def test_first_perception_has_captured_structure_and_number_format() -> None:
    real = captured()
    with fake_stub() as stub:
        h = Harness(stub.agent_port)
        first = h.join()[1][0]
        h.close()
    assert top_names(first) == top_names(real[0])
    floats_only = re.sub(r"\((sl|sr|unum|id) \d+\)", "", first)  # the integer fields
    nums = re.findall(r"(?<=[ (])-?[0-9][0-9.e+-]*(?=[ )])", floats_only)
    assert nums and all(NUMBER.fullmatch(n) for n in nums)
    # no space between top-level predicates, one space between sub-lists
    assert ")(GS (sl 0) (sr 0) (t 0.00) (pm BeforeKickOff))(GYR (n torso) (rt " in first
    assert "  " not in first and "( " not in first and " )" not in first


def _shapes(text: str) -> list[object]:
    def shape(e: object) -> object:
        if isinstance(e, list):
            return [shape(x) for x in e]
        return "num" if NUMBER.fullmatch(str(e)) else e

    return [shape(e) for e in sexp.parse(text) if e[0] not in ("See", "time")]


def test_perception_sub_list_structure_matches_captured_frames() -> None:
    real = captured()[5]  # standing, both FRP, no See, no unum
    with fake_stub() as stub:
        h = Harness(stub.agent_port)
        h.join()
        frames = [h.tick()[0] for _ in range(6)]
        h.close()
    mine = next(f for f in frames if "See" not in f and "unum" not in f and "FRP" in f)
    assert _shapes(mine) == _shapes(real)


def test_hetero_type_4_perceptor_order_matches_capture() -> None:
    real = captured("agent_perceptors_hetero4.txt")
    with fake_stub() as stub:
        h = Harness(stub.agent_port)
        h.join(robot_type=4)
        frames = [h.tick()[0] for _ in range(6)]
        h.close()
    mine = next(f for f in frames if "See" not in f and "unum" not in f and "FRP" in f)
    ref = next(r for r in real if "See" not in r)
    assert top_names(mine) == top_names(ref)
    assert _shapes(mine) == _shapes(ref)


def test_see_every_third_perception_starting_with_the_first_after_hj2() -> None:
    with fake_stub(vision=FakeVision()) as stub:
        h = Harness(stub.agent_port)
        frames = h.join(team=None)[1] + [h.tick()[0] for _ in range(8)]
        h.close()
    assert ["(See " in f for f in frames] == [i % 3 == 0 for i in range(9)]
    names = top_names(frames[0])
    assert names[names.index("See") - 1] == "HJ:hj2"


def test_init_in_the_same_frame_as_scene_is_dropped() -> None:
    with fake_stub() as stub:
        c = Client(stub.agent_port)
        c.send("(scene rsg/agent/nao/nao.rsg)(init (unum 3)(teamname Probe))(syn)")
        frames = [c.step() for _ in range(8)]
        c.close()
        assert all("unum" not in f for f in frames)
        assert all(r.unum is None for r in stub.server.agents)


def test_init_assigns_unum_and_team_and_gs_reports_them_once() -> None:
    with fake_stub() as stub:
        h = Harness(stub.agent_port)
        frames = h.join(unum=0)[1] + [h.tick()[0] for _ in range(5)]
        h.close()
    with_unum = [f for f in frames if "(unum" in f]
    assert len(with_unum) == 1
    assert "(GS (unum 1) (team left) (sl 0) (sr 0) (t 0.00) (pm BeforeKickOff))" in with_unum[0]
    # init answered perception 1: it shows in perception 3 (one step of pipeline delay)
    assert frames.index(with_unum[0]) == 2


def test_init_places_left_robot_at_init_position_facing_plus_x() -> None:
    with fake_stub() as stub:
        h = Harness(stub.agent_port)
        h.join()
        h.tick()
        h.tick()
        h.close()
        world = stub.server.world
    assert ("add_robot", 0, (0.0, -1.0, 1.5), 0.0) in world.calls
    places = [call for call in world.calls if call[0] == "place_robot"]
    assert places[0][2] == pytest.approx((-14.2, 9.2, 0.4)) and places[0][3] == -90.0


def test_two_agents_two_teams_and_a_third_team_fails() -> None:
    with fake_stub() as stub:
        h = Harness(stub.agent_port)
        a, _ = h.join(team="Alpha", unum=5)
        b, _ = h.join(team="Beta")
        c, _ = h.join(team="Gamma")
        for _ in range(3):
            h.tick()
        recs = {r.team_name: copy.copy(r) for r in stub.server.agents}
        world_calls = list(stub.server.world.calls)
        h.close()
    fa, fb, fc = a.history, b.history, c.history
    assert any("(unum 5) (team left)" in f for f in fa)
    assert any("(unum 1) (team right)" in f for f in fb)
    assert all("(unum" not in f for f in fc)
    assert recs["Alpha"].team_side == "left" and recs["Beta"].team_side == "right"
    assert "Gamma" not in recs
    places = [call[2] for call in world_calls if call[0] == "place_robot"]
    assert pytest.approx((14.2, 9.2, 0.4)) in places  # right team mirrored
    assert (0.0, 0.0, 10.0) in places  # failed init


def test_duplicate_unum_fails() -> None:
    with fake_stub() as stub:
        h = Harness(stub.agent_port)
        a, _ = h.join(unum=4)
        b, _ = h.join(unum=4)
        for _ in range(3):
            h.tick()
        h.close()
    assert sum("(unum 4) (team left)" in f for f in a.history) == 1
    assert all("(unum" not in f for f in b.history)


def test_second_scene_command_is_ignored() -> None:
    with fake_stub() as stub:
        h = Harness(stub.agent_port)
        c, _ = h.join(team=None)
        h.tick({c: "(scene rsg/agent/nao/nao_hetero.rsg 4)"})
        frames = [h.tick()[0] for _ in range(4)]
        robots = stub.server.world.robot_ids
        h.close()
    assert len(robots) == 1
    assert all("rlj7" not in f for f in frames)


# --- effectors ------------------------------------------------------------------------------
def test_sync_mode_steps_exactly_one_cycle_per_perception() -> None:
    with fake_stub() as stub:
        h = Harness(stub.agent_port)
        frames = h.join()[1] + [h.tick()[0] for _ in range(30)]
        h.close()
    times = [now_of(f) for f in frames]
    assert [round(b - a, 6) for a, b in zip(times, times[1:], strict=False)] == [0.02] * 30


def test_reply_to_perception_t_first_shows_at_t_plus_0_04() -> None:
    with fake_stub() as stub:
        h = Harness(stub.agent_port)
        c, _ = h.join()
        for _ in range(4):
            h.tick()
        p_t = h.tick({c: "(he1 1.0)"})[0]  # the reply to the perception stamped T
        after = [h.tick()[0] for _ in range(3)]
        h.close()
    t = now_of(p_t)
    moved = [f for f in after if hj(f, "hj1") > 0.5]
    assert round(now_of(moved[0]) - t, 6) == 0.04
    assert hj(after[0], "hj1") == hj(p_t, "hj1")


def test_beam_works_in_before_kick_off_and_not_in_play_on() -> None:
    with fake_stub() as stub:
        h = Harness(stub.agent_port)
        c, _ = h.join()
        h.tick({c: "(beam -3 1 30)"})
        h.tick()
        h.tick()
        stub.server.call_soon(lambda: stub.server.game.set_play_mode("PlayOn"))
        for _ in range(3):
            h.tick()
        h.tick({c: "(beam -5 2 0)"})
        for _ in range(3):
            h.tick()
        calls = [x for x in stub.server.world.calls if x[0] == "place_robot"]
        h.close()
    assert calls[1][2] == pytest.approx((-3.0, 1.0, 0.4)) and calls[1][3] == pytest.approx(30 - 90)
    assert len(calls) == 2


def test_right_team_beam_is_in_its_own_frame() -> None:
    with fake_stub() as stub:
        h = Harness(stub.agent_port)
        h.join(team="L")
        b, _ = h.join(team="R")
        h.tick()
        h.tick({b: "(beam -3 1 30)"})
        for _ in range(3):
            h.tick()
        calls = [x for x in stub.server.world.calls if x[0] == "place_robot"]
        h.close()
    assert calls[-1][2] == pytest.approx((3.0, -1.0, 0.4)) and calls[-1][3] == pytest.approx(120.0)


def test_say_is_heard_by_self_and_by_the_other_team_with_direction() -> None:
    with fake_stub() as stub:
        h = Harness(stub.agent_port)
        a, _ = h.join(team="L")
        h.join(team="R")
        for _ in range(3):
            h.tick()
        h.tick({a: "(say hello)"})
        frames = [h.tick() for _ in range(3)]
        h.close()
    heard_a = [f[0] for f in frames if "(hear" in f[0]]
    heard_b = [f[1] for f in frames if "(hear" in f[1]]
    assert len(heard_a) == 1 and re.search(r"\)\(hear L \d+\.\d\d self hello\)\(GYR ", heard_a[0])
    # b (right team, at (14.2, 9.2)) hears a (at (-14.2, 9.2)); in b's flipped frame a is towards +x: 0 deg
    assert len(heard_b) == 1 and re.search(r"\(hear L \d+\.\d\d -?0\.00 hello\)", heard_b[0])


def test_lle3_speed_integrates_into_llj3_degrees() -> None:
    with fake_stub() as stub:
        h = Harness(stub.agent_port)
        c, _ = h.join()
        start = h.tick({c: "(lle3 0.5)"})[0]
        frames = [h.tick()[0] for _ in range(51)]
        h.close()
    # first effect two perceptions later; the velocity persists: 50 cycles = 1 s of 0.5 rad/s = 28.65 deg
    # (-0.5 would run into llj3's -25 deg stop within 1 s)
    assert hj(frames[-1], "llj3") - hj(start, "llj3") == pytest.approx(28.65, abs=0.01)


# --- robustness -----------------------------------------------------------------------------
def test_bad_input_from_one_client_does_not_stop_another() -> None:
    with fake_stub() as stub:
        h = Harness(stub.agent_port)
        good, _ = h.join()
        bad, _ = h.join()
        cut, _ = h.join(team="Cut")
        big = Client(stub.agent_port)
        for c in h.clients:
            c.recv()
        bad.send("(he1 0.5")  # unbalanced: the whole frame is ignored
        bad.send("(he2 0.3))(he1 junk)")  # extra ')': the part before it is applied
        bad.send("(rle7 1)(xyz 3)(lae9 2)(pass)")  # a type-4 joint on type 0, unknown effectors
        bad.send("(he1 nan)(beam 1 inf 0)(say a b)(init)")  # bad arguments
        bad.send(b"\xff\xfe binary junk")
        for c in h.clients:
            c.send("(syn)")
        big.send_raw(struct.pack(">I", 0xFFFFFFF0) + b"x")  # oversize prefix: disconnected
        cut.send_raw(struct.pack(">I", 100) + b"(he1 ")  # then disconnects mid-frame
        cut.close()
        h.leave(cut)
        times = [now_of(h.tick()[0]) for _ in range(10)]
        assert big.sock.recv(10) == b""  # the server closed it
        agents = [copy.copy(r) for r in stub.server.agents]
        robots = stub.server.world.robot_ids
        angles = stub.server.world.joint_angles_deg(agents[1].robot_id)
        h.close()
        big.close()
    assert [round(b - a, 6) for a, b in zip(times, times[1:], strict=False)] == [0.02] * 9
    assert len(robots) == 2  # good + bad; cut's robot removed
    assert "Cut" not in {r.team_name for r in agents}
    assert len(agents) == 2  # good, bad (a silent connection would hold the loop: see the handshake tests)
    assert angles["hj2"] > 1.0 and angles["hj1"] == 0.0


def test_a_disconnect_removes_the_robot_and_frees_unum() -> None:
    with fake_stub() as stub:
        h = Harness(stub.agent_port)
        a, _ = h.join(unum=2)
        h.join(unum=3)
        h.tick()
        a.close()
        h.leave(a)
        for _ in range(3):
            h.tick()
        robots = stub.server.world.robot_ids
        recs = [copy.copy(r) for r in stub.server.agents]
        h.close()
    assert len(robots) == 1 and [r.unum for r in recs] == [3]


def test_killed_agent_keeps_getting_the_same_stale_frame() -> None:
    with fake_stub() as stub:
        h = Harness(stub.agent_port)
        a, _ = h.join()
        h.join(team="Other")
        h.tick()
        stub.server.call_soon(lambda: stub.server.kill_agent(stub.server.agents[0]))
        frames = [h.tick({a: "(he1 1)"})[0] for _ in range(6)]
        robots = stub.server.world.robot_ids
        h.close()
    assert len(robots) == 1
    assert frames[-1] == frames[-2] == frames[-3]
