"""A training run's settings: :class:`TrainConfig` (every setting with its default and its check),
the template and stub-physics defaults, and what the settings give: the workers' specs
(:func:`worker_specs`, each with its :class:`~server_stub.config.StubSettings`) and the trial starts'
jitter (:func:`jitter_for`, derived from (seed, generation, individual, repeat) so that a resumed run
draws the same starts).
"""

from __future__ import annotations

import logging
import math
import os
import types
import typing
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from agent.gait.gait_file import Gait, gait_to_dict, load_gait, starter_gait_path, train_template_path
from server_stub.config import StubSettings, check_substep
from trainer.optimisers.ga import GAConfig
from trainer.optimisers.registry import OPTIMIZER_NAMES
from trainer.trials.trial_spec import TRIALS, trial_by_name
from trainer.workers.worker import ServerAddress, WorkerSpec
from trainer.workers.worker_spec import DEFAULT_ENGINE, ENGINES

log = logging.getLogger(__name__)

#: The starter gait shipped with the package: the template for posture, PD gains, ramp (gait sets, probes).
DEFAULT_TEMPLATE = starter_gait_path()
#: The starter gait with the gyro heading hold on (``agent/gait/train-template.yaml``): the
#: ``heading-hold`` controller, and the training template of runs before 2026-12-24.
TRAIN_TEMPLATE = train_template_path()
#: The own stubs' physics of a run that names none: ODE's contact law on MuJoCo's rows (normal and
#: friction rows, ``contact_law=ode``). It turns an open-loop walk as much as the real server does and,
#: unlike the calibrated model and ``fds``, keeps the deep-crouch quick shuffles that walk on the real
#: server, so the GA (open loop, the starter template) can find them (docs/training.md).
TRAINING_STUB_PHYSICS: tuple[str, ...] = ("contact_law=ode",)


#: runs of the optimiser ``tfswalk train`` makes by default on its own stubs (``trainer.runs.restarts``; on
#: servers one): a GA run settles in the basin its first generations find, and the best of three seeds by the
#: stub's own final pick walks faster on the real server than a single run (docs/training.md)
DEFAULT_RESTARTS = 3


@dataclass
class TrainConfig:
    """Everything a training run depends on (stored in the results folder's config.yaml)."""

    generations: int = 28
    population: int = 100
    seed: int = 1
    #: independent runs of the optimiser (seeds seed, seed + 1, ...); the best one's gait is kept
    #: (trainer.runs.restarts); None = :data:`DEFAULT_RESTARTS` on the own stubs, 1 on servers
    restarts: int | None = None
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
    def run_count(self) -> int:
        """Runs of the optimiser this config makes: ``restarts``, else :data:`DEFAULT_RESTARTS` on the
        own stubs and 1 on real or given servers."""
        if self.restarts is not None:
            return self.restarts
        return DEFAULT_RESTARTS if self.on_stubs else 1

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
_MINIMA: dict[str, float] = {"generations": 1, "population": 2, "restarts": 1, "repeats": 1, "final_repeats": 1,
                             "final_candidates": 1,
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
