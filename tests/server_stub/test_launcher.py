"""Starting and stopping stubs: subprocess launcher, port checks, the CLI's refusal of a taken port."""

from __future__ import annotations

import socket
import subprocess
import sys

import pytest

from agent.protocol.framing import FramedConnection
from server_stub.launcher import StubProcess, StubStartError, find_free_port, ports_free


def test_find_free_port_gives_a_bindable_port() -> None:
    port = find_free_port()
    assert 0 < port < 65536
    assert ports_free("127.0.0.1", port)


def test_ports_free_is_false_for_a_listening_port() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        assert not ports_free("127.0.0.1", s.getsockname()[1])


def test_stub_process_starts_serves_an_agent_and_stops_cleanly() -> None:
    with StubProcess.start(startup_timeout_s=60) as stub:
        assert stub.alive()
        assert stub.agent_port != stub.monitor_port
        with socket.create_connection(("127.0.0.1", stub.agent_port), timeout=20) as sock:
            conn = FramedConnection(sock)
            conn.send("(scene rsg/agent/nao/nao.rsg)(syn)")
            first = conn.recv_frame(20).decode()
        # accepted in a cycle, built in the next, first perception computed in the one after (as
        # rcssserver3d); the launcher's own check of the ports may have run cycles before
        assert first.startswith("(time (now ") and "(GS " in first
        assert float(first[len("(time (now "):].split(")")[0]) >= 0.06
        code = stub.stop()
    assert code == 0 and not stub.alive()


def test_cli_refuses_a_port_in_use_with_one_line() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        taken = s.getsockname()[1]
        proc = subprocess.run([sys.executable, "-m", "server_stub", "--agent-port", str(taken),
                               "--monitor-port", str(find_free_port())], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    lines = [line for line in proc.stderr.splitlines() if "tfswalk stub:" in line]
    assert len(lines) == 1 and "port in use" in lines[0] and str(taken) in lines[0]


def test_stub_process_with_taken_ports_raises() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        with pytest.raises(StubStartError, match="in use"):
            StubProcess.start(agent_port=s.getsockname()[1], monitor_port=find_free_port())
