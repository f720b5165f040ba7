"""Test helpers for the stub server: a raw agent client and an in-process stub with the fake world."""

from __future__ import annotations

import re
import select
import socket
from collections.abc import Iterator
from contextlib import contextmanager

from stub_fake_world import FakeWorld

from agent.protocol import sexp
from agent.protocol.framing import FramedConnection
from server_stub.config import StubConfig
from server_stub.launcher import InProcessStub, find_free_port

TIMEOUT_S = 20.0
NUMBER = re.compile(r"-?\d+\.\d\d")


class Client:
    """A bare agent-port client speaking raw frames."""

    def __init__(self, port: int) -> None:
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=TIMEOUT_S)
        self.conn = FramedConnection(self.sock)
        self.history: list[str] = []  # every perception received, in order

    def send(self, text: str | bytes) -> None:
        self.conn.send(text)

    def send_raw(self, data: bytes) -> None:
        self.sock.sendall(data)

    def recv(self) -> str:
        frame = self.conn.recv_frame(TIMEOUT_S).decode("ascii")
        self.history.append(frame)
        return frame

    def recv_within(self, timeout_s: float) -> str:
        frame = self.conn.recv_frame(timeout_s).decode("ascii")
        self.history.append(frame)
        return frame

    def has_data(self) -> bool:
        """Something is waiting on the socket right now (no waiting)."""
        if self.conn.queued_frames():
            return True
        ready, _, _ = select.select([self.sock], [], [], 0)
        return bool(ready)

    def step(self, reply: str = "") -> str:
        """Receive one perception and answer it with ``reply`` + (syn)."""
        p = self.recv()
        self.send(reply + "(syn)")
        return p

    def close(self) -> None:
        self.conn.close()


def scene_cmd(robot_type: int | None) -> str:
    if robot_type is None:
        return "(scene rsg/agent/nao/nao.rsg)"
    return f"(scene rsg/agent/nao/nao_hetero.rsg {robot_type})"


class Harness:
    """Clients stepping in lockstep with a sync-mode stub, joined deterministically.

    As on rcssserver3d 0.7.3 (tests/fixtures/handshake/): a connection is accepted at the end of
    a cycle's read pass and its scene read in the next cycle, where the robot is built; the first
    perception is computed one cycle after that and sent in the cycle after it. An agent counts as
    synced in its first 4 perceptor cycles (counted from the accept), so it gets two perceptions
    without ``(syn)``, and every sync-mode cycle waits up to 1 s for data from some agent. A lone
    first client stays silent until its first perception (about 2 s; a ``(syn)`` sent every few ms
    would be quicker, but one still in flight when the perception goes out lets the server run a
    cycle ahead and leaves the client a perception behind, as on the real server); a later one stays
    silent while the clients already in the game keep answering, which paces the server. The reply
    to the first perception carries the init (+ syn).
    """

    def __init__(self, port: int) -> None:
        self.port = port
        self.clients: list[Client] = []

    def join(self, robot_type: int | None = None, team: str | None = "Probe",
             unum: int = 0) -> tuple[Client, list[str]]:
        """Connect a new agent; returns it and its first perception (the reply to it carries init)."""
        init = "" if team is None else f"(init (unum {unum})(teamname {team}))"
        if not self.clients:
            c = Client(self.port)
            c.send(scene_cmd(robot_type))
            frames = [c.recv()]  # after two silent cycles of up to 1 s each
            c.send(init + "(syn)")
        else:
            for o in self.clients:
                o.recv()
            # connected while the server waits for the others' replies: accepted in this cycle
            c = Client(self.port)
            c.send(scene_cmd(robot_type))
            for o in self.clients:
                o.send("(syn)")
            for _ in range(3):  # accept cycle, build cycle, the cycle that computes the first perception
                for o in self.clients:
                    o.recv()
                    o.send("(syn)")
            frames = [c.recv()]  # sent together with the others' next perception
            c.send(init + "(syn)")
            for o in self.clients:  # take the others' perception that went out with it
                o.recv()
                o.send("(syn)")
        self.clients.append(c)
        return c, frames

    def tick(self, replies: dict[Client, str] | None = None) -> list[str]:
        """Every client receives its newest perception, then every client answers (reply + syn).

        A client that finds two perceptions waiting is a perception behind (a reply of its that came
        a cycle late let the server go on without it, as rcssserver3d does): it takes the newer one,
        as tfswalk's agent and FC Portugal's do; both stay in its history."""
        replies = replies or {}
        frames = []
        for c in self.clients:
            frame = c.recv()
            while c.has_data():
                frame = c.recv()
            frames.append(frame)
        newest = max((now_of(f) for f in frames), default=0.0)
        for k, c in enumerate(self.clients):  # one whose newer perception was still on its way
            while now_of(frames[k]) < newest - 1e-9 and c.conn.socket.fileno() >= 0:
                try:
                    frames[k] = c.recv_within(0.5)
                except TimeoutError:
                    break  # a killed agent: its stale frame is all it gets
        for c in self.clients:
            c.send(replies.get(c, "") + "(syn)")
        return frames

    def leave(self, c: Client) -> None:
        self.clients.remove(c)

    def close(self) -> None:
        for c in self.clients:
            c.close()
        self.clients.clear()


def now_of(perception: str) -> float:
    return float(re.match(r"\(time \(now (-?[\d.]+)\)\)", perception).group(1))  # type: ignore[union-attr]


def hj(perception: str, name: str) -> float:
    return float(re.search(r"\(HJ \(n " + name + r"\) \(ax (-?[\d.]+)\)\)", perception).group(1))  # type: ignore


def top_names(perception: str) -> list[str]:
    """Top-level predicate names, HJ/FRP labelled with their ``n`` (e.g. 'HJ:hj1')."""
    out = []
    for e in sexp.parse(perception):
        assert isinstance(e, list)
        name = e[0]
        n = next((x[1] for x in e[1:] if isinstance(x, list) and x and x[0] == "n"), None)
        out.append(f"{name}:{n}" if name in ("HJ", "FRP") else name)
    return out


@contextmanager
def fake_stub(vision: object = None, **changes: object) -> Iterator[InProcessStub]:
    """An in-process stub on free ports with the fake world (``vision`` None: the real VisionSensor)."""
    cfg = StubConfig(agent_port=0, monitor_port=find_free_port(), seed=3).with_changes(**changes)
    kwargs = {} if vision is None else {"vision": vision}
    stub = InProcessStub(cfg, world=FakeWorld(), **kwargs)
    try:
        yield stub
    finally:
        stub.stop()


def printed_clock_after(host: str, agent_port: int, until_s: float) -> list[float]:
    """The ``time now`` of every perception an idle agent gets until the clock passes ``until_s``."""
    from agent.behaviours.base import Action
    from agent.loop import AgentConfig, AgentSession

    class Idle:
        uses_vision = False

        def act(self, world: object) -> Action:
            return Action(joint_speeds_rad_s={})

    agent = AgentSession(AgentConfig(host=host, port=agent_port, team="clock", unum=0, sync=True,
                                     perception_timeout_s=10.0), Idle())
    agent.connect()
    times: list[float] = []
    try:
        while not times or times[-1] < until_s:
            assert agent.step(timeout_s=10.0), "no perception"
            times.append(round(float(agent.world.sim_time_s), 2))
    finally:
        agent.close()
    return times
