"""The server's sockets: the agent port's listener, the monitor port's listener and every agent socket, in one selector.

:meth:`ServerSockets.poll` answers which of them are readable: an agent id, :data:`AGENT_LISTENER`
(new agents waiting) or :data:`MONITOR_LISTENER` (new monitors waiting). No spinning: the sync
loop waits in ``select`` with a timeout.
"""

from __future__ import annotations

import select
import selectors
import socket
import threading
import time
from typing import Any

from server_stub.network.agent_port import AgentListener

__all__ = ["AGENT_LISTENER", "MONITOR_LISTENER", "ServerSockets"]

#: selector key of the agent port's listening socket
AGENT_LISTENER = None
#: selector key of the monitor port's listening socket
MONITOR_LISTENER = "monitor"


class ServerSockets:
    """One selector over the agent listener, the monitor listener and the agents' sockets (keys: agent ids)."""

    def __init__(self, listener: AgentListener, monitor_listener: socket.socket | None) -> None:
        self.listener = listener
        self._selector: selectors.BaseSelector | None = selectors.DefaultSelector()
        self._selector.register(listener.sock, selectors.EVENT_READ, AGENT_LISTENER)
        #: the monitor's listening socket is in the selector (else the monitor port polls at every poll)
        self.monitor_watched = monitor_listener is not None
        self._agent_socks: dict[int, socket.socket] = {}
        if monitor_listener is not None:
            self._selector.register(monitor_listener, selectors.EVENT_READ, MONITOR_LISTENER)

    @property
    def port(self) -> int:
        """The bound agent port."""
        return self.listener.port

    def poll(self, timeout_s: float) -> set[Any]:
        """Keys (agent id, :data:`AGENT_LISTENER`, :data:`MONITOR_LISTENER`) readable within ``timeout_s``."""
        if self._selector is None:
            return set()
        return {key.data for key, _ in self._selector.select(max(0.0, timeout_s))}

    def wait_readable(self, timeout_s: float) -> None:
        """Block until something is readable or ``timeout_s`` passed."""
        if self._selector is not None:
            self._selector.select(max(0.0, timeout_s))

    def monitor_may_have_news(self, ready: set[Any]) -> bool:
        """The monitor port should accept now: its listener is readable, or it is not watched."""
        return MONITOR_LISTENER in ready or not self.monitor_watched

    def accept_all(self) -> list[tuple[socket.socket, str]]:
        """Every agent connection waiting on the agent port."""
        return self.listener.accept_all()

    def wait_for_agents(self, timeout_s: float, stop: threading.Event, slice_s: float = 0.1) -> bool:
        """Block until some agent socket (not the listeners) is readable, ``timeout_s`` passed or
        ``stop`` is set (looked at every ``slice_s``); True if an agent socket is readable."""
        socks = list(self._agent_socks.values())
        if not socks:
            return False
        deadline = time.monotonic() + timeout_s
        while not stop.is_set():
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            readable, _, _ = select.select(socks, [], [], min(left, slice_s))
            if readable:
                return True
        return False

    def watch_agent(self, sock: socket.socket, agent_id: int) -> None:
        if self._selector is not None:
            self._selector.register(sock, selectors.EVENT_READ, agent_id)
            self._agent_socks[agent_id] = sock

    def forget_agent(self, sock: socket.socket) -> None:
        for aid, known in list(self._agent_socks.items()):
            if known is sock:
                del self._agent_socks[aid]
        if self._selector is not None:
            try:
                self._selector.unregister(sock)
            except (KeyError, ValueError):
                pass

    def close(self) -> None:
        """Close the selector and the agent listener (idempotent; the agents' sockets are their connections')."""
        if self._selector is not None:
            self._selector.close()
            self._selector = None
        self.listener.close()
