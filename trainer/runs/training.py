"""The whole optimisation: generations of an optimiser (the paper's GA or CMA-ES, setting
``optimizer``, :mod:`trainer.optimisers.registry`) evaluated on a worker pool, logged, checkpointed,
resumable, reported.

``run_training(cfg)`` is what ``tfswalk train`` calls. Per generation: ``optimizer.ask()``; every
individual is walked ``repeats`` times (starts jittered by millimetres and a fraction of a
degree, the jitter derived from (seed, generation, individual, repeat) so a resumed run
draws the same starts); each trial is one line of ``evaluations.jsonl``; the mean fitness
goes to ``optimizer.tell``; ``checkpoint.json`` is replaced atomically. A killed run resumed with
``--resume DIR`` reuses the logged trials of the generation in progress and continues with
exactly the results of an uninterrupted run (trials on the stub are deterministic).
At the end the best gait is re-evaluated over many jittered starts and written as a gait
YAML the agent loads, with the fitness plot, the best gait's trajectory plot and a text report.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import os
import sys
import time
from collections.abc import Collection
from pathlib import Path
from typing import IO, Any

import numpy as np

from agent.gait.gait_file import Gait, load_gait, save_gait
from trainer.optimisers.registry import Optimizer, make_optimizer
from trainer.runs.checkpoint import EvaluationRecord, ResultsDir, ResultsDirError
from trainer.runs.config import (
    BACKEND_KEYS,
    DEFAULT_TEMPLATE,
    OWN_STUBS,
    TrainConfig,
    jitter_for,
    load_template,
    worker_specs,
)
from trainer.runs.final_pick import (
    final_evaluation,
    write_reports,
)
from trainer.runs.report import (
    ProgressBar,
    format_generation_line,
    summarize_generation,
)
from trainer.workers.answer import TaskAnswer
from trainer.workers.worker import EvalTask

log = logging.getLogger(__name__)


def load_resume_template(out: Path, cfg: TrainConfig, results: ResultsDir | None = None) -> Gait:
    """The template of a resumed run: the folder's own ``template.yaml`` (written when the run
    started), else (a folder from before the copy was kept) the one its settings name.
    ``ResultsDirError`` when neither loads."""
    own = out / "template.yaml"
    path: str | Path = own if own.is_file() else (cfg.template or DEFAULT_TEMPLATE)  # such runs used the starter
    try:
        return load_gait(path)
    except (OSError, ValueError) as exc:
        never = "" if results is None or ResultsDir.holds_results(out) else (
            f"; the run never logged a trial: start it afresh with --out {out}")
        raise ResultsDirError(f"{out}: cannot load the run's template {path}: {exc}{never}") from exc


#: Settings whose change on resume is named in the warning, with why it cannot change.
_RESUME_NOTES: dict[str, str] = {
    "generations": "a run cannot be extended or shortened: start a new one with --out",
    "template": "a resumed run walks its own copy, template.yaml in the run folder",
}


def check_resume_optimizer(out: Path, stored: TrainConfig, requested: TrainConfig,
                           given: Collection[str] | None = None) -> None:
    """``ResultsDirError`` when a resume asks for another optimizer than the run's (when ``given`` names it)."""
    if (given is None or "optimizer" in given) and requested.optimizer != stored.optimizer:
        raise ResultsDirError(f"{out}: the run trains with --optimizer {stored.optimizer}: it cannot resume "
                              f"with {requested.optimizer} (start a new run with --out)")


def check_injected_optimizer(optimizer: Optimizer | None, cfg: TrainConfig) -> None:
    """``ValueError`` unless ``optimizer`` (None: the default, always fine) is a fresh optimiser
    named ``cfg.optimizer`` that asks ``cfg.population`` rows of six genes."""
    if optimizer is None:
        return
    if optimizer.name != cfg.optimizer:
        raise ValueError(f"the optimizer given is {optimizer.name!r} but the run's setting 'optimizer' is "
                         f"{cfg.optimizer!r} (config.yaml and the checkpoint name the optimizer a resume restores)")
    if optimizer.generation != 0:
        raise ValueError(f"the optimizer given has told {optimizer.generation} generations already: give a fresh one")
    shape = optimizer.ask().shape
    if shape != (cfg.population, 6):
        raise ValueError(f"the optimizer given asks {shape[0]} rows of {shape[1]} genes, the run's population is "
                         f"{cfg.population} (of 6)")


def resume_differences(stored: TrainConfig, requested: TrainConfig, given: Collection[str] | None = None) -> list[str]:
    """The result-affecting settings of ``requested`` (only those in ``given``, when given) that differ
    from a resumed run's ``stored`` ones, as ``"generations 3 (the run has 6: ...)"``."""
    old, new = stored.result_affecting(), requested.result_affecting()
    keys = [k for k in new if (given is None or k in given) and k != "optimizer"]  # check_resume_optimizer
    out = []
    for key in keys:
        if old[key] != new[key]:
            note = _RESUME_NOTES.get(key, "the folder's stored value is used")
            out.append(f"{key} {new[key]!r} (the run has {old[key]!r}: {note})")
    return out


def check_runnable(out: Path, cfg: TrainConfig, backend: str) -> None:
    """Before any trial: ``ResultsDirError`` for servers on a Dask back end (its workers start their own
    stubs), ``trainer.engines.rcssserver3d.Rcssserver3dError`` when the run's rcssserver3d is not usable."""
    if backend != "local" and not cfg.on_stubs:
        raise ResultsDirError(f"{out}: the run walks on {cfg.backend_text()}: that needs the local back end "
                              "(--backend local)")
    if cfg.real_servers:
        from trainer.engines.rcssserver3d import Rcssserver3dInstall

        Rcssserver3dInstall.from_executable(cfg.rcssserver3d or "")


def backend_differs(stored: TrainConfig, requested: TrainConfig, given: Collection[str] | None = None) -> bool:
    """Whether ``requested`` names (in ``given``; all when None) another back end than the run's ``stored`` one."""
    return any(getattr(stored, k) != getattr(requested, k) for k in BACKEND_KEYS if given is None or k in given)


def finished_summary(results: ResultsDir) -> dict[str, Any] | None:
    """The stored summary of a finished run (last generation checkpointed and reported), else None."""
    opt = results.optimizer
    summary_path = results.path / "summary.json"
    if opt is None or not opt.done or not (results.path / "report.txt").is_file() or not summary_path.is_file():
        return None
    try:
        summary = json.loads(summary_path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None  # damaged: redo the final evaluation and the reports
    if not isinstance(summary, dict):
        return None
    summary["finished_before"] = True
    summary["generations_done"] = opt.generation
    return summary


def _record(task: EvalTask, answer: TaskAnswer) -> EvaluationRecord:
    if answer.result is None:
        return EvaluationRecord.failed(task.generation, task.individual, task.repeat, task.genes, answer.worker_pid)
    return EvaluationRecord.from_trial(task.generation, task.individual, task.repeat, task.genes, answer.result,
                                       answer.worker_pid)


#: (genes, start jitter, physics variant)
TrialKey = tuple[tuple[float, ...], tuple[float, float, float], str]


def evaluate_generation(pool: Any, population: np.ndarray, generation: int, cfg: TrainConfig,
                        results: ResultsDir, progress: ProgressBar | None,
                        reuse: dict[tuple[int, int], EvaluationRecord] | None = None,
                        known: dict[TrialKey, EvaluationRecord] | None = None
                        ) -> tuple[np.ndarray, list[EvaluationRecord]]:
    """Mean fitness per individual over its ``cfg.trials_per_individual`` trials (``repeats`` starts, each under
    the calibrated model and every ``physics_variants`` entry; NaN for an individual whose trials all failed),
    and the generation's evaluation records (logged ones included).

    ``known`` (only for deterministic servers, i.e. the stub): results of trials already walked,
    by (genes, start jitter). A trial of the same genes from the same start gives the
    identical result on the stub, so it is not walked again: its line in
    ``evaluations.jsonl`` is a copy marked ``worker: "repeat"`` with wall time 0. Within a
    generation identical (genes, start) pairs are walked once. A converged GA population
    repeats most of its genes (elites, children of identical parents), so most of a late
    generation's trials are such repeats.
    """
    per_ind: dict[int, list[float]] = {i: [] for i in range(len(population))}
    records: list[EvaluationRecord] = []
    reuse = reuse or {}
    pending: dict[TrialKey, list[tuple[int, int]]] = {}
    tasks: list[EvalTask] = []

    def log(rec: EvaluationRecord) -> None:
        results.log_evaluation(rec)
        records.append(rec)
        per_ind[rec.individual].append(rec.fitness)
        if progress:
            progress.update(best=rec.fitness)

    for i, genes in enumerate(population):
        g = tuple(float(x) for x in genes)
        for r in range(cfg.trials_per_individual):
            if (i, r) in reuse:
                records.append(reuse[(i, r)])
                per_ind[i].append(reuse[(i, r)].fitness)
                if progress:
                    progress.update(best=reuse[(i, r)].fitness)
                continue
            start, physics = cfg.trial_physics(r)
            j = jitter_for(cfg.seed, generation, i, start, cfg.jitter_xy_mm, cfg.jitter_heading_deg)
            key = (g, j, physics)
            if known is not None and key in known:
                log(known[key].repeated_as(generation, i, r))
                continue
            if known is not None and key in pending:
                pending[key].append((i, r))
                continue
            pending[key] = [(i, r)]
            tasks.append(EvalTask(len(tasks), generation, i, r, g, j, {"physics": physics} if physics else {}))
    tasks.sort(key=lambda t: str(t.extra.get("physics", "")))  # one stub restart per variant and worker
    for task, answer in pool.evaluate(tasks):
        rec = _record(task, answer)
        log(rec)
        key = (task.genes, task.jitter, str(task.extra.get("physics", "")))
        if known is not None and rec.end_reason != "error":
            known[key] = rec
        for i, r in pending.get(key, [])[1:]:
            log(rec.repeated_as(rec.generation, i, r))
    out = np.empty(len(population))
    for i, fits in per_ind.items():
        finite = [f for f in fits if math.isfinite(f)]
        out[i] = float(np.mean(finite)) if finite else float("nan")
    return out, records


def run_training(cfg: TrainConfig, out_dir: str | os.PathLike[str], *, resume: bool = False,
                 stream: IO[str] = sys.stderr, task_timeout_s: float = 300.0,
                 backend: str = "local", cluster_address: str | None = None,
                 given: Collection[str] | None = None, optimizer: Optimizer | None = None,
                 override_backend: bool = False) -> dict[str, Any]:
    """Run (or resume) the optimisation into ``out_dir``; returns the summary of the final evaluation.

    A new run loads its template before the folder is made (a bad template leaves nothing
    behind). A resumed run keeps the folder's stored settings and walks the folder's own copy
    of the template (``template.yaml``); the settings of ``cfg`` named in ``given`` (all when
    None) that differ from the stored ones are named in a warning. Resuming a finished run
    (checkpoint of the last generation and a report) runs nothing and returns the stored
    summary with ``finished_before: True``. A resume that asks for another optimizer than the
    run's (``cfg.optimizer``, when ``given`` names it or is None) is refused (``ResultsDirError``).

    A resume walks where the run walked (its stored :data:`BACKEND_KEYS`: own stubs, real servers
    with their count and executable, given servers; workers, engine) and with its stored final
    settings. One whose ``cfg`` names another back end (in ``given``) is refused
    (``ResultsDirError``) unless ``override_backend``: then the run goes on on ``cfg``'s back end,
    config.yaml stores it, and the report lists where each generation ran (``checkpoint.json``
    keeps that list under ``extra.backends``).

    ``optimizer``: the optimiser to drive (any :class:`~trainer.optimisers.registry.Optimizer`, fresh: no
    generation told); default :func:`~trainer.optimisers.registry.make_optimizer` of ``cfg`` (the one
    ``cfg.optimizer`` names, sized and seeded by ``cfg``). Its ``name`` must be the run's
    ``optimizer`` setting and it must ask ``population`` rows (``ValueError`` before anything is
    written): the run's config.yaml and checkpoint name the optimiser a resume restores. A resume
    continues the checkpointed optimiser; ``optimizer`` serves only a run stopped before its
    first checkpoint.
    """
    out = Path(out_dir)
    t_start = time.perf_counter()
    wall_before_s = 0.0
    if resume:
        results = ResultsDir.open_for_resume(out)
        try:
            stored = TrainConfig.from_dict(results.config["train"])
            check_resume_optimizer(out, stored, cfg, given)
            if results.optimizer is not None and results.optimizer.name != stored.optimizer:
                raise ResultsDirError(f"{out}: checkpoint.json holds a {results.optimizer.name} state but the "
                                      f"run's config.yaml says optimizer {stored.optimizer}")
            diffs = resume_differences(stored, cfg, given)
            if diffs:
                log.warning("resuming %s with its stored settings; ignored: %s", out, "; ".join(diffs))
            finished = finished_summary(results)
            if finished is not None:
                results.close()
                return finished
            requested = cfg
            cfg = stored
            if backend_differs(stored, requested, given):
                if not override_backend:
                    raise ResultsDirError(
                        f"{out}: the run walks on {stored.backend_text()}, this resume asks for "
                        f"{requested.backend_text()}: resume without back-end options to go on there, or add "
                        "--override-backend to continue on the new one")
                cfg = dataclasses.replace(stored, **requested.backend())
                cfg.check_backend()
                log.warning("resuming %s on %s instead of %s (--override-backend; the report says where each "
                            "generation ran)", out, cfg.backend_text(), stored.backend_text())
                results.update_config({**results.config, "train": cfg.to_dict()})
            template = load_resume_template(out, cfg, results)
        except BaseException:
            results.close()
            raise
        extra = (results.checkpoint_data or {}).get("extra") or {}
        wall_before_s = float(extra.get("wall_time_s", 0.0) or 0.0)
        done = results.optimizer.generation if results.optimizer is not None else 0
        backends = [str(b) for b in (extra.get("backends") or [])][:done]
        backends += [stored.backend_text()] * (done - len(backends))  # runs from before the list was kept
        before_text = stored.backend_text()
    else:
        backends = []
        before_text = cfg.backend_text()
        check_injected_optimizer(optimizer, cfg)
        template = load_template(cfg)
        results = ResultsDir.create(out, {"train": cfg.to_dict()})
    save_gait(template, out / "template.yaml")
    try:
        if results.optimizer is not None:
            opt = results.optimizer
        else:
            check_injected_optimizer(optimizer, cfg)
            opt = optimizer if optimizer is not None else make_optimizer(cfg)
    except BaseException:
        results.close()
        raise
    try:
        check_runnable(out, cfg, backend)
    except BaseException:
        results.close()
        raise
    specs = worker_specs(cfg, template, log_dir=str(out))
    total = cfg.generations * cfg.population * cfg.trials_per_individual
    progress = ProgressBar(total, stream, label="trials")
    progress.resume_at(opt.generation * cfg.population * cfg.trials_per_individual)
    from trainer.workers.cluster import make_pool  # the back end: the local WorkerPool or a DaskPool

    # Trials on stubs are deterministic: a repeated (genes, start) is not walked again.
    known: dict[TrialKey, EvaluationRecord] | None = None
    here = cfg.backend_text()
    if cfg.on_stubs and all(b.startswith(OWN_STUBS) for b in backends):  # a server's trials are no stub results
        known = {}
        for rec in results.evaluations():
            if rec.end_reason != "error" and rec.generation >= 0:
                start, physics = cfg.trial_physics(rec.repeat)
                j = jitter_for(cfg.seed, rec.generation, rec.individual, start, cfg.jitter_xy_mm,
                               cfg.jitter_heading_deg)
                known.setdefault((tuple(rec.genes), j, physics), rec)
    with results, make_pool(backend, specs, cluster_address, task_timeout_s) as pool:
        while not opt.done:
            population = opt.ask()
            gen = opt.generation
            # after a resume, the generation in progress may already have logged trials
            reuse = results.reusable_evaluations(gen, population) if resume else {}
            resume = False
            t_gen = time.perf_counter()
            fitness, recs = evaluate_generation(pool, population, gen, cfg, results, progress, reuse, known)
            stats = opt.tell(fitness)
            backends.append(here if not reuse or before_text == here
                            else f"{here} ({len(reuse)} trials logged before on {before_text})")
            results.write_checkpoint(opt, {"wall_time_s": wall_before_s + time.perf_counter() - t_start,
                                           "backends": backends})
            summary = summarize_generation(recs, gen)
            stream.write(("\n" if progress.is_tty else "") + format_generation_line(summary, cfg.generations)
                         + f"  {time.perf_counter() - t_gen:.1f} s\n")
            stream.flush()
            log.info("generation %d: best %.3f", gen + 1, stats.best_fitness)
        train_wall_s = wall_before_s + time.perf_counter() - t_start
        choice = final_evaluation(pool, opt, cfg, template, out, results.evaluations(), stream=stream)
    return write_reports(opt, cfg, template, out, choice, train_wall_s, total, backends=backends, final_backend=here)
