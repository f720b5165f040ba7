"""The sides of the sim-vs-real instrument walked (trainer/instruments/compare.py run_side / run_both): a stub side's
trials in process on several workers are the trials one stub process walks over sockets, bit for bit."""

from __future__ import annotations

from agent.gait.gait_file import load_gait, starter_gait_path
from trainer.instruments.compare import SideSpec, run_both, run_side
from trainer.instruments.gait_set import GaitSet, NamedGenes

STARTER = load_gait(starter_gait_path())
SET = GaitSet("three", (NamedGenes("starter", tuple(STARTER.genes)),
                        NamedGenes("wild", (0.0, -10.0, 40.0, -40.0, -30.0, 0.9)),
                        NamedGenes("starter-again", tuple(STARTER.genes))))


def _side(engine: str, workers: int | None) -> SideSpec:
    return SideSpec(server="stub", trial_duration_s=2.0, repeats=2, engine=engine, workers=workers)


def test_a_stub_side_in_process_on_two_workers_walks_what_a_stub_process_walks() -> None:
    ticks: list[None] = []
    fast = run_side(_side("inprocess", 2), SET, lambda: ticks.append(None))
    slow = run_side(_side("socket", 1), SET)
    assert len(ticks) == 6
    assert [o.name for o in fast] == ["starter", "wild", "starter-again"]
    assert fast == slow
    assert fast[1].falls and not fast[0].falls


def test_both_sides_at_once_report_every_trial_of_each_side() -> None:
    ticks: list[int] = []
    a, b = run_both(_side("inprocess", 1), _side("socket", 1), SET, on_trial=ticks.append)
    assert a == b
    assert sorted(ticks) == [0] * 6 + [1] * 6
