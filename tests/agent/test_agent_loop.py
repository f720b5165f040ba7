"""The agent loop against a fake server on 127.0.0.1 replaying captured perceptions."""

from __future__ import annotations

import re
import socket
import threading
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from agent.behaviours.base import Action
from agent.behaviours.stand import StandBehaviour
from agent.behaviours.sweep import SweepBehaviour
from agent.loop import AgentConfig, AgentSession, run_agent
from agent.protocol.framing import ConnectionClosed, FramedConnection, encode_frame
from agent.protocol.sexp import parse
from agent.world_model import WorldModel

FRAMES = (Path(__file__).parents[1] / "fixtures" / "agent_perceptors.txt").read_text().splitlines()
_NOW_RE = re.compile(r"\(now [^)]+\)")


def replay_frame(i: int) -> str:
    """Captured frame ``i % 80`` with its time rewritten to 100 + 0.02 i."""
    return _NOW_RE.sub(f"(now {100.0 + 0.02 * i:.2f})", FRAMES[i % len(FRAMES)], count=1)


@dataclass
class FakeServer:
    """Accepts one agent; sends ``cycles`` perceptions, each after the reply to the previous one."""

    cycles: int
    sync: bool = True
    end: str = "close"  # "close" | "mid_frame"
    garbage_at: int | None = None
    double_at: int | None = None
    before_first: list[bytes] = field(default_factory=list)
    replies: list[bytes] = field(default_factory=list)
    error: BaseException | None = None

    def __post_init__(self) -> None:
        self._listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._listener.bind(("127.0.0.1", 0))
        self._listener.listen(1)
        self.port = self._listener.getsockname()[1]
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            sock, _ = self._listener.accept()
            with FramedConnection(sock) as conn:
                self.before_first.append(conn.recv_frame(timeout_s=10))
                if self.sync:  # wait for at least one (syn) resend before the first perception
                    self.before_first.append(conn.recv_frame(timeout_s=10))
                conn.send(replay_frame(0))
                while True:  # late (syn) resends may still arrive before init
                    reply = conn.recv_frame(timeout_s=10)
                    self.replies.append(reply)
                    if b"init" in reply:
                        break
                for i in range(1, self.cycles):
                    if i == self.garbage_at:
                        conn.send(b"(time (now 1.00)(((")
                    elif i == self.double_at:
                        conn.socket.sendall(encode_frame(replay_frame(i)) + encode_frame(replay_frame(i + 1)))
                    else:
                        conn.send(replay_frame(i))
                    self.replies.append(conn.recv_frame(timeout_s=10))
                if self.end == "mid_frame":
                    conn.socket.sendall(encode_frame(replay_frame(self.cycles))[:50])
        except BaseException as exc:  # reported by join()
            self.error = exc
        finally:
            self._listener.close()

    def join(self) -> None:
        self._thread.join(timeout=60)
        assert not self._thread.is_alive()
        if self.error is not None:
            raise self.error

    def config(self, **kw: object) -> AgentConfig:
        return AgentConfig(port=self.port, team="Probe", unum=1, sync=self.sync, connect_timeout_s=5.0, **kw)


def _effector_names(reply: bytes) -> list[str]:
    return [e[0] for e in parse(reply)]  # type: ignore[misc]


@pytest.mark.parametrize("sync", [True, False])
def test_handshake_order_and_one_frame_per_cycle(sync: bool) -> None:
    server = FakeServer(cycles=12, sync=sync)
    result = run_agent(server.config(beam=(-3.0, 1.0, 30.0)), StandBehaviour(0))
    server.join()
    assert result.exit_reason == "server closed connection" and result.clean
    assert server.before_first[0].startswith(b"(scene rsg/agent/nao/nao_hetero.rsg 0)")
    assert all(b"init" not in f for f in server.before_first)
    if sync:
        assert server.before_first[0].endswith(b"(syn)") and server.before_first[1] == b"(syn)"
    init_index = next(i for i, r in enumerate(server.replies) if b"init" in r)
    init_reply = server.replies[init_index]
    assert init_reply == (b"(init (unum 1)(teamname Probe))" + (b"(syn)" if sync else b""))
    cycle_replies = server.replies[init_index + 1 :]
    assert len(cycle_replies) == 11  # exactly one frame per perception
    assert _effector_names(cycle_replies[0])[0] == "beam"
    assert all("beam" not in _effector_names(r) for r in cycle_replies[1:])
    for reply in cycle_replies:
        names = _effector_names(reply)
        assert (names[-1] == "syn") == sync
        assert names.count("syn") == (1 if sync else 0)
        assert len([n for n in names if n.startswith(("he", "rae", "lae", "rle", "lle"))]) == 22
    assert result.cycles == 12
    assert result.think.samples == 11 and result.think.median_us > 0


def test_sweep_speeds_are_clamped() -> None:
    server = FakeServer(cycles=30)
    run_agent(server.config(), SweepBehaviour("hj1", amplitude_deg=3000.0, period_s=0.2))
    server.join()
    speeds = [float(e[1]) for r in server.replies if b"init" not in r for e in parse(r) if e[0] == "he1"]
    assert len(speeds) == 29
    assert max(abs(s) for s in speeds) == pytest.approx(6.1395)
    assert all(abs(s) <= 6.1395 for s in speeds)


def test_clean_result_when_server_closes_mid_frame() -> None:
    server = FakeServer(cycles=5, end="mid_frame")
    result = run_agent(server.config(), StandBehaviour(0))
    server.join()
    assert result.exit_reason == "server closed connection" and result.clean
    assert "middle of a frame" in result.detail
    assert result.cycles == 5


def test_unparsable_frame_is_skipped_and_still_answered_with_syn() -> None:
    server = FakeServer(cycles=10, garbage_at=4)
    result = run_agent(server.config(), StandBehaviour(0))
    server.join()
    assert result.parse_errors == 1 and result.cycles == 9
    assert b"(syn)" in server.replies


def test_stale_perception_is_dropped_in_sync_mode() -> None:
    server = FakeServer(cycles=10, double_at=5)
    seen: list[float] = []
    result = run_agent(server.config(), StandBehaviour(0), on_cycle=lambda w: seen.append(w.sim_time_s or 0.0))
    server.join()
    assert result.stale_dropped >= 1
    assert pytest.approx(100.0 + 0.02 * 6) in seen and pytest.approx(100.0 + 0.02 * 5) not in seen


def test_connect_failure_names_host_and_port() -> None:
    probe = socket.socket()
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()
    with pytest.raises(ConnectionError, match=f"127.0.0.1:{port}.*server running"):
        run_agent(AgentConfig(port=port, connect_timeout_s=0.2), StandBehaviour(0))


def test_stop_event_and_max_cycles() -> None:
    server = FakeServer(cycles=50)
    result = run_agent(server.config(), StandBehaviour(0), max_cycles=7)
    assert result.exit_reason == "max cycles reached" and result.cycles == 7
    server._thread.join(timeout=30)
    assert isinstance(server.error, ConnectionClosed)  # the agent closed its socket


class _Recorder:
    def __init__(self) -> None:
        self.times: list[float] = []

    def act(self, world: WorldModel) -> Action:
        self.times.append(world.sim_time_s or 0.0)
        return Action(joint_speeds_rad_s={"hj1": 0.1})


def test_session_can_be_driven_step_by_step() -> None:
    server = FakeServer(cycles=6)
    behaviour = _Recorder()
    session = AgentSession(server.config(), behaviour)
    session.connect()
    steps = 0
    try:
        while steps < 5:
            if session.step(timeout_s=5):
                steps += 1
    finally:
        server._thread.join(timeout=30)
        session.close()
    assert behaviour.times == pytest.approx([100.0 + 0.02 * i for i in range(1, 6)])


def test_3000_cycles_against_the_replay_server_without_parse_errors() -> None:
    server = FakeServer(cycles=3000)
    result = run_agent(server.config(), StandBehaviour(0))
    server.join()
    assert result.exit_reason == "server closed connection"
    assert result.parse_errors == 0 and result.cycles == 3000
    assert result.last_sim_time_s == pytest.approx(100.0 + 0.02 * 2999)
