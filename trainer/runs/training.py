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
import types
import typing
from collections.abc import Collection, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np

from agent.gait.gait_file import Gait, gait_to_dict, load_gait, save_gait, starter_gait_path, train_template_path
from server_stub.config import StubSettings, check_substep
from trainer.runs.checkpoint import EvaluationRecord, ResultsDir, ResultsDirError
from trainer.trials.fitness import TrialResult
from trainer.optimisers.ga import GAConfig
from trainer.optimisers.registry import OPTIMIZER_NAMES, Optimizer, make_optimizer
from trainer.workers.pool import WorkerPool
from trainer.runs.report import (
    ProgressBar,
    format_generation_line,
    plot_fitness_history,
    summarize_generation,
    text_report,
)
from trainer.trials.trial_spec import TRIALS, trial_by_name
from trainer.workers.worker import EvalTask, ServerAddress, WorkerSpec
from trainer.workers.answer import TaskAnswer
from trainer.workers.worker_spec import DEFAULT_ENGINE, ENGINES

log = logging.getLogger(__name__)

#: The starter gait shipped with the package: the template for posture, PD gains, ramp (gait sets, probes).
DEFAULT_TEMPLATE = starter_gait_path()
#: The starter gait with the gyro heading hold on (``agent/gait/train-template.yaml``): the
#: ``heading-hold`` controller, and the training template of runs before 2026-12-24.
TRAIN_TEMPLATE = train_template_path()
#: The own stubs' physics of a run that names none: ODE's friction rows (force-dependent slip) on
#: the calibrated model. With them the stub turns an open-loop walk as much as the real server does,
#: so the GA (open loop, the starter template) has to find gaits that walk straight; its picks walk
#: on the real server without falling for every robot type (docs/calibration.md).
TRAINING_STUB_PHYSICS: tuple[str, ...] = ("contact_law=fds",)


@dataclass
class TrainConfig:
    """Everything a training run depends on (stored in the results folder's config.yaml)."""

    generations: int = 28
    population: int = 100
    seed: int = 1
    optimizer: str = "ga"  # trainer.optimisers.registry: 'ga' (the paper's) or 'cmaes'
    trial: str = "paper"
    trial_duration_s: float | None = None  # None = the trial's own (77 s paper, 20 s run)
    repeats: int = 1
    jitter_xy_mm: float = 5.0
    jitter_heading_deg: float = 0.5
    final_repeats: int = 10
    #: the final re-evaluation walks this many gaits (the optimiser's best and the best others of the
    #: last generation) from the final_repeats starts and keeps the best mean (1 = the optimiser's best)
    final_candidates: int = 10
    workers: int | None = None  # None = one per core (own stubs) / one per server
    #: given servers (``--server HOST:AGENTPORT:MONITORPORT``), one worker each
    servers: list[str] = field(default_factory=list)
    #: real rcssserver3d servers the trainer starts itself (``--real-servers N``), one worker each;
    #: 0 = none (own stubs or given servers)
    real_servers: int = 0
    #: the rcssserver3d executable of ``real_servers`` (an absolute path)
    rcssserver3d: str | None = None
    template: str | None = None
    elite_count: int = 2
    crossover_fraction: float = 0.8
    mutation_rate: float = 0.06
    scaling: str = "shift"
    robot_type: int = 0
    stub_timestep_s: float | None = None  # MuJoCo step of the own stubs; None = the stub's default (20 ms)
    #: physics settings of the own stubs ("K=V" of server_stub.physics.params.PhysicsParams, as
    #: ``tfswalk stub --physics``); None = :data:`TRAINING_STUB_PHYSICS`, empty = the calibrated model
    stub_physics: list[str] | None = None
    #: robustness: each trial is walked under the run's own stub physics and again under each of these stub
    #: physics variants ("K=V;K=V" of server_stub.physics.params.PhysicsParams); the fitness is the mean
    physics_variants: list[str] = field(default_factory=list)
    #: how the own stubs' trials run: 'inprocess' (in each worker process, bit for bit the socket trial,
    #: faster: docs/benchmarks.md) or 'socket' (a stub process per worker); servers are always socket
    engine: str = DEFAULT_ENGINE

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrainConfig:
        """A config from a mapping (a config.yaml); unknown keys and values of the wrong type raise ``ValueError``.

        Each value is checked against its field's annotation: ``int`` takes an int (not a bool),
        ``float`` an int or a float, ``str`` a string, ``list[str]`` a list of strings, and an
        ``X | None`` field also takes None.
        """
        known = set(cls.__dataclass_fields__)
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"unknown training settings: {', '.join(unknown)} (known: {', '.join(sorted(known))})")
        hints = typing.get_type_hints(cls)
        for key, value in data.items():
            if not _fits(value, hints[key]):
                raise ValueError(f"setting {key!r} must be {_type_text(hints[key])}, got {value!r}")
        cfg = cls(**data)
        cfg.check_ranges()
        cfg.check_stub_timestep()
        cfg.check_physics_variants()
        cfg.check_backend()
        return cfg

    def check_backend(self) -> None:
        """``ValueError`` unless the trials run on one back end: own stubs, ``real_servers`` started
        from ``rcssserver3d``, or given ``servers``."""
        if self.real_servers and self.servers:
            raise ValueError("real_servers starts its own servers: it cannot go with servers")
        if self.real_servers and self.rcssserver3d is None:
            raise ValueError("real_servers needs the rcssserver3d executable (setting 'rcssserver3d')")
        if self.real_servers and self.stub_timestep_s is not None:
            raise ValueError("stub_timestep_s sets the trainer's own stubs: it cannot go with real_servers")
        if self.stub_physics and (self.real_servers or self.servers):
            raise ValueError("stub_physics sets the trainer's own stubs: it cannot go with servers")
        if self.real_servers and self.physics_variants:
            raise ValueError("physics_variants vary the trainer's own stubs: they cannot go with real_servers")

    @property
    def on_stubs(self) -> bool:
        """Whether the trials walk the trainer's own stubs (deterministic), not real or given servers."""
        return not self.servers and not self.real_servers

    def backend(self) -> dict[str, Any]:
        """The settings that say where the trials run (:data:`BACKEND_KEYS`)."""
        return {k: getattr(self, k) for k in BACKEND_KEYS}

    def backend_text(self) -> str:
        """Where the trials run, in words: ``"2 real rcssserver3d servers (/opt/bin/rcssserver3d)"``."""
        if self.real_servers:
            return (f"{self.real_servers} real rcssserver3d server{'s' if self.real_servers != 1 else ''} "
                    f"({self.rcssserver3d})")
        if self.servers:
            return f"given server{'s' if len(self.servers) != 1 else ''} {', '.join(self.servers)}"
        workers = self.workers or default_workers()
        return f"{OWN_STUBS} ({self.engine}, {workers} worker{'s' if workers != 1 else ''})"

    @property
    def own_stub_physics(self) -> list[str]:
        """The physics settings the own stubs walk with (``stub_physics``, else the training default)."""
        return list(TRAINING_STUB_PHYSICS) if self.stub_physics is None else list(self.stub_physics)

    def check_physics_variants(self) -> None:
        """``ValueError`` for a bad ``stub_physics`` setting or physics variant, or for variants with
        servers (their physics is their own)."""
        from server_stub.physics.params import parse_physics_overrides, physics_variant_items

        parse_physics_overrides(self.own_stub_physics)
        for variant in self.physics_variants:
            try:
                physics_variant_items(variant)
            except ValueError as exc:
                raise ValueError(f"setting 'physics_variants': {exc}") from None
        if self.physics_variants and self.servers:
            raise ValueError("physics_variants vary the trainer's own stubs: they cannot go with servers")

    @property
    def trials_per_individual(self) -> int:
        """``repeats`` starts, each walked under the run's own stub physics and every physics variant."""
        return self.repeats * (1 + len(self.physics_variants))

    def trial_physics(self, trial: int) -> tuple[int, str]:
        """Trial ``trial`` of an individual (0 .. trials_per_individual - 1) -> (its start's repeat
        index, its physics variant; "" = the calibrated model). Variants share the starts."""
        per_start = 1 + len(self.physics_variants)
        v = trial % per_start
        return trial // per_start, ("" if v == 0 else self.physics_variants[v - 1])

    def check_ranges(self) -> None:
        """``ValueError`` naming the setting (as in config.yaml) whose value is out of range."""
        for key, low in _MINIMA.items():
            value = getattr(self, key)
            if value is not None and value < low:
                raise ValueError(f"setting {key!r} must be >= {low}, got {value!r}")
        for key in ("crossover_fraction", "mutation_rate"):
            if not 0.0 <= getattr(self, key) <= 1.0:
                raise ValueError(f"setting {key!r} must be in [0, 1], got {getattr(self, key)!r}")
        if self.trial_duration_s is not None and not (math.isfinite(self.trial_duration_s)
                                                      and self.trial_duration_s > 0):
            raise ValueError(f"setting 'trial_duration_s' must be > 0 s, got {self.trial_duration_s!r}")
        if self.optimizer not in OPTIMIZER_NAMES:
            raise ValueError(f"setting 'optimizer' must be one of {', '.join(OPTIMIZER_NAMES)}, "
                             f"got {self.optimizer!r}")
        if self.engine not in ENGINES:
            raise ValueError(f"setting 'engine' must be one of {', '.join(ENGINES)}, got {self.engine!r}")
        if self.trial not in TRIALS:
            raise ValueError(f"setting 'trial' must be one of {', '.join(sorted(TRIALS))}, got {self.trial!r}")
        if self.scaling not in ("shift", "rank"):
            raise ValueError(f"setting 'scaling' must be 'shift' or 'rank', got {self.scaling!r}")
        if not 0 <= self.robot_type <= 4:
            raise ValueError(f"setting 'robot_type' must be in 0..4, got {self.robot_type!r}")

    def check_stub_timestep(self) -> None:
        """``ValueError`` unless ``stub_timestep_s`` is None or, for own stubs, a step the stub takes."""
        step = self.stub_timestep_s
        if step is None:
            return
        if self.servers:
            raise ValueError("stub_timestep_s sets the trainer's own stubs: it cannot go with servers")
        check_substep(step, "stub_timestep_s")

    def ga_config(self) -> GAConfig:
        return GAConfig(population_size=self.population, generations=self.generations,
                        crossover_fraction=self.crossover_fraction, mutation_rate=self.mutation_rate,
                        elite_count=min(self.elite_count, self.population), scaling=self.scaling,
                        repeats=self.trials_per_individual)

    def result_affecting(self) -> dict[str, Any]:
        """The settings a resume keeps from the run and names when typed otherwise (the back end,
        :data:`BACKEND_KEYS`, is checked on its own: :func:`backend_differs`)."""
        d = self.to_dict()
        for k in BACKEND_KEYS:
            d.pop(k)
        return d


#: How :meth:`TrainConfig.backend_text` of a run on the trainer's own stubs begins.
OWN_STUBS = "own stubs"
#: The settings that say where a run's trials run (a resume keeps them unless told ``override_backend``).
BACKEND_KEYS: tuple[str, ...] = ("real_servers", "rcssserver3d", "servers", "workers", "engine")


#: Lowest value of each numeric setting (``TrainConfig.check_ranges``).
_MINIMA: dict[str, float] = {"generations": 1, "population": 2, "repeats": 1, "final_repeats": 1, "final_candidates": 1,
                             "workers": 1, "real_servers": 0,
                             "elite_count": 0, "jitter_xy_mm": 0.0, "jitter_heading_deg": 0.0}


def _fits(value: Any, hint: Any) -> bool:
    """Whether a config value (from YAML) has the annotated type (see ``TrainConfig.from_dict``)."""
    args = typing.get_args(hint)
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        return any(_fits(value, a) for a in args)
    if hint is type(None):
        return value is None
    if typing.get_origin(hint) is list:
        return isinstance(value, list) and all(_fits(v, args[0]) for v in value)
    if hint is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if hint is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, hint)


def _type_text(hint: Any) -> str:
    """``float | None`` -> 'a number or None' (for error messages)."""
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        return " or ".join(_type_text(a) for a in typing.get_args(hint))
    if hint is type(None):
        return "None"
    if typing.get_origin(hint) is list:
        return f"a list of {_type_text(typing.get_args(hint)[0]).removeprefix('a ').removeprefix('an ')}s"
    name = _TYPE_WORDS.get(hint, getattr(hint, "__name__", str(hint)))
    return f"{'an' if name[0] in 'aeiou' else 'a'} {name}"


_TYPE_WORDS: dict[Any, str] = {int: "integer", float: "number", str: "string", bool: "boolean"}


def jitter_for(seed: int, generation: int, individual: int, repeat: int, xy_mm: float,
               heading_deg: float) -> tuple[float, float, float]:
    """Start offset (dx_m, dy_m, dheading_deg) of one trial; repeat 0 is the unjittered start."""
    if repeat == 0:
        return (0.0, 0.0, 0.0)
    rng = np.random.default_rng([seed, generation, individual, repeat])
    dx, dy = rng.uniform(-xy_mm, xy_mm, size=2) / 1000.0
    return (float(dx), float(dy), float(rng.uniform(-heading_deg, heading_deg)))


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1))


def worker_specs(cfg: TrainConfig, template: Gait, log_dir: str | None = None) -> list[WorkerSpec]:
    trial = trial_by_name(cfg.trial)
    if cfg.trial_duration_s is not None:
        trial = trial.with_duration(cfg.trial_duration_s)
    tdict = gait_to_dict(template)
    if cfg.servers:
        addresses = [ServerAddress.parse(s) for s in cfg.servers]
        return [WorkerSpec(trial=trial, gait_template=tdict, server=a, robot_type=cfg.robot_type, log_dir=log_dir)
                for a in addresses]
    if cfg.real_servers:
        return [WorkerSpec(trial=trial, gait_template=tdict, rcssserver3d=cfg.rcssserver3d, robot_type=cfg.robot_type,
                           log_dir=log_dir) for _ in range(cfg.real_servers)]
    n = cfg.workers or default_workers()
    return [WorkerSpec(trial=trial, gait_template=tdict, robot_type=cfg.robot_type, log_dir=log_dir,
                       stub=stub_settings(cfg.stub_timestep_s, cfg.own_stub_physics), engine=cfg.engine)
            for _ in range(n)]


def stub_settings(timestep_s: float | None = None, physics: Sequence[str] = ()) -> StubSettings:
    """The settings of a trainer's own stubs: no See (the walk never looks; the same results, less work
    per cycle), the MuJoCo step if given, each ``physics`` setting (``K=V``)."""
    return StubSettings(timestep_s=timestep_s, physics=tuple(physics))


def load_template(cfg: TrainConfig) -> Gait:
    """The run's template: ``cfg.template``, else the open-loop starter gait (the paper's gait)."""
    return load_gait(cfg.template or DEFAULT_TEMPLATE)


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
    scores = [_mean_of(w) for w in walks]
    scores = [-math.inf if math.isnan(x) else x for x in scores]
    falls = [sum(x.fell for x in w) for w in walks]
    return max(range(len(walks)), key=lambda i: (scores[i] > -math.inf, -falls[i], scores[i], -i))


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
