"""``TrialEngine``: what a worker walks its trials with, whatever the server.

Three engines implement it: :class:`trainer.engines.session.TrialSession` over sockets (the
trainer's own stub process, an own real rcssserver3d, or a given server's address),
:class:`trainer.engines.inprocess_session.InProcessSession` (the stub's physics in the worker's own
process) and the Dask worker's guarded wrapper of either. ``trainer.workers.worker.make_session``
picks one for a :class:`~trainer.workers.worker_spec.WorkerSpec`; the worker's retry loop and the
pools use only these members (``tests/trainer/test_trial_engine.py`` checks each engine member by
member).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

from trainer.trials.fitness import TrialResult
from trainer.workers.worker_spec import WorkerSpec

__all__ = ["TrialEngine"]


@runtime_checkable
class TrialEngine(Protocol):
    """One worker's trials: a gait walked from a jittered start to a judged result."""

    #: what the engine walks on and how (trial, template, server, stub settings, robot type)
    spec: WorkerSpec

    def evaluate(self, genes: Sequence[float], jitter: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> TrialResult:
        """Walk the template with ``genes`` (Table I order) from the trial's start moved by ``jitter``
        (dx m, dy m, dheading deg); the judge's result. Raises on a server that died or hung."""
        ...

    def use_physics(self, variant: str) -> None:
        """Walk the next trials under the stub physics ``variant`` (``"K=V;K=V"``; "" = the spec's
        own); ``ValueError`` for a bad setting or an engine without stub physics to vary."""
        ...

    def restart(self) -> None:
        """Throw away what the last trial left (a new world, a new server or a new connection)."""
        ...

    def recover(self, exc: BaseException) -> str:
        """After a failed trial: make the engine usable again; what happened and what was done, in words."""
        ...

    def close(self) -> None:
        """Stop everything the engine started (each by its own handle); idempotent."""
        ...
