"""Optimisers of the six TFS genes behind one ask/tell interface, chosen by name.

An :class:`Optimizer` proposes a population with :meth:`~Optimizer.ask` (``(n, 6)`` float64 genes
in Table I order: ``ch_deg, ck_deg, a_deg, b_deg, c_deg, omega``, omega in rad per cycle), is
told the fitness of every row with :meth:`~Optimizer.tell` (higher is better; NaN for a failed
evaluation) and keeps the best individual seen so far. Its whole state is a JSON-able dict
(:meth:`~Optimizer.state`, :meth:`~Optimizer.from_state`), so ``checkpoint.json`` can hold it and a
resumed run continues exactly. ``ask`` returns the same population until ``tell``: the next
population is drawn inside ``tell``, so a checkpoint written after ``tell`` holds the population
that the resumed run walks next.

Two optimisers:

``ga``
    The paper's genetic algorithm (:class:`trainer.optimisers.ga.GeneticAlgorithm`, unchanged: the same
    seed gives the same populations bit for bit).
``cmaes``
    CMA-ES from the ``cma`` package (N. Hansen's reference implementation), run in normalised
    coordinates: each gene scaled to [0, 1] over its Table I bounds, the initial mean the centre
    of the box, ``sigma0`` 0.3, the bounds kept by cma's ``bounds`` option (its default boundary
    transformation), population size = the run's population. cma minimises, so it is told
    ``-fitness``. Its normal draws come from a seeded :class:`numpy.random.Generator` of its own
    (cma's ``randn`` option), never numpy's global generator, and the strategy is stored pickled
    (base64) in the state, so a run is reproducible from ``--seed`` and resumes exactly. A
    checkpoint is thus a pickle: load only checkpoints you trust (your own runs).

:func:`make_optimizer` builds the optimiser a :class:`~trainer.runs.config.TrainConfig` names
(setting ``optimizer``); :func:`optimizer_from_state` restores one from a checkpoint.
A new optimiser is a class with the members of :class:`Optimizer` plus an entry in
``_BUILDERS`` and ``_CLASSES``.
"""

from __future__ import annotations

import base64
import logging
import math
import pickle
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, fields
from typing import TYPE_CHECKING, Any, ClassVar, Protocol, Self

import numpy as np

from trainer.optimisers.ga import (
    GENE_NAMES,
    TABLE_I_LOWER,
    TABLE_I_UPPER,
    GeneBounds,
    GenerationStats,
    GeneticAlgorithm,
    clean_fitness,
    progress_from_state,
    progress_state,
    record_generation,
)

if TYPE_CHECKING:
    from trainer.optimisers.ga import GAConfig


class OptimizerSettings(Protocol):
    """The training settings an optimiser is built from (``trainer.runs.config.TrainConfig`` has them;
    named here so that this module need not import the training loop that imports it)."""

    optimizer: str
    population: int
    generations: int
    seed: int
    elite_count: int
    crossover_fraction: float
    mutation_rate: float
    scaling: str

    def ga_config(self) -> GAConfig: ...

__all__ = [
    "OPTIMIZER_NAMES",
    "CMAESConfig",
    "CMAESOptimizer",
    "Optimizer",
    "OptimizerStateError",
    "make_optimizer",
    "optimizer_class",
    "optimizer_from_state",
]

log = logging.getLogger(__name__)


class OptimizerStateError(ValueError):
    """An unknown optimiser name, a tell that does not fit the ask, or a bad checkpoint state."""


class Optimizer(Protocol):
    """What :func:`trainer.runs.training.run_training` needs of an optimiser (see the module docstring)."""

    #: The name ``tfswalk train --optimizer`` and the checkpoint use.
    name: ClassVar[str]
    #: 0-based index of the population :meth:`ask` returns (= generations told so far).
    generation: int
    #: One entry per generation told.
    history: list[GenerationStats]
    #: Best fitness told so far (``-inf`` before the first finite one), its genes and generation.
    best_fitness: float
    best_genes: np.ndarray | None
    best_generation: int

    @property
    def done(self) -> bool:
        """Whether every generation of the budget has been told."""
        ...

    def ask(self) -> np.ndarray:
        """The current population, ``(n, 6)`` float64 genes within Table I (a copy; the same until tell)."""
        ...

    def tell(self, fitness: Sequence[float] | np.ndarray) -> GenerationStats:
        """Fitness of every row of :meth:`ask` (higher is better, NaN = failed); draws the next population."""
        ...

    def state(self) -> dict[str, Any]:
        """The whole state as a JSON-able dict (for ``checkpoint.json``)."""
        ...

    @classmethod
    def from_state(cls, state: dict[str, Any]) -> Self:
        """The optimiser :meth:`state` was taken from, continuing exactly."""
        ...


# ------------------------------------------------------------------------------------ the GA


# ------------------------------------------------------------------------------------ CMA-ES


@dataclass(frozen=True)
class CMAESConfig(GeneBounds):
    """Every constant of the CMA-ES run (in normalised coordinates: each gene scaled to [0, 1])."""

    population_size: int = 100
    generations: int = 28
    seed: int = 1
    sigma0: float = 0.3
    lower: tuple[float, ...] = TABLE_I_LOWER
    upper: tuple[float, ...] = TABLE_I_UPPER
    gene_names: tuple[str, ...] = GENE_NAMES

    def __post_init__(self) -> None:
        self._normalise_bounds(OptimizerStateError, strict=True)
        if self.population_size < 2:
            raise OptimizerStateError(f"population_size must be >= 2, got {self.population_size!r}")
        if self.generations < 1:
            raise OptimizerStateError(f"generations must be >= 1, got {self.generations!r}")
        if not (math.isfinite(self.sigma0) and 0.0 < self.sigma0 <= 1.0):
            raise OptimizerStateError(f"sigma0 must be in (0, 1], got {self.sigma0!r}")

    def to_genes(self, normalised: np.ndarray) -> np.ndarray:
        """Genes of points in [0, 1]^n (clipped to the bounds against float noise)."""
        genes = self.lower_array + np.asarray(normalised, dtype=np.float64) * self.span_array
        return np.clip(genes, self.lower_array, self.upper_array)

    def to_normalised(self, genes: np.ndarray) -> np.ndarray:
        return (np.asarray(genes, dtype=np.float64) - self.lower_array) / self.span_array

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        for key in ("lower", "upper", "gene_names"):
            data[key] = list(data[key])
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> CMAESConfig:
        unknown = set(data) - set(cls.__dataclass_fields__)
        if unknown:
            raise OptimizerStateError(f"unknown CMA-ES config keys: {sorted(unknown)}")
        values: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in data.items()}
        return cls(**values)


class _GaussianDraws:
    """cma's ``randn`` option: ``randn(rows, cols)`` standard normal draws from an own seeded
    generator (pickled with the strategy, so a resumed run draws what an uninterrupted one does)."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.Generator(np.random.PCG64(seed))

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


def _cma_module() -> Any:
    try:
        import cma
    except ImportError as exc:  # a dependency of the project; say so if it is missing
        raise OptimizerStateError("the cmaes optimizer needs the cma package: pip install 'cma>=3.3'") from exc
    return cma


def _clean_for_minimising(fitness: np.ndarray) -> np.ndarray:
    """``-fitness`` for cma; a non-finite fitness counts as the worst finite one (all non-finite: zeros)."""
    return -clean_fitness(fitness)


@dataclass
class CMAESOptimizer:
    """CMA-ES (the ``cma`` package) in normalised coordinates as an :class:`Optimizer` (module docstring)."""

    name: ClassVar[str] = "cmaes"

    cfg: CMAESConfig
    es: Any = None  # cma.CMAEvolutionStrategy
    solutions: list[np.ndarray] | None = None  # the normalised points of the current population, as cma gave them
    generation: int = 0
    history: list[GenerationStats] = field(default_factory=list)
    best_fitness: float = -math.inf
    best_genes: np.ndarray | None = None
    best_generation: int = -1
    last_fitness: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.es is None:
            cma = _cma_module()
            opts = {"bounds": [0.0, 1.0], "popsize": self.cfg.population_size,
                    "randn": _GaussianDraws(self.cfg.seed), "seed": math.nan,  # nan: cma leaves np.random alone
                    "verbose": -9, "verb_disp": 0, "verb_log": 0}
            self.es = cma.CMAEvolutionStrategy(np.full(self.cfg.n_genes, 0.5), self.cfg.sigma0, opts)
        if self.solutions is None and not self.done:
            self.solutions = [np.asarray(x, dtype=np.float64) for x in self.es.ask()]

    @property
    def done(self) -> bool:
        return self.generation >= self.cfg.generations

    @property
    def population(self) -> np.ndarray:
        """Genes of the current population (empty when done)."""
        if not self.solutions:
            return np.empty((0, self.cfg.n_genes))
        return self.cfg.to_genes(np.vstack(self.solutions))

    def ask(self) -> np.ndarray:
        if self.done:
            raise OptimizerStateError(f"CMA-ES has finished its {self.cfg.generations} generations")
        return self.population

    def tell(self, fitness: Sequence[float] | np.ndarray) -> GenerationStats:
        if self.done or self.solutions is None:
            raise OptimizerStateError("tell() after the last generation")
        population = self.population
        f = np.asarray(fitness, dtype=np.float64)
        if f.shape != (population.shape[0],):
            raise OptimizerStateError(f"expected {population.shape[0]} fitness values, got shape {f.shape}")
        stats = record_generation(self, population, f)
        self.es.tell(self.solutions, _clean_for_minimising(f).tolist())
        self.last_fitness = f.copy()
        self.generation += 1
        self.solutions = None if self.done else [np.asarray(x, dtype=np.float64) for x in self.es.ask()]
        return stats

    # ------------------------------------------------------------ serialisation
    def state(self) -> dict[str, Any]:
        cma = _cma_module()
        blob = pickle.dumps({"es": self.es, "solutions": self.solutions}, protocol=pickle.HIGHEST_PROTOCOL)
        return {
            "config": self.cfg.to_dict(),
            "generation": self.generation,
            "population": self.population.tolist(),  # for a reader; the pickle is what resumes
            "sigma": float(self.es.sigma),
            "mean_genes": self.cfg.to_genes(np.asarray(self.es.mean)).tolist(),
            **progress_state(self),
            "cma_version": str(cma.__version__),
            "cma_pickle_b64": base64.b64encode(blob).decode("ascii"),
        }

    @classmethod
    def from_state(cls, state: dict[str, Any]) -> CMAESOptimizer:
        cma = _cma_module()
        try:
            cfg = CMAESConfig.from_dict(state["config"])
            if state.get("cma_version") != str(cma.__version__):
                log.warning("the checkpoint's CMA-ES was pickled by cma %s, this is cma %s: the resumed run may "
                            "differ from an uninterrupted one", state.get("cma_version"), cma.__version__)
            blob = pickle.loads(base64.b64decode(state["cma_pickle_b64"], validate=True))
            solutions = blob["solutions"]
            _rehash_solution_dicts(blob["es"])
            opt = cls(cfg=cfg, es=blob["es"],
                      solutions=None if solutions is None else [np.asarray(x, dtype=np.float64) for x in solutions],
                      generation=int(state["generation"]), **progress_from_state(state))
        except OptimizerStateError:
            raise
        except Exception as exc:  # a damaged pickle raises almost anything
            raise OptimizerStateError(f"bad CMA-ES state: {exc!r}") from exc
        if not opt.done and (opt.solutions is None or len(opt.solutions) != cfg.population_size):
            raise OptimizerStateError("bad CMA-ES state: the current population does not match the population size")
        return opt


# ------------------------------------------------------------------------------------ by name


def _build_ga(cfg: OptimizerSettings) -> Optimizer:
    return GeneticAlgorithm(cfg.ga_config(), np.random.default_rng(cfg.seed))


#: TrainConfig settings of the GA's operators only (CMA-ES has its own constants: CMAESConfig).
_GA_ONLY_SETTINGS: tuple[str, ...] = ("elite_count", "crossover_fraction", "mutation_rate", "scaling")


def _build_cmaes(cfg: OptimizerSettings) -> Optimizer:
    defaults = {f.name: f.default for f in fields(type(cfg))}  # type: ignore[arg-type]  # a dataclass
    changed = [k for k in _GA_ONLY_SETTINGS if getattr(cfg, k) != defaults[k]]
    if changed:
        log.warning("CMA-ES ignores the GA's settings %s", ", ".join(changed))
    return CMAESOptimizer(CMAESConfig(population_size=cfg.population, generations=cfg.generations, seed=cfg.seed))


_BUILDERS: dict[str, Any] = {"ga": _build_ga, "cmaes": _build_cmaes}
_CLASSES: dict[str, type[Any]] = {"ga": GeneticAlgorithm, "cmaes": CMAESOptimizer}

#: The names ``tfswalk train --optimizer`` takes (``ga`` = the paper's, the default).
OPTIMIZER_NAMES: tuple[str, ...] = tuple(_BUILDERS)


def optimizer_class(name: str) -> type[Optimizer]:
    """The class of the optimiser called ``name`` (``OptimizerStateError`` for an unknown name)."""
    try:
        return _CLASSES[name]
    except (KeyError, TypeError):
        raise OptimizerStateError(f"unknown optimizer {name!r} (known: {', '.join(OPTIMIZER_NAMES)})") from None


def make_optimizer(cfg: OptimizerSettings) -> Optimizer:
    """A fresh optimiser for a training run: the one ``cfg.optimizer`` names, sized and seeded by ``cfg``."""
    optimizer_class(cfg.optimizer)  # the error for an unknown name
    return _BUILDERS[cfg.optimizer](cfg)


def optimizer_from_state(name: str, state: dict[str, Any]) -> Optimizer:
    """The optimiser called ``name`` restored from its :meth:`Optimizer.state`."""
    return optimizer_class(name).from_state(state)


def _rehash_solution_dicts(es: Any) -> None:
    """Re-key cma's solution dictionaries after unpickling, in place.

    cma keys the solutions it sent (``es.sent_solutions``, a ``SolutionDict``) by
    ``hash(x.tobytes())``, and Python salts bytes hashes per process. Unpickled in another
    process (a resumed run), the stored keys no longer match the solutions told back: cma then
    takes them for injected solutions and updates differently, and the resumed run leaves the
    uninterrupted one. Each entry is re-keyed from the solution it was stored under.
    """
    from cma.utilities.utils import SolutionDict

    for value in vars(es).values():
        if not isinstance(value, SolutionDict):
            continue
        unhashed = dict(value._unhashed_keys)

        def new_key(old: Any, d: SolutionDict = value, unhashed: dict[Any, Any] = unhashed) -> Any:
            return d.key(unhashed[old]) if old in unhashed else old

        value.data = {new_key(k): v for k, v in value.data.items()}
        value.data_with_same_key = {new_key(k): v for k, v in value.data_with_same_key.items()}
        value._unhashed_keys = {new_key(k): x for k, x in unhashed.items()}
