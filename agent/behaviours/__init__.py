"""Behaviours: ``act(world) -> Action`` once per perception. ``walk`` is imported lazily by its users."""

from __future__ import annotations

from agent.behaviours.base import Action, Behaviour
from agent.behaviours.stand import StandBehaviour
from agent.behaviours.sweep import SweepBehaviour

__all__ = ["Action", "Behaviour", "StandBehaviour", "SweepBehaviour"]
