"""MonitorClient against a fake monitor server (127.0.0.1 thread) replaying captured 0.7.3 frames."""

from __future__ import annotations

import queue
import select
import socket
import threading
from collections.abc import Iterator

import pytest
from captures import monitor_frames  # noqa: E402

from agent.protocol.framing import ConnectionClosed, FrameDecoder, encode_frame
from agent.protocol.trainer_commands import TrainerCommandError, heading_to_move_rot, move_rot_to_heading
from trainer.engines.monitor_client import MonitorClient, MonitorConnectError, WaitTimeout


def _frames() -> dict[int, str]:
    return monitor_frames()


FRAMES = _frames()


def _full_state_with_torso(x: float, y: float, z: float) -> str:
    """Captured full state 10 with the torso's SLT replaced by a pose at (x, y, z) facing +x."""
    text = FRAMES[10]
    ball = text.index("soccerball.obj")
    torso = text.index("(nd TRF (SLT", text.index("(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1)", ball) + 10)
    start = text.index("(SLT", torso)
    end = text.index(")", start)
    slt = f"(SLT 0 -1 0 0 1 0 0 0 0 0 1 0 {x} {y} {z} 1"  # right = -y, forward = +x, up = +z
    return text[:start] + slt + text[end:]


class FakeMonitor:
    """Accepts one client, sends the frames it is given, records every frame the client sends."""

    def __init__(self, initial: list[str]) -> None:
        self._listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._listener.bind(("127.0.0.1", 0))
        self._listener.listen(1)
        self.port = self._listener.getsockname()[1]
        self._initial = initial
        self._outbox: queue.Queue[str | None] = queue.Queue()
        self.received: queue.Queue[str] = queue.Queue()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            if select.select([self._listener], [], [], 0.05)[0]:
                break
        else:
            return
        conn, _ = self._listener.accept()
        try:
            with conn:
                self._serve(conn)
        except OSError:
            return  # the client went away (reset): the test is over

    def _serve(self, conn: socket.socket) -> None:
        decoder = FrameDecoder()
        for frame in self._initial:
            conn.sendall(encode_frame(frame))
        while not self._stop.is_set():
            try:
                item = self._outbox.get_nowait()
            except queue.Empty:
                item = ""
            if item is None:
                return  # close the connection
            if item:
                conn.sendall(encode_frame(item))
            ready, _, _ = select.select([conn], [], [], 0.01)
            if ready:
                data = conn.recv(65536)
                if not data:
                    return
                for payload in decoder.feed(data):
                    self.received.put(payload.decode("ascii"))

    def send(self, frame: str) -> None:
        self._outbox.put(frame)

    def close_connection(self) -> None:
        self._outbox.put(None)

    def next_command(self, timeout_s: float = 5.0) -> str:
        return self.received.get(timeout=timeout_s)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)
        self._listener.close()


@pytest.fixture
def fake() -> Iterator[FakeMonitor]:
    server = FakeMonitor([FRAMES[0], FRAMES[1], FRAMES[2]])
    yield server
    server.stop()


@pytest.fixture
def client(fake: FakeMonitor) -> Iterator[MonitorClient]:
    with MonitorClient("127.0.0.1", fake.port, timeout_s=5.0) as c:
        yield c


def test_frames_are_applied_and_snapshots_numbered(client: MonitorClient) -> None:
    snap = client.wait_until(lambda s: s.frame_index == 2, timeout_frames=3, timeout_s=5.0)
    assert client.latest is snap
    assert snap.play_mode == "BeforeKickOff"
    assert snap.ball_pos_m == pytest.approx((0.0, 0.0, 0.0402764))
    assert snap.agents == {}
    assert [s.frame_index for s in client.pop_snapshots()] == [0, 1, 2]
    assert client.pop_snapshots() == []


def test_agent_appears_after_full_state_and_wait_agent_pose_tracks_it(client: MonitorClient,
                                                                     fake: FakeMonitor) -> None:
    client.wait_until(lambda s: s.frame_index == 2, timeout_frames=3)
    fake.send(FRAMES[10])
    pose = client.wait_agent(1, "Left", timeout_frames=5)
    assert pose.robot_type == 0
    client.move_agent_facing(1, "Left", -21.0, -21.0, 0.4, 45.0)
    assert fake.next_command() == "(agent (unum 1)(team Left)(move -21 -21 0.4 -45))"
    fake.send(FRAMES[12])
    fake.send(_full_state_with_torso(-21.0, -21.0, 0.4))
    placed = client.wait_agent_pose(1, "Left", -21.0, -21.0, tol_m=0.01, heading_deg=0.0, timeout_frames=5)
    assert placed.pos_m == pytest.approx((-21.0, -21.0, 0.4))
    assert placed.yaw_deg == pytest.approx(0.0)


def test_trainer_commands_have_the_real_server_syntax(client: MonitorClient, fake: FakeMonitor) -> None:
    calls = [
        (lambda: client.move_agent(1, "Left", 1.5, -1, 0.4), "(agent (unum 1)(team Left)(pos 1.5 -1 0.4))"),
        (lambda: client.move_agent(1, "Left", -1, 1, 0.4, 90), "(agent (unum 1)(team Left)(move -1 1 0.4 90))"),
        (lambda: client.agent_pos(3, "right", 0, 0, 0.4), "(agent (unum 3)(team Right)(pos 0 0 0.4))"),
        (lambda: client.move_agent_facing(1, "Left", 0, 0, 0.4, 0.0), "(agent (unum 1)(team Left)(move 0 0 0.4 -90))"),
        (lambda: client.set_ball(pos=(1, 0, 0.042)), "(ball (pos 1 0 0.042))"),
        (lambda: client.set_ball((2, 0, 0.042), (1, 0, 0)), "(ball (pos 2 0 0.042)(vel 1 0 0))"),
        (lambda: client.set_ball(vel=(0, 0, 0)), "(ball (vel 0 0 0))"),
        (lambda: client.set_play_mode("PlayOn"), "(playMode PlayOn)"),
        (lambda: client.set_play_mode("Goal_Left"), "(playMode Goal_Left)"),
        (lambda: client.kick_off("Left"), "(kickOff Left)"),
        (lambda: client.drop_ball(), "(dropBall)"),
        (lambda: client.set_game_time(100), "(time 100)"),
        (lambda: client.set_score(2, 1), "(score (left 2)(right 1))"),
        (lambda: client.req_full_state(), "(reqfullstate)"),
        (lambda: client.repos(1, "Left"), "(repos (unum 1)(team Left))"),
        (lambda: client.select(1, "Left"), "(select (unum 1)(team Left))"),
        (lambda: client.select(-1), "(select (unum -1))"),
        (lambda: client.kill(1, "Left"), "(kill (unum 1)(team Left))"),
        (lambda: client.send_command("(getAck)"), "(getAck)"),
        (lambda: client.kill_sim(), "(killsim)"),
    ]
    for call, expected in calls:
        call()
        assert fake.next_command() == expected


def test_several_commands_go_out_in_one_frame(client: MonitorClient, fake: FakeMonitor) -> None:
    client.send_commands(["(playMode PlayOn)", "(ball (pos 14 9 0.042)(vel 0 0 0))"])
    assert fake.next_command() == "(playMode PlayOn)(ball (pos 14 9 0.042)(vel 0 0 0))"


def test_invalid_commands_are_refused_before_sending(client: MonitorClient, fake: FakeMonitor) -> None:
    client.wait_until(lambda s: s.frame_index == 0, timeout_frames=3)
    with pytest.raises(TrainerCommandError, match="unknown play mode"):
        client.set_play_mode("playon")
    with pytest.raises(TrainerCommandError):
        client.move_agent(1, "Blue", 0, 0, 0.4)
    with pytest.raises(TrainerCommandError):
        client.move_agent(12, "Left", 0, 0, 0.4)
    with pytest.raises(TrainerCommandError):
        client.set_ball(pos=(float("nan"), 0, 0))
    with pytest.raises(TrainerCommandError):
        client.send_command("(playMode PlayOn")
    client.drop_ball()
    assert fake.next_command() == "(dropBall)"  # nothing of the refused ones went out


def test_structure_mismatch_sends_reqfullstate_once(client: MonitorClient, fake: FakeMonitor) -> None:
    client.wait_until(lambda s: s.frame_index == 2, timeout_frames=3)
    broken = FRAMES[3].replace("(RDS 0 1)(", "(RDS 0 1)((nd)", 1)
    fake.send(broken)
    fake.send(broken)
    snap = client.wait_until(lambda s: s.frame_index == 4, timeout_frames=3)
    assert snap.stale
    assert fake.next_command() == "(reqfullstate)"
    assert client.full_state_requests == 1
    fake.send(FRAMES[0])
    assert not client.wait_full_state(timeout_frames=3).stale


def test_bad_frame_is_counted_and_triggers_a_full_state_request(client: MonitorClient, fake: FakeMonitor) -> None:
    client.wait_until(lambda s: s.frame_index == 2, timeout_frames=3)
    fake.send("((time 0))(RDS 0 1)((nd")
    client.wait_until(lambda s: s.frame_index == 3, timeout_frames=3)
    assert client.bad_frames == 1
    assert fake.next_command() == "(reqfullstate)"


def test_wait_until_gives_up_after_the_frame_budget(client: MonitorClient, fake: FakeMonitor) -> None:
    client.wait_until(lambda s: s.frame_index == 2, timeout_frames=3)
    for _ in range(4):
        fake.send(FRAMES[3])
    with pytest.raises(WaitTimeout) as info:
        client.wait_until(lambda s: s.play_mode == "PlayOn", timeout_frames=3)
    assert info.value.last is not None and info.value.last.frame_index == 5


def test_server_closing_raises_connection_closed_after_the_last_frames(client: MonitorClient,
                                                                      fake: FakeMonitor) -> None:
    client.wait_until(lambda s: s.frame_index == 2, timeout_frames=3)
    fake.send(FRAMES[3])
    fake.close_connection()
    client.wait_until(lambda s: s.frame_index == 3, timeout_frames=2)
    with pytest.raises(ConnectionClosed):
        client.wait_until(lambda s: False, timeout_frames=5)


def test_connect_to_a_closed_port_gives_a_clear_error() -> None:
    probe = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()
    with pytest.raises(MonitorConnectError, match=f"127.0.0.1:{port}"):
        MonitorClient("127.0.0.1", port, timeout_s=0.2)


def test_heading_and_move_rot_conventions() -> None:
    # move ROT 0 faces +y (heading 90); ROT -90 faces +x (heading 0); trainer_effects: ROT 90 -> yaw 180
    assert heading_to_move_rot(0.0) == -90.0
    assert heading_to_move_rot(90.0) == 0.0
    assert move_rot_to_heading(90.0) == 180.0
    assert heading_to_move_rot(-135.0) == 135.0
