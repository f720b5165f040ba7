"""What a worker answers for one task: ``TaskAnswer``, the judged :class:`TrialResult` or a
:class:`TrialError`, with how many attempts it took and which worker process walked it.

The one value that travels from the workers (local processes, Dask workers) through the pools to
the trainer, ``evaluate`` and ``compare``; plain and picklable (Dask ships it as it is).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from trainer.trials.fitness import TrialResult

__all__ = ["TaskAnswer", "TrialError"]


@dataclass(frozen=True, slots=True)
class TrialError:
    """A task that could not be walked: its causes in words (``"attempt 1: TimeoutError: ...; ..."``)."""

    message: str


@dataclass(frozen=True, slots=True)
class TaskAnswer:
    """One task's outcome: ``outcome`` (the result, its ``wall_time_s`` the whole task's, retries
    included; or the error), ``attempts`` (trials started for it, 0 when it was refused before
    any), ``worker_pid`` (the process that walked it; None when no worker answered)."""

    outcome: TrialResult | TrialError
    attempts: int
    worker_pid: int | None = None

    @property
    def result(self) -> TrialResult | None:
        """The judged result, None for an error."""
        return self.outcome if isinstance(self.outcome, TrialResult) else None

    @property
    def error(self) -> str | None:
        """The error's message, None for a result."""
        return self.outcome.message if isinstance(self.outcome, TrialError) else None

    @property
    def fitness(self) -> float:
        """The result's fitness; NaN for an error (an optimiser's "failed evaluation")."""
        return self.outcome.fitness if isinstance(self.outcome, TrialResult) else math.nan

    @property
    def fell(self) -> bool:
        """Whether the walk fell (an error did not walk: False)."""
        return isinstance(self.outcome, TrialResult) and self.outcome.fell

    @classmethod
    def failed(cls, message: str, attempts: int, worker_pid: int | None = None) -> TaskAnswer:
        return cls(TrialError(message), attempts, worker_pid)

    def with_wall_time(self, wall_time_s: float) -> TaskAnswer:
        """This answer with its result's ``wall_time_s`` set (s); an error unchanged."""
        if isinstance(self.outcome, TrialResult):
            return dataclasses.replace(self, outcome=dataclasses.replace(self.outcome, wall_time_s=wall_time_s))
        return self
