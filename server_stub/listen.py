"""Listening sockets of the stub's ports."""

from __future__ import annotations

import socket


def listen_socket(host: str, port: int) -> socket.socket:
    """A non-blocking TCP listener on ``host:port`` (``SO_REUSEADDR`` like the real server).

    Port 0 picks a free port (read it back with ``getsockname()``). Raises ``OSError`` (the
    socket closed) when the address is taken or cannot be bound.
    """
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind((host, port))
        sock.listen(socket.SOMAXCONN)
        sock.setblocking(False)
    except OSError:
        sock.close()
        raise
    return sock
