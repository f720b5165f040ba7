"""The play modes of rcssserver3d 0.7.3: the one table every part of tfswalk derives its own from.

docs/server-facts.md §3.3. A play mode has a name (what agents get in the ``GS`` perceptor's
``pm``, what the trainer's ``(playMode NAME)`` takes; copied exactly, their capitalisation is
not consistent) and an index (its position in :data:`PLAY_MODES`: what the monitor stream
sends as ``(play_mode N)``). 0.7.3 includes the pass modes (indices 19 and 20).

Contracts:

* :data:`PLAY_MODES`: the names in index order;
* :data:`PLAY_MODE_INDEX` / :func:`play_mode_index`: name -> index (None for an unknown name);
* :data:`PLAY_MODES_TEXT`: the ``(play_modes ...)`` predicate of the monitor's full state,
  byte for byte what the real server writes;
* :data:`BEAM_PLAY_MODES`: the modes in which the server carries out a ``beam``
  (docs/server-facts.md §4.3; ignored silently in every other mode).
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

__all__ = ["BEAM_PLAY_MODES", "PLAY_MODES", "PLAY_MODES_TEXT", "PLAY_MODE_INDEX", "play_mode_index"]

#: Play-mode names of 0.7.3; the tuple index is the monitor's ``play_mode`` number.
PLAY_MODES: tuple[str, ...] = (
    "BeforeKickOff", "KickOff_Left", "KickOff_Right", "PlayOn", "KickIn_Left", "KickIn_Right",
    "corner_kick_left", "corner_kick_right", "goal_kick_left", "goal_kick_right", "offside_left",
    "offside_right", "GameOver", "Goal_Left", "Goal_Right", "free_kick_left", "free_kick_right",
    "direct_free_kick_left", "direct_free_kick_right", "pass_left", "pass_right",
)

#: Name -> monitor index (read-only).
PLAY_MODE_INDEX: Mapping[str, int] = MappingProxyType({name: i for i, name in enumerate(PLAY_MODES)})

#: The full state's play-mode list predicate, as the real server writes it (names joined by one space).
PLAY_MODES_TEXT: str = "(play_modes " + " ".join(PLAY_MODES) + ")"

#: Play modes in which a ``beam`` is carried out.
BEAM_PLAY_MODES: frozenset[str] = frozenset({"BeforeKickOff", "Goal_Left", "Goal_Right"})


def play_mode_index(play_mode: str) -> int | None:
    """Monitor index of a play-mode name, None if unknown."""
    return PLAY_MODE_INDEX.get(play_mode)
