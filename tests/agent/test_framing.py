"""Length-prefix framing: encoder, incremental decoder, FramedConnection over real sockets."""

from __future__ import annotations

import socket
import struct
import threading

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agent.protocol.errors import FrameError
from agent.protocol.framing import (
    DEFAULT_MAX_FRAME_BYTES,
    ConnectionClosed,
    FramedConnection,
    FrameDecoder,
    encode_frame,
)


def test_encode_frame_prefixes_big_endian_length() -> None:
    assert encode_frame("(syn)") == b"\x00\x00\x00\x05(syn)"
    assert encode_frame(b"") == b"\x00\x00\x00\x00"
    assert encode_frame(b"x" * 300)[:4] == b"\x00\x00\x01\x2c"


def test_encode_frame_rejects_non_ascii_text() -> None:
    with pytest.raises(FrameError):
        encode_frame("(say h\u00e9)")


def test_default_limit_is_4_mib() -> None:
    assert DEFAULT_MAX_FRAME_BYTES == 4 * 1024 * 1024
    assert FrameDecoder().max_frame_bytes == DEFAULT_MAX_FRAME_BYTES


@settings(max_examples=200)
@given(
    st.lists(st.binary(max_size=300), min_size=1, max_size=8),
    st.lists(st.integers(min_value=1, max_value=50), min_size=1, max_size=40),
)
def test_decoder_reassembles_frames_from_any_chunking(payloads: list[bytes], cuts: list[int]) -> None:
    stream = b"".join(encode_frame(p) for p in payloads)
    dec = FrameDecoder()
    got: list[bytes] = []
    pos = 0
    i = 0
    while pos < len(stream):
        step = cuts[i % len(cuts)]
        got += dec.feed(stream[pos : pos + step])
        pos += step
        i += 1
    assert got == payloads
    assert dec.pending_bytes == 0


def test_decoder_returns_several_frames_from_one_read() -> None:
    dec = FrameDecoder()
    assert dec.feed(encode_frame("(a)") + encode_frame("(b)") + encode_frame("(c)")[:5]) == [b"(a)", b"(b)"]
    assert dec.pending_bytes == 5
    assert dec.feed(b"c)") == [b"(c)"]


def test_oversize_prefix_is_rejected_before_the_payload_arrives() -> None:
    dec = FrameDecoder(max_frame_bytes=100)
    assert dec.feed(encode_frame(b"x" * 100)) == [b"x" * 100]
    with pytest.raises(FrameError, match="exceeds") as info:
        dec.feed(struct.pack(">I", 101))
    assert info.value.position == 104
    with pytest.raises(FrameError):  # the stream stays misaligned
        dec.feed(encode_frame(b"ok"))


def test_huge_prefix_with_default_limit_is_rejected() -> None:
    with pytest.raises(FrameError):
        FrameDecoder().feed(b"\xff\xff\xff\xff(")


def _pair() -> tuple[socket.socket, socket.socket]:
    listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    listener.bind(("127.0.0.1", 0))
    listener.listen(1)
    client = socket.create_connection(listener.getsockname())
    server, _ = listener.accept()
    listener.close()
    return client, server


def test_framed_connection_send_and_receive_over_tcp() -> None:
    a, b = _pair()
    with FramedConnection(a) as ca, FramedConnection(b) as cb:
        ca.send("(scene rsg/agent/nao/nao_hetero.rsg 0)")
        ca.send(b"(syn)")
        assert cb.recv_frame(timeout_s=5) == b"(scene rsg/agent/nao/nao_hetero.rsg 0)"
        assert cb.recv_frame(timeout_s=5) == b"(syn)"
        assert cb.fileno() == b.fileno()


def test_recv_frame_times_out_when_only_part_of_a_frame_arrived() -> None:
    a, b = _pair()
    with FramedConnection(b) as cb:
        a.sendall(encode_frame("(time (now 1.00))")[:7])
        with pytest.raises(TimeoutError):
            cb.recv_frame(timeout_s=0.05)
        a.sendall(encode_frame("(time (now 1.00))")[7:])
        assert cb.recv_frame(timeout_s=5) == b"(time (now 1.00))"
        a.close()


def test_recv_available_drains_without_blocking() -> None:
    a, b = _pair()
    with FramedConnection(b) as cb:
        assert cb.recv_available() == []
        a.sendall(encode_frame("(a)") + encode_frame("(b)"))
        frames: list[bytes] = []
        # wait (bounded) until both arrived, then drain
        frames.append(cb.recv_frame(timeout_s=5))
        while len(frames) < 2:
            frames += cb.recv_available() or [cb.recv_frame(timeout_s=5)]
        assert frames == [b"(a)", b"(b)"]
        a.close()


def test_eof_between_frames_raises_connection_closed() -> None:
    a, b = _pair()
    with FramedConnection(b) as cb:
        a.sendall(encode_frame("(a)"))
        a.close()
        assert cb.recv_frame(timeout_s=5) == b"(a)"
        with pytest.raises(ConnectionClosed) as info:
            cb.recv_frame(timeout_s=5)
        assert not info.value.mid_frame
        assert isinstance(info.value, FrameError)


def test_eof_mid_frame_says_so() -> None:
    a, b = _pair()
    with FramedConnection(b) as cb:
        a.sendall(encode_frame("(time (now 1.00))")[:9])
        a.close()
        with pytest.raises(ConnectionClosed, match="middle of a frame") as info:
            cb.recv_frame(timeout_s=5)
        assert info.value.mid_frame


def test_recv_available_returns_queued_frames_before_reporting_eof() -> None:
    a, b = _pair()
    with FramedConnection(b) as cb:
        a.sendall(encode_frame("(a)") + encode_frame("(b)"))
        a.close()
        got = [cb.recv_frame(timeout_s=5)]
        got += cb.recv_available()
        assert got == [b"(a)", b"(b)"]
        with pytest.raises(ConnectionClosed):
            cb.recv_available()


def test_large_frame_arrives_whole() -> None:
    a, b = _pair()
    payload = b"(" + b"x" * 3_000_000 + b")"
    with FramedConnection(a) as ca, FramedConnection(b) as cb:
        sender = threading.Thread(target=ca.send, args=(payload,))
        sender.start()
        assert cb.recv_frame(timeout_s=30) == payload
        sender.join()


def test_close_is_idempotent() -> None:
    a, b = _pair()
    ca = FramedConnection(a)
    ca.close()
    ca.close()
    assert ca.closed
    b.close()
