"""The one play-mode table of 0.7.3 and the forms derived from it, against the real server's capture."""

from __future__ import annotations

from captures import monitor_frames

from agent.protocol.play_modes import BEAM_PLAY_MODES, PLAY_MODE_INDEX, PLAY_MODES, PLAY_MODES_TEXT, play_mode_index
from agent.protocol.sexp import parse


def test_play_modes_table() -> None:
    assert len(PLAY_MODES) == 21
    assert play_mode_index("BeforeKickOff") == 0 and play_mode_index("PlayOn") == 3
    assert play_mode_index("pass_left") == 19 and play_mode_index("pass_right") == 20
    assert play_mode_index("whatever") is None
    assert all(PLAY_MODE_INDEX[name] == i for i, name in enumerate(PLAY_MODES))


def test_play_modes_text_is_the_real_servers_bytes() -> None:
    full = monitor_frames()[0]
    assert PLAY_MODES_TEXT in full
    (listed,) = [p[1:] for p in parse(full)[0] if isinstance(p, list) and p[0] == "play_modes"]
    assert tuple(listed) == PLAY_MODES


def test_beam_play_modes_are_play_modes() -> None:
    assert BEAM_PLAY_MODES == {"BeforeKickOff", "Goal_Left", "Goal_Right"}
    assert BEAM_PLAY_MODES <= set(PLAY_MODES)
