"""Progress output, generation lines, the Fig. 3 plot and the text report."""

from __future__ import annotations

import io
import math
from pathlib import Path

import pytest

from trainer.optimisers.ga import GenerationStats
from trainer.runs.checkpoint import EvaluationRecord
from trainer.runs.report import (
    ProgressBar,
    ProgressGroup,
    format_generation_line,
    plot_fitness_history,
    step_period_s,
    summarize_generation,
    text_report,
)
from trainer.trials.fitness import TrialResult


class _Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def _rec(gen: int, ind: int, fitness: float, fell: bool) -> EvaluationRecord:
    return EvaluationRecord(generation=gen, individual=ind, repeat=0, genes=(0.0,) * 6,
                            result=TrialResult(fitness=fitness, distance_m=fitness + 1.0, deviation_m=0.5, fell=fell,
                                               fall_time_s=1.0 if fell else None, sim_time_s=77.0, wall_time_s=2.0))


def test_progress_bar_redraws_in_place_on_a_tty() -> None:
    out = io.StringIO()
    clock = _Clock()
    bar = ProgressBar(4, out, width=8, is_tty=True, clock=clock)
    clock.t = 1.0
    bar.update(best=1.5)
    clock.t = 2.0
    bar.update(best=0.5)
    text = out.getvalue()
    assert text.count("\r") == 2 and "\n" not in text
    assert "2/4" in text and "[####----]" in text
    assert "best 1.500" in text.rsplit("\r", 1)[1]  # running best kept


def test_progress_bar_writes_periodic_lines_when_not_a_tty() -> None:
    out = io.StringIO()
    clock = _Clock()
    bar = ProgressBar(100, out, is_tty=False, line_every_s=10.0, clock=clock)
    for i in range(100):
        clock.t = i * 0.5  # 50 s in all -> a line at 0, 10, 20, 30, 40 s and the final one
        bar.update(best=float(i))
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue()
    assert len(lines) == 6
    assert lines[-1].startswith("[") and "100/100" in lines[-1] and "best 99.000" in lines[-1]


def test_generation_summary_line_has_best_mean_and_fallen_fraction() -> None:
    recs = [_rec(2, 0, 4.0, False), _rec(2, 1, 2.0, True), _rec(2, 2, -1.0, True), _rec(2, 3, 3.0, False)]
    summary = summarize_generation(recs, 2)
    assert summary.best_fitness == 4.0
    assert summary.mean_fitness == pytest.approx(2.0)
    assert summary.fallen_fraction == 0.5
    line = format_generation_line(summary, 28)
    assert "3/28" in line and "best    4.000" in line and "mean    2.000" in line and "fallen  50%" in line


def test_fitness_plot_png_is_written(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    history = [GenerationStats(g, 1.0 + g, 0.5 * g, 0, (0.0,) * 6, 100) for g in range(5)]
    out = plot_fitness_history(history, tmp_path / "plots" / "fitness.png")
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 1000


def test_step_period_is_pi_over_omega_cycles() -> None:
    assert step_period_s(math.pi / 20.5) == pytest.approx(0.41)
    assert step_period_s(0.0) == math.inf


def test_text_report_names_genes_speed_and_step_period_against_the_paper() -> None:
    genes = (12.5, -20.0, 30.0, -10.0, -25.0, math.pi / 20.5)
    text = text_report(genes, fitness=33.0, distance_m=34.5, deviation_m=-1.0, speed_m_s=0.448,
                       wall_time_s=3600.0, trials=2800, generations=28)
    assert "ch_deg = 12.5" in text and "omega" in text
    assert "34.50 m" in text and "0.448 m/s" in text
    assert "step period: 0.410 s" in text and "paper: 0.41 s" in text
    assert "0.78 trials/s" in text


def test_a_resumed_run_counts_only_its_new_evaluations_in_the_rate() -> None:
    t = [0.0]
    out = io.StringIO()
    bar = ProgressBar(100, out, is_tty=True, clock=lambda: t[0])
    bar.resume_at(60)
    t[0] = 10.0
    bar.update(advance=5)
    assert "65/100" in bar.render() and "0.50/s" in bar.render() and "eta 70s" in bar.render()


def test_the_speed_of_a_gait_that_falls_comes_with_the_distance_and_time_it_walked() -> None:
    genes = (12.5, -20.0, 30.0, -10.0, -25.0, math.pi / 20.5)
    text = text_report(genes, distance_m=0.66, speed_m_s=0.583, fell=True, walked_s=1.13, falls=10, final_trials=10)
    line = next(x for x in text.splitlines() if x.startswith("mean speed"))
    assert "0.583 m/s over 0.66 m in 1.13 s walked" in line and "10 of 10 trials fell" in line
    assert "paper: 0.45" not in line and "not comparable" in line
    assert "fell: yes (10 of 10 trials)" in text
    text = text_report(genes, distance_m=34.5, speed_m_s=0.448, fell=False, walked_s=77.0, falls=0, final_trials=10)
    assert "mean speed: 0.448 m/s over 34.50 m in 77.00 s walked (paper: 0.45 m/s)" in text


def test_a_progress_group_draws_every_job_on_one_line_until_all_are_done() -> None:
    out = io.StringIO()
    clock = _Clock()
    group = ProgressGroup([("set: real", 2), ("stub", 2)], out, width=4, is_tty=True, clock=clock)
    clock.t = 1.0
    group.update(1)
    group.update(1)
    assert out.getvalue().count("\r") == 2 and "\n" not in out.getvalue()
    line = out.getvalue().rsplit("\r", 1)[1]
    assert line == "set: real [----] 0/2 eta ? | stub [####] 2/2 done"
    clock.t = 2.0
    group.update(0)
    group.update(0)
    assert out.getvalue().endswith("set: real [####] 2/2 done | stub [####] 2/2 done\n")
