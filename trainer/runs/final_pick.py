"""The end of a training run: the final candidates (the optimiser's best and the best others of the
last generation) re-walked from the same jittered starts, the pick (fewest falls, then the best
mean fitness), ``best.yaml``, ``final_candidates.json``, and the run's report and summary.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np

from agent.gait.gait_file import Gait, save_gait
from trainer.optimisers.registry import Optimizer
from trainer.runs.checkpoint import EvaluationRecord
from trainer.runs.config import TrainConfig, jitter_for
from trainer.runs.report import (
    ProgressBar,
    plot_fitness_history,
    text_report,
)
from trainer.workers.answer import TaskAnswer
from trainer.workers.pool import WorkerPool
from trainer.workers.worker import EvalTask

log = logging.getLogger(__name__)


def final_candidates(best_genes: Sequence[float], records: Sequence[EvaluationRecord], count: int
                     ) -> list[tuple[float, ...]]:
    """The gaits the final re-evaluation walks: the optimiser's best, then the other individuals of
    the last generation in ``records`` by their mean fitness there (distinct genes), ``count`` in all."""
    first = tuple(float(g) for g in best_genes)
    last = max((r.generation for r in records if r.generation >= 0), default=None)
    per_genes: dict[tuple[float, ...], list[float]] = {}
    for r in records:
        if r.generation == last and r.fitness is not None and math.isfinite(r.fitness):
            per_genes.setdefault(tuple(float(g) for g in r.genes), []).append(float(r.fitness))
    ranked = sorted(per_genes, key=lambda g: -float(np.mean(per_genes[g])))
    return ([first] + [g for g in ranked if g != first])[:max(1, count)]


def _mean_of(trials: Sequence[TaskAnswer], key: str = "fitness") -> float:
    """Mean of the result field ``key`` over the trials that did not fail; NaN if none."""
    vals = [float(getattr(t.result, key)) for t in trials if t.result is not None]
    return float(np.mean(vals)) if vals else float("nan")


def pick_final(walks: Sequence[Sequence[TaskAnswer]]) -> int:
    """Index of the candidate that fell in the fewest of its final walks, and among those the one with
    the best mean fitness (failed walks count as missing; a candidate with none is never picked
    unless all are such); ties: the earlier.

    Fewest falls first: a gait that falls from some starts is worth less to a user than a slower one
    that never does, and a mean over the starts still rewards a fast gait that falls late; a gait
    that falls from a few stub starts tends to fall from more on the real server (docs/training.md)."""
    return fewest_falls_then_best([sum(x.fell for x in w) for w in walks], [_mean_of(w) for w in walks])


def fewest_falls_then_best(falls: Sequence[int], means: Sequence[float]) -> int:
    """Index of the best of several gaits (or runs) by their falls and mean fitness: one with a mean at
    all (not NaN) first, then the fewest falls, then the best mean; ties: the earlier. The one rule of
    the final pick inside a run and of the pick across runs (``trainer.runs.restarts``)."""
    scores = [-math.inf if math.isnan(x) else x for x in means]
    return max(range(len(scores)), key=lambda i: (scores[i] > -math.inf, -falls[i], scores[i], -i))


@dataclass(frozen=True)
class FinalChoice:
    """The final re-evaluation: every candidate's genes and walks, and which one was kept."""

    candidates: list[tuple[float, ...]]
    walks: list[list[TaskAnswer]]
    kept: int

    @property
    def genes(self) -> tuple[float, ...]:
        return self.candidates[self.kept]

    @property
    def trials(self) -> list[TaskAnswer]:
        return self.walks[self.kept]

    def table(self) -> list[dict[str, Any]]:
        """The rows of ``final_candidates.json``."""
        return [{"genes": list(g), "kept": k == self.kept,
                 "fitness": [w.fitness for w in self.walks[k]],
                 "fell": [w.result.fell if w.result is not None else None for w in self.walks[k]]}
                for k, g in enumerate(self.candidates)]

    def report_line(self) -> str:
        """How the kept gait compares with the optimiser's best (candidate 1), or "" for one candidate."""
        if len(self.candidates) < 2:
            return ""
        first = self.walks[0]
        return (f"kept candidate {self.kept + 1} of {len(self.candidates)} by fewest falls, then mean fitness, "
                f"over those starts; "
                f"the optimiser's best (candidate 1): mean {_mean_of(first):.3f}, "
                f"{sum(w.fell for w in first)} fell\n")


def final_evaluation(pool: WorkerPool, opt: Optimizer, cfg: TrainConfig, template: Gait,
                     out: Path, records: Sequence[EvaluationRecord] = (), stream: IO[str] | None = None
                     ) -> FinalChoice:
    """Re-walk the final candidates (:func:`final_candidates`, ``cfg.final_candidates`` of them)
    each from the same ``final_repeats`` jittered starts (each start also under every
    ``cfg.physics_variants`` entry) and keep the one with the fewest falls, then the best mean
    fitness (:func:`pick_final`): a lucky single trial does not become the result. Writes ``best.yaml``
    (named ``ga-best-...`` / ``cmaes-best-...`` after the optimiser, and the generation it was
    walked in) and ``final_candidates.json``. ``stream``: where its progress bar goes (none if None)."""
    assert opt.best_genes is not None
    candidates = final_candidates(opt.best_genes, records, cfg.final_candidates)
    jitters = [jitter_for(cfg.seed, 10_000, 0, i, cfg.jitter_xy_mm, cfg.jitter_heading_deg)
               for i in range(cfg.final_repeats)]
    # each start under the calibrated model and, for a robust run, every physics variant: the pick
    # must walk under all of them (fewest falls first, then the best mean over all its trials)
    physics = ["", *cfg.physics_variants]
    per = cfg.final_repeats * len(physics)
    tasks = [EvalTask(k * per + i * len(physics) + v, -1, k, i, genes, jitters[i],
                      {"physics": p} if p else {})
             for k, genes in enumerate(candidates) for i in range(cfg.final_repeats) for v, p in enumerate(physics)]
    progress = ProgressBar(len(tasks), stream, label="final re-evaluation") if stream is not None else None
    by_id = {}
    for task, answer in pool.evaluate(tasks):  # in completion order
        by_id[task.task_id] = answer
        if progress is not None:
            progress.update(best=answer.fitness)
    walks = [[by_id[k * per + j] for j in range(per)] for k in range(len(candidates))]
    choice = FinalChoice(candidates, walks, pick_final(walks))
    generation = opt.best_generation + 1 if choice.kept == 0 else len(opt.history)
    gait = dataclasses.replace(Gait.from_genes(list(choice.genes), template),
                               name=f"{opt.name}-best-{cfg.trial}-seed{cfg.seed}-gen{generation}",
                               robot_type=cfg.robot_type)
    save_gait(gait, out / "best.yaml")
    (out / "final_candidates.json").write_text(json.dumps(choice.table(), indent=1), encoding="utf-8")
    return choice


def write_reports(opt: Optimizer, cfg: TrainConfig, template: Gait, out: Path, choice: FinalChoice,
                  train_wall_s: float, trials: int, backends: Sequence[str] = (),
                  final_backend: str | None = None) -> dict[str, Any]:
    """``report.txt`` and ``summary.json`` of the gait the final re-evaluation kept, from its
    trials, and ``fitness.png``. ``backends``: where each generation ran; ``final_backend``: where
    the final re-evaluation did (default ``cfg.backend_text()``); the report names them."""
    final = choice.trials
    ok = [f for f in final if f.result is not None]
    summary = {
        "robot_type": cfg.robot_type,
        "best_genes": [float(g) for g in choice.genes],
        "optimizer_best_genes": [float(g) for g in opt.best_genes] if opt.best_genes is not None else None,
        "final_trials": len(final), "final_falls": sum(1 for f in ok if f.fell),
        "fitness": _mean_of(ok), "distance_m": _mean_of(ok, "distance_m"), "deviation_m": _mean_of(ok, "deviation_m"),
        "speed_m_s": _mean_of(ok, "mean_speed_m_s"), "walked_s": _mean_of(ok, "sim_time_s"),
        "train_wall_s": train_wall_s, "trials": trials,
        "trials_per_s": trials / train_wall_s if train_wall_s > 0 else float("nan"),
    }
    try:
        plot_fitness_history(opt.history, out / "fitness.png")
    except Exception as exc:  # plotting is optional
        log.warning("no fitness plot: %s", exc)
    report = text_report(summary["best_genes"], fitness=summary["fitness"], distance_m=summary["distance_m"],
                         deviation_m=summary["deviation_m"], speed_m_s=summary["speed_m_s"],
                         fell=summary["final_falls"] > 0, wall_time_s=train_wall_s, trials=trials,
                         generations=len(opt.history), walked_s=summary["walked_s"], falls=summary["final_falls"],
                         final_trials=len(ok), robot_type=cfg.robot_type)
    report += (f"\nfinal re-evaluation: {len(ok)} trials from jittered starts, "
               f"{summary['final_falls']} fell\n")
    report += choice.report_line()
    report += backends_report(backends, final_backend or cfg.backend_text())
    summary["backends"] = list(backends)
    (out / "report.txt").write_text(report, encoding="utf-8")
    (out / "summary.json").write_text(json.dumps(summary, indent=1), encoding="utf-8")
    return summary


def backends_report(backends: Sequence[str], final_backend: str) -> str:
    """The report's lines on where the trials ran: one line when every generation and the final
    re-evaluation ran on one back end, else one line per run of generations on the same one."""
    if all(b == final_backend for b in backends):
        return f"trials walked on: {final_backend}\n"
    lines = ["where each generation ran:"]
    start = 0
    for i in range(1, len(backends) + 1):
        if i == len(backends) or backends[i] != backends[start]:
            span = f"generation {start + 1}" if i - start == 1 else f"generations {start + 1}-{i}"
            lines.append(f"  {span}: {backends[start]}")
            start = i
    lines.append(f"  final re-evaluation: {final_backend}")
    return "\n".join(lines) + "\n"
