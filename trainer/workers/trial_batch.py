"""A batch of trials of one worker spec on as many cores as it can use, results in task order.

The one place the commands that walk a known list of trials (``tfswalk evaluate``, the stub side
of ``tfswalk compare``) run them: trials on the trainer's own stub go to a
:class:`trainer.workers.pool.WorkerPool` of up to ``workers`` processes (default one per core), each a
worker as in training (``spec.engine`` ``inprocess``: the trial in the worker's own process,
the same results bit for bit as over sockets on a stub: ``tests/trainer/test_inprocess.py``); a
given server takes one agent at a time, so its trials run one after the other in this
process. A batch of one trial, or ``workers`` 1, runs in this process too (no process start).

Each result is the worker's :class:`trainer.workers.answer.TaskAnswer`
(:func:`trainer.workers.worker.evaluate_task`): the judged result, or the error after the worker's
retries.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence

from trainer.workers.answer import TaskAnswer
from trainer.workers.worker import EvalTask, WorkerSpec, evaluate_task, make_session

__all__ = ["TrialFailed", "batch_workers", "walk_batch"]


class TrialFailed(RuntimeError):
    """A trial of a batch failed after the worker's retries (the message names it and why)."""


#: called with (index of the task in the batch, its result) as each trial ends
OnResult = Callable[[int, TaskAnswer], None]


def batch_workers(spec: WorkerSpec, trials: int, workers: int | None = None) -> int:
    """Worker processes a batch of ``trials`` uses: one for a given server, else ``workers``
    (default one per core) but no more than there are trials."""
    if spec.server is not None:
        return 1
    return max(1, min(workers or os.cpu_count() or 1, trials))


def walk_batch(spec: WorkerSpec, tasks: Sequence[EvalTask], workers: int | None = None,
               on_result: OnResult | None = None) -> list[TaskAnswer]:
    """Walk every task of ``tasks`` with ``spec`` (see the module docstring); the results in task order.

    ``on_result`` runs in this process as each trial ends (in completion order)."""
    n = batch_workers(spec, len(tasks), workers)
    results: list[TaskAnswer | None] = [None] * len(tasks)
    if n == 1:
        session = make_session(spec)
        try:
            for i, task in enumerate(tasks):
                answer = evaluate_task(session, task, spec.max_attempts)
                results[i] = answer
                if on_result is not None:
                    on_result(i, answer)
        finally:
            session.close()
    else:
        from trainer.workers.pool import WorkerPool

        index = {id(task): i for i, task in enumerate(tasks)}
        with WorkerPool([spec] * n) as pool:
            for task, payload in pool.evaluate(tasks):
                i = index[id(task)]
                results[i] = payload
                if on_result is not None:
                    on_result(i, payload)
    return [r for r in results if r is not None]
