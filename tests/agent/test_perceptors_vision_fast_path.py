"""The regex reader of simple See blocks gives exactly the generic builder's Vision (or declines)."""

from __future__ import annotations

from pathlib import Path

import pytest

from agent.protocol.errors import ProtocolError
from agent.protocol.perceptors import (
    parse_perception,
    parse_perception_fast,
    parse_perception_generic,
)
from agent.protocol.see_perceptor import _simple_vision, build_vision
from agent.protocol.sexp import parse

FIXTURES = Path(__file__).parents[1] / "fixtures"
FRAMES = [*(FIXTURES / "agent_perceptors.txt").read_text().splitlines(),
          *(FIXTURES / "agent_perceptors_hetero4.txt").read_text().splitlines()]
SEE_FRAMES = [f for f in FRAMES if "(See" in f]


def _see_text(frame: str) -> str:
    start = frame.index("(See")
    depth = 0
    for i in range(start, len(frame)):
        depth += {"(": 1, ")": -1}.get(frame[i], 0)
        if depth == 0:
            return frame[start:i + 1]
    raise AssertionError("unbalanced See")


def test_every_captured_see_block_is_read_by_regex_with_the_generic_result() -> None:
    assert SEE_FRAMES
    for frame in SEE_FRAMES:
        see = _see_text(frame)
        fast = _simple_vision(see)
        assert fast is not None
        assert repr(fast) == repr(build_vision(parse(see)[0][1:]))  # type: ignore[index]
        assert repr(parse_perception(frame)) == repr(parse_perception_generic(frame))


ODD_SEE = [
    "(See (B (pol 1 2 3)) (P (team a) (id 1) (head (pol 1 2 3))))",
    "(See (mypos 1 2 3) (F1L (pol 1 2 3)))",
    "(See (L (pol 1 2 3)))",
    "(See (P (pol 1 2 3)))",
    "(See (mypos (pol 1 2 3)))",
    "(See (myorien (pol 1 2 3)))",
    "(See (B (pol nan 2 3)) (G1L (pol 1 2 inf)))",
    "(See (B (pol x 2 3)))",
    "(See (L (pol 1 2 3) (pol 4 y 6)))",
    "(See (B (pol 1 2 3)) (B (pol 4 5 6)) (F2R (pol 1 1 1)) (F2R (pol 2 2 2)) (X9 (pol 0 0 0)))",
    "(See (B (pol 1 2 3 4)))",
    "(See)",
    "(See (B  (pol 1 2 3)))",
    "(See (P (team a) (id 1.5) (head (pol 1 2 3))))",
    "(See (P (team a) (id 2) (team (pol 1 2 3))))",
    "(See (P (team a) (id 2) (head (pol 1 2 3)) (head (pol 4 5 6))) (P (team b) (id 3)) (B (pol 1 1 1)))",
    "(See (P (id 2) (team a) (head (pol 1 2 3))))",
    "(See (P (team a) (id 2) (head (pol q 2 3))))",
]


@pytest.mark.parametrize("see", ODD_SEE)
def test_odd_see_blocks_give_the_generic_result_or_error(see: str) -> None:
    frame = "(time (now 1.00))(GS (t 0.00) (pm PlayOn))" + see + "(HJ (n hj1) (ax 0.00))"
    try:
        generic = repr(parse_perception_generic(frame))
    except ProtocolError as exc:
        with pytest.raises(type(exc)):
            parse_perception(frame)
        return
    fast = parse_perception_fast(frame)
    if fast is not None:
        assert repr(fast) == generic
    assert repr(parse_perception(frame)) == generic
