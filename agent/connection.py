"""TCP client for the agent port (3100): connect with retries until a deadline."""

from __future__ import annotations

import logging
import socket
import time

from agent.protocol.framing import DEFAULT_MAX_FRAME_BYTES, FramedConnection

__all__ = ["connect_framed"]

_log = logging.getLogger(__name__)


def connect_framed(
    host: str,
    port: int,
    timeout_s: float = 10.0,
    *,
    max_frame_bytes: int = DEFAULT_MAX_FRAME_BYTES,
    retry_interval_s: float = 0.05,
    what: str = "agent port",
) -> FramedConnection:
    """Connect to ``host:port``, retrying refused/unreachable attempts until ``timeout_s`` has passed.

    Raises :class:`ConnectionError` naming ``host:port`` (and suggesting the server may not be
    running) when no attempt succeeded in time.
    """
    deadline = time.monotonic() + max(0.0, timeout_s)
    attempts = 0
    last_error: OSError | None = None
    while True:
        attempts += 1
        remaining = deadline - time.monotonic()
        try:
            sock = socket.create_connection((host, port), timeout=max(0.05, min(remaining, 5.0)))
        except OSError as exc:
            last_error = exc
            if time.monotonic() + retry_interval_s > deadline:
                break
            time.sleep(retry_interval_s)  # nothing to wait on: the server is not listening yet
            continue
        sock.settimeout(None)
        _log.debug("connected to %s %s:%d after %d attempt(s)", what, host, port, attempts)
        return FramedConnection(sock, max_frame_bytes)
    raise ConnectionError(
        f"cannot connect to the {what} at {host}:{port} within {timeout_s:g} s "
        f"({attempts} attempts, last error: {last_error}); is the server running?"
    )
