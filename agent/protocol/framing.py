"""Length-prefix framing of rcssserver3d's agent and monitor ports (both directions).

Every message is a 4-byte big-endian unsigned length followed by that many bytes of
ASCII payload (docs/server-facts.md §1.2). No terminator. A TCP read may return part of a frame or
several frames; :class:`FrameDecoder` reassembles them. A length prefix above the
configured limit raises :class:`FrameError` *before* any buffer of that size is allocated
(a corrupt prefix would otherwise make the reader wait for gigabytes).
"""

from __future__ import annotations

import select
import socket
import time

from agent.protocol.errors import FrameError

__all__ = [
    "DEFAULT_MAX_FRAME_BYTES",
    "HEADER_BYTES",
    "MAX_PREFIX_VALUE",
    "ConnectionClosed",
    "FrameDecoder",
    "FramedConnection",
    "encode_frame",
]

#: Largest frame accepted by default (the monitor's full state is ~40 KB; 4 MiB is generous).
DEFAULT_MAX_FRAME_BYTES = 4 * 1024 * 1024
#: Size of the length prefix.
HEADER_BYTES = 4
#: Largest value a 4-byte unsigned prefix can hold.
MAX_PREFIX_VALUE = 0xFFFFFFFF
#: Bytes asked from the socket per recv call.
_RECV_CHUNK_BYTES = 256 * 1024


class ConnectionClosed(FrameError, ConnectionError):
    """The peer closed the connection (EOF). ``mid_frame`` is True if it stopped inside a frame.

    Also a ``ConnectionError``, so code that handles lost connections catches it.
    """

    def __init__(self, message: str, position: int | None = None, *, mid_frame: bool = False) -> None:
        super().__init__(message, position)
        self.mid_frame = mid_frame


def encode_frame(payload: bytes | str) -> bytes:
    """Return ``payload`` with its 4-byte big-endian length prefix.

    ``str`` payloads must be ASCII (the protocol is ASCII); otherwise :class:`FrameError`.
    """
    if isinstance(payload, str):
        try:
            data = payload.encode("ascii")
        except UnicodeEncodeError as exc:
            raise FrameError(f"frame payload is not ASCII: {exc.reason}", exc.start) from None
    else:
        data = bytes(payload)
    n = len(data)
    if n > MAX_PREFIX_VALUE:
        raise FrameError(f"frame payload of {n} bytes does not fit a 4-byte length prefix")
    return n.to_bytes(HEADER_BYTES, "big") + data


class FrameDecoder:
    """Incremental decoder: feed it whatever the socket returned, get back complete payloads.

    After a :class:`FrameError` (oversize prefix) the stream is misaligned for good, so every
    later :meth:`feed` raises the same error again.
    """

    __slots__ = ("max_frame_bytes", "_buf", "_consumed", "_error")

    def __init__(self, max_frame_bytes: int = DEFAULT_MAX_FRAME_BYTES) -> None:
        if max_frame_bytes < 0:
            raise ValueError(f"max_frame_bytes must be >= 0, got {max_frame_bytes}")
        self.max_frame_bytes = max_frame_bytes
        self._buf = bytearray()
        self._consumed = 0  # stream offset of the first byte in _buf
        self._error: FrameError | None = None

    @property
    def pending_bytes(self) -> int:
        """Bytes received that do not yet form a complete frame."""
        return len(self._buf)

    @property
    def expected_bytes(self) -> int | None:
        """Payload length of the partial frame in the buffer, or None if its prefix is incomplete."""
        if len(self._buf) < HEADER_BYTES:
            return None
        return int.from_bytes(self._buf[:HEADER_BYTES], "big")

    def feed(self, data: bytes | bytearray | memoryview) -> list[bytes]:
        """Add ``data`` to the buffer and return every complete payload, in order."""
        if self._error is not None:
            raise self._error
        buf = self._buf
        buf += data
        n = len(buf)
        frames: list[bytes] = []
        pos = 0
        limit = self.max_frame_bytes
        while n - pos >= HEADER_BYTES:
            length = int.from_bytes(buf[pos : pos + HEADER_BYTES], "big")
            if length > limit:
                self._error = FrameError(
                    f"frame length prefix {length} exceeds the limit of {limit} bytes", self._consumed + pos
                )
                del buf[:]
                raise self._error
            end = pos + HEADER_BYTES + length
            if end > n:
                break
            frames.append(bytes(buf[pos + HEADER_BYTES : end]))
            pos = end
        if pos:
            del buf[:pos]
            self._consumed += pos
        return frames


class FramedConnection:
    """A connected stream socket speaking the length-prefix framing.

    The object owns ``sock`` and closes it in :meth:`close` (also usable as a context manager).
    The socket is kept in blocking mode; waits use ``select`` so that timeouts are exact.
    """

    def __init__(self, sock: socket.socket, max_frame_bytes: int = DEFAULT_MAX_FRAME_BYTES) -> None:
        self._sock = sock
        self._decoder = FrameDecoder(max_frame_bytes)
        self._queue: list[bytes] = []
        self._eof = False
        self._closed = False
        sock.setblocking(True)
        if sock.family in (socket.AF_INET, socket.AF_INET6):
            try:
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            except OSError:
                pass

    @property
    def max_frame_bytes(self) -> int:
        return self._decoder.max_frame_bytes

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def socket(self) -> socket.socket:
        return self._sock

    def fileno(self) -> int:
        return self._sock.fileno()

    def send(self, payload: bytes | str) -> None:
        """Send one frame (all of it; blocks until the kernel took it)."""
        self._sock.sendall(encode_frame(payload))

    def send_many(self, payloads: list[bytes | str]) -> None:
        """Send several frames with one system call."""
        self._sock.sendall(b"".join(encode_frame(p) for p in payloads))

    def queued_frames(self) -> int:
        """Complete frames already received and not yet returned."""
        return len(self._queue)

    def _eof_error(self) -> ConnectionClosed:
        pending = self._decoder.pending_bytes
        if pending:
            expected = self._decoder.expected_bytes
            detail = (
                f"{pending - HEADER_BYTES} of {expected} payload bytes received"
                if expected is not None
                else f"{pending} of {HEADER_BYTES} length-prefix bytes received"
            )
            return ConnectionClosed(f"connection closed by the peer in the middle of a frame ({detail})",
                                    mid_frame=True)
        return ConnectionClosed("connection closed by the peer")

    def _read_once(self) -> None:
        """One recv (the caller made sure it will not block for long); queue complete frames."""
        try:
            data = self._sock.recv(_RECV_CHUNK_BYTES)
        except (ConnectionResetError, ConnectionAbortedError):
            data = b""  # a reset peer has closed the connection as surely as one that sent FIN
        if not data:
            self._eof = True
            return
        frames = self._decoder.feed(data)
        if frames:
            self._queue.extend(frames)

    def recv_frame(self, timeout_s: float | None = None) -> bytes:
        """Return the next frame, waiting at most ``timeout_s`` (None = forever).

        Raises :class:`TimeoutError` if no complete frame arrived in time,
        :class:`ConnectionClosed` on EOF (message says whether it came inside a frame),
        :class:`FrameError` on an oversize length prefix.
        """
        if self._queue:
            return self._queue.pop(0)
        if self._closed:
            raise ConnectionClosed("connection already closed locally")
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while not self._queue:
            if self._eof:
                raise self._eof_error()
            if deadline is None:
                wait = None
            else:
                wait = deadline - time.monotonic()
                if wait <= 0:
                    raise TimeoutError(f"no complete frame within {timeout_s} s")
            ready, _, _ = select.select([self._sock], [], [], wait)
            if ready:
                self._read_once()
        return self._queue.pop(0)

    def recv_available(self) -> list[bytes]:
        """Return every complete frame that can be had without blocking (possibly none).

        Raises :class:`ConnectionClosed` only when the peer has closed and no frame is left.
        """
        if not self._closed and not self._eof:
            while True:
                ready, _, _ = select.select([self._sock], [], [], 0)
                if not ready:
                    break
                self._read_once()
                if self._eof:
                    break
        if self._queue:
            frames, self._queue = self._queue, []
            return frames
        if self._eof:
            raise self._eof_error()
        if self._closed:
            raise ConnectionClosed("connection already closed locally")
        return []

    def close(self) -> None:
        """Close the socket (idempotent)."""
        if self._closed:
            return
        self._closed = True
        try:
            self._sock.close()
        except OSError:
            pass

    def __enter__(self) -> FramedConnection:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
