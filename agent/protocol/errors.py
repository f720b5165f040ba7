"""Typed errors of the wire layer. Every malformed input raises a subclass of ProtocolError."""

from __future__ import annotations


class ProtocolError(Exception):
    """Malformed or unacceptable data on an rcssserver3d connection.

    ``position`` is the byte offset of the offending input within the frame, if known.
    """

    def __init__(self, message: str, position: int | None = None) -> None:
        super().__init__(message if position is None else f"{message} (at byte {position})")
        self.position = position


class FrameError(ProtocolError):
    """Length-prefix framing violated: frame over the size limit, or stream ended inside a frame."""


class ParseError(ProtocolError):
    """S-expression syntax error: unbalanced parentheses, empty frame, non-ASCII byte, ..."""


class PerceptorError(ProtocolError):
    """A perceptor expression has the wrong shape (missing fields, non-numeric values)."""


class EffectorError(ValueError):
    """An effector command that the server would reject (bad say message, unknown joint, ...)."""
