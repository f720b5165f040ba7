"""Listening sockets of the stub's ports."""

from __future__ import annotations

import socket


def listen_socket(host: str, port: int) -> socket.socket:
    """A non-blocking TCP listener on ``host:port`` (``SO_REUSEADDR`` like the real server).

    Port 0 picks a free port (read it back with ``getsockname()``). Raises :class:`PortBindError`
    (an ``OSError`` with the errno, e.g. EADDRINUSE, and the port; the socket closed) when the
    address is taken or cannot be bound.
    """
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind((host, port))
        sock.listen(socket.SOMAXCONN)
        sock.setblocking(False)
    except OSError as exc:
        sock.close()
        raise PortBindError(exc.errno, exc.strerror or str(exc), host, port) from exc
    return sock


class PortBindError(OSError):
    """A port that could not be bound: ``errno``, ``strerror`` and which ``host`` / ``port``."""

    def __init__(self, errno: int | None, strerror: str, host: str, port: int) -> None:
        super().__init__(errno, strerror)
        self.host = host
        self.port = port

    def __str__(self) -> str:
        return f"cannot bind {self.host}:{self.port}: {self.strerror}"
