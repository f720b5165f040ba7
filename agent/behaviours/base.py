"""The behaviour contract: one decision per perception."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

if TYPE_CHECKING:
    from agent.world_model import WorldModel

__all__ = ["Action", "Behaviour"]


@dataclass(slots=True)
class Action:
    """What to send this cycle.

    ``joint_speeds_rad_s``: motor speed per joint, keys = perceptor names (``rlj3``), rad/s
    (clamped to each joint's maximum when encoded). ``beam``: (x_m, y_m, rot_deg) in the team
    frame, or None. ``say``: a message (<= 20 chars) or None.
    """

    joint_speeds_rad_s: dict[str, float] = field(default_factory=dict)
    beam: tuple[float, float, float] | None = None
    say: str | None = None


@runtime_checkable
class Behaviour(Protocol):
    """Anything with ``act(world) -> Action``; called once per received perception.

    An optional class attribute ``uses_vision = False`` tells the agent loop that the
    behaviour never reads ``world.vision``: See blocks are then kept as text and parsed only
    if something reads them (saves ~130 µs on every third perception).
    """

    def act(self, world: WorldModel) -> Action: ...
