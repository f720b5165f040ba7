"""Monitor port of the stub over real loopback sockets: full/partial states, several monitors, trainer input."""

from __future__ import annotations

import socket
import struct
import threading
import time
from collections.abc import Iterator

import numpy as np
import pytest

from agent.protocol.framing import FramedConnection
from agent.protocol.scene_graph.writer import body_part_names
from agent.protocol.sexp import parse
from server_stub.network.monitor_port import MonitorPort
from server_stub.rules.game_state import StubGameState


class _Rec:
    def __init__(self) -> None:
        self.agent_id, self.robot_id, self.robot_type, self.unum = 0, 3, 0, 1
        self.team_side, self.team_name, self.killed, self.connected_order = "left", "Probe", False, 0


class _World:
    def __init__(self) -> None:
        self.ball_pos_m = np.array([0.0, 0.0, 0.042])
        self.poses = {n: np.eye(4) for n in body_part_names(0)}

    def body_part_names(self, rid: int) -> tuple[str, ...]:
        return tuple(self.poses)

    def body_pose_array(self, rid: int) -> np.ndarray:
        return np.array(list(self.poses.values()))

    def ball_pose(self) -> np.ndarray:
        pose = np.eye(4)
        pose[:3, 3] = self.ball_pos_m
        return pose

    def set_ball(self, pos_m=None, vel_m_s=None) -> None:
        if pos_m is not None:
            self.ball_pos_m = np.array(pos_m, dtype=float)


class _Server:
    def __init__(self) -> None:
        self.world = _World()
        self.game = StubGameState()
        self.agents = [_Rec()]
        self.structure_version = 0


@pytest.fixture
def port():
    server = _Server()
    mp = MonitorPort(server, "127.0.0.1", 0)
    yield server, mp
    mp.close()


def _polls(timeout_s: float = 5.0) -> Iterator[None]:
    """Yield until ``timeout_s`` has passed (the caller breaks out once its condition holds)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        yield
        time.sleep(0.0005)


def _connect(mp: MonitorPort) -> FramedConnection:
    conn = FramedConnection(socket.create_connection(("127.0.0.1", mp.port), timeout=5))
    for _ in _polls():
        if mp.poll_accept():
            break
    return conn


def _header(frame: bytes) -> str:
    exprs = parse(frame)
    assert len(exprs) == 3
    return " ".join(exprs[1])


def test_new_monitor_gets_a_full_state_then_partial_updates(port) -> None:
    server, mp = port
    conn = _connect(mp)
    try:
        full = conn.recv_frame(5)
        assert _header(full) == "RSG 0 1"
        assert len(parse(full)[2]) == 37
        mp.send_updates()
        delta = conn.recv_frame(5)
        assert _header(delta) == "RDS 0 1"
        assert parse(delta)[0] == [["time", "0"]]
    finally:
        conn.close()


def test_structure_change_and_reqfullstate_send_full_states_to_every_monitor(port) -> None:
    server, mp = port
    a, b = _connect(mp), _connect(mp)
    try:
        a.recv_frame(5)
        b.recv_frame(5)
        server.structure_version += 1
        server.agents[0].unum = 7
        mp.send_updates()
        for conn in (a, b):
            frame = conn.recv_frame(5)
            assert _header(frame) == "RSG 0 1" and b"matNum7" in frame
        a.send(b"(reqfullstate)")
        for _ in _polls():
            if mp.read_trainer_commands():
                break
        mp.send_updates()
        assert [_header(c.recv_frame(5)) for c in (a, b)] == ["RSG 0 1", "RSG 0 1"]
        mp.send_updates()
        assert [_header(c.recv_frame(5)) for c in (a, b)] == ["RDS 0 1", "RDS 0 1"]
    finally:
        a.close()
        b.close()


def test_trainer_commands_arrive_and_malformed_frames_are_ignored(port) -> None:
    server, mp = port
    conn = _connect(mp)
    try:
        conn.recv_frame(5)
        conn.send(b"(playMode PlayOn")
        conn.send(b"(ball (pos 1 2 0.042))(playMode PlayOn)")
        done = 0
        for _ in _polls():
            done += mp.read_trainer_commands()
            if done == 2:
                break
        assert server.game.play_mode == "PlayOn"
        assert server.world.ball_pos_m.tolist() == [1.0, 2.0, 0.042]
        mp.send_updates()
        assert ["play_mode", "3"] in parse(conn.recv_frame(5))[0]
    finally:
        conn.close()


def test_oversize_length_prefix_closes_only_that_monitor(port) -> None:
    server, mp = port
    bad, good = _connect(mp), _connect(mp)
    try:
        bad.recv_frame(5)
        good.recv_frame(5)
        bad.socket.sendall(struct.pack(">I", 0xFFFFFFF0) + b"(")
        for _ in _polls():
            mp.read_trainer_commands()
            if mp.monitor_count == 1:
                break
        assert mp.monitor_count == 1
        mp.send_updates()
        assert _header(good.recv_frame(5)) == "RDS 0 1"
    finally:
        bad.close()
        good.close()


def test_a_monitor_that_disconnects_is_dropped(port) -> None:
    server, mp = port
    conn = _connect(mp)
    conn.recv_frame(5)
    conn.close()
    for _ in _polls():
        mp.read_trainer_commands()
        if mp.monitor_count == 0:
            break
    assert mp.monitor_count == 0
    mp.send_updates()  # nothing to send, no error


def test_a_monitor_that_stops_reading_is_dropped_after_the_send_timeout_and_the_others_keep_their_stream() -> None:
    server = _Server()
    mp = MonitorPort(server, "127.0.0.1", 0, send_timeout_s=0.3)
    stalled = socket.create_connection(("127.0.0.1", mp.port), timeout=5)
    stalled.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # fills quickly; never read
    live = None
    try:
        for _ in _polls():
            if mp.poll_accept():
                break
        live = _connect(mp)
        live.recv_frame(5)

        def stream() -> None:
            for _ in range(20_000):  # far more than the kernel buffers hold
                mp.send_updates()
                live.recv_available()
                if mp.monitor_count == 1:
                    break

        sender = threading.Thread(target=stream, daemon=True)
        t0 = time.monotonic()
        sender.start()
        sender.join(10.0)
        assert not sender.is_alive(), "the server blocked on a monitor that does not read"
        assert mp.monitor_count == 1  # the stalled one is gone ...
        assert time.monotonic() - t0 < 5.0  # ... after about the timeout
        server.world.ball_pos_m = np.array([1.0, 2.0, 0.042])
        mp.send_updates()
        frame = live.recv_frame(5)
        while b"RDS" not in frame or b"SLT" not in frame:
            frame = live.recv_frame(5)
        assert _header(frame) == "RDS 0 1"  # ... and the live one still gets its updates
    finally:
        stalled.close()
        if live is not None:
            live.close()
        mp.close()


def test_the_ball_node_carries_the_balls_rotation_as_the_real_server_sends_it(port) -> None:
    """The real stream's ball transform is a full SLT (``tests/fixtures/monitor_stream.txt``)."""
    server, mp = port
    turn = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # 90 deg about +y
    server.world.ball_pose = lambda: np.block([[turn, np.array([[1.0], [2.0], [0.042]])],
                                                [np.zeros((1, 3)), np.ones((1, 1))]])
    conn = _connect(mp)
    try:
        full = conn.recv_frame(5).decode()
        assert "(nd TRF (SLT 0 0 -1 0 0 1 0 0 1 0 0 0 1 2 0.042 1)(nd StaticMesh (setVisible 1) " \
               "(load models/soccerball.obj)" in full
    finally:
        conn.close()
