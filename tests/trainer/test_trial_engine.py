"""The ``TrialEngine`` protocol: the socket session (own stub, own real server, given server), the
in-process session and the Dask worker's guarded session all implement every member, alike."""

from __future__ import annotations

import dataclasses
import inspect

import pytest

from trainer.engines.engine import TrialEngine
from trainer.engines.inprocess_session import InProcessSession
from trainer.engines.session import TrialSession

_MEMBERS = sorted(name for name in vars(TrialEngine) if not name.startswith("_") and callable(vars(TrialEngine)[name]))


def _engines() -> list[type]:
    engines: list[type] = [TrialSession, InProcessSession]
    try:
        from trainer.workers.cluster_worker import _GuardedSession
    except ImportError:  # no Dask installed
        return engines
    return [*engines, _GuardedSession]


def test_the_protocol_is_what_the_workers_retry_loop_uses() -> None:
    assert _MEMBERS == ["close", "evaluate", "recover", "restart", "use_physics"]
    assert "spec" in TrialEngine.__annotations__


@pytest.mark.parametrize("cls", _engines(), ids=lambda c: c.__name__)
@pytest.mark.parametrize("name", _MEMBERS)
def test_each_engine_has_each_member_with_the_protocols_parameters(cls: type, name: str) -> None:
    want = inspect.signature(inspect.getattr_static(TrialEngine, name))
    got = inspect.signature(inspect.getattr_static(cls, name))
    assert [(p.name, p.default) for p in got.parameters.values()] == [
        (p.name, p.default) for p in want.parameters.values()]


def test_a_worker_session_is_a_trial_engine() -> None:
    from agent.gait.gait_file import gait_to_dict, load_gait
    from trainer.trials.trial_spec import PAPER_TRIAL
    from trainer.workers.worker import WorkerSpec, make_session

    spec = WorkerSpec(trial=PAPER_TRIAL, gait_template=gait_to_dict(load_gait("gaits/starter.yaml")))
    for engine in ("inprocess", "socket"):
        session = make_session(dataclasses.replace(spec, engine=engine))
        try:
            assert isinstance(session, TrialEngine)
        finally:
            session.close()
