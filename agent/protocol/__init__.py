"""The rcssserver3d wire layer shared by the agent, the stub server and the trainer.

Re-exports the public names of :mod:`errors`, :mod:`framing`, :mod:`sexp`,
:mod:`perceptors`, :mod:`see_perceptor`, :mod:`play_modes` and :mod:`effectors`.
"""

from __future__ import annotations

from agent.protocol.effectors import (
    SYN,
    beam_command,
    hinge_commands,
    init_command,
    say_command,
    scene_command,
)
from agent.protocol.errors import EffectorError, FrameError, ParseError, PerceptorError, ProtocolError
from agent.protocol.framing import (
    DEFAULT_MAX_FRAME_BYTES,
    ConnectionClosed,
    FramedConnection,
    FrameDecoder,
    encode_frame,
)
from agent.protocol.perceptors import (
    Acceleration,
    ForceResistance,
    GyroRate,
    Heard,
    PerceivedGameState,
    Perception,
    parse_perception,
)
from agent.protocol.play_modes import PLAY_MODES
from agent.protocol.see_perceptor import Polar, SeenLine, SeenObject, SeenPlayer, Vision
from agent.protocol.sexp import SExpr, dumps, dumps_all, format_fixed, format_g, format_number, parse

__all__ = [
    "PLAY_MODES",
    "SYN",
    "Acceleration",
    "ForceResistance",
    "GyroRate",
    "Heard",
    "PerceivedGameState",
    "Perception",
    "Polar",
    "SeenLine",
    "SeenObject",
    "SeenPlayer",
    "Vision",
    "beam_command",
    "hinge_commands",
    "init_command",
    "parse_perception",
    "say_command",
    "scene_command",
    "DEFAULT_MAX_FRAME_BYTES",
    "ConnectionClosed",
    "EffectorError",
    "FrameDecoder",
    "FrameError",
    "FramedConnection",
    "ParseError",
    "PerceptorError",
    "ProtocolError",
    "SExpr",
    "dumps",
    "dumps_all",
    "encode_frame",
    "format_fixed",
    "format_g",
    "format_number",
    "parse",
]
