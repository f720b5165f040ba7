"""The paper's genetic algorithm (section IV), pure and seeded.

Every random draw comes from an injected :class:`numpy.random.Generator`, so a seed makes a
run reproducible, and the generator's state is part of the checkpoint.

The paper used MATLAB's GA toolbox options by name: uniform creation within bounds, the
*scattered* crossover, the *uniform* mutation (rate 0.06), *roulette* selection,
"reproduction rate" (crossover fraction) 0.8, population 100, 28 generations, "elitism".
One generation here is built exactly like MATLAB's ``ga`` builds it:

1. ``elite_count`` best individuals are copied unchanged (default 2: the ``EliteCount``
   default of MATLAB's toolbox of the paper's time; current MATLAB uses
   ``ceil(0.05 * population)`` = 5; the paper says only "elitism").
2. ``n_x = round(crossover_fraction * (population - elite_count))`` crossover children
   (78 for the defaults) and ``n_m = population - elite_count - n_x`` mutation children (20).
3. ``2 * n_x + n_m`` parents are drawn with replacement by ONE roulette-wheel selection;
   crossover child i = scattered crossover of parents 2i and 2i+1, mutation child j = a
   uniform-mutated copy of parent ``2 * n_x + j``.
4. New population = elites, crossover children, mutation children (in that order).

Roulette selection needs non-negative weights but walking fitness can be negative, so
``scaling='shift'`` (default) uses ``fitness - min(fitness) + epsilon`` (the worst individual
is then almost never picked; all-equal fitness gives uniform picks). ``scaling='rank'``
uses MATLAB's default ``fitscalingrank`` weights ``1/sqrt(rank)`` (rank 1 = best), which the
paper's runs may well have used since it is MATLAB's default scaling. Non-finite fitness
(failed evaluations) counts as the worst finite value and never becomes an elite.

Genes are float64 in Table I order: ``ch_deg, ck_deg, a_deg, b_deg, c_deg, omega``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, ClassVar, Protocol

import numpy as np

from agent.gait.gait_file import GENE_NAMES as GAIT_GENE_NAMES
from agent.gait.gait_file import PAPER_BOUNDS

__all__ = [
    "GENE_NAMES",
    "TABLE_I_LOWER",
    "TABLE_I_UPPER",
    "GAConfig",
    "GAStateError",
    "GenerationStats",
    "GeneticAlgorithm",
    "generation_sizes",
    "initial_population",
    "jittered_starts",
    "next_generation",
    "roulette_select",
    "scattered_crossover",
    "selection_weights",
    "spawn_generators",
    "uniform_mutation",
]

#: Gene order (Table I): hip offset, knee offset, hip upper/lower amplitude, knee amplitude (deg), omega.
GENE_NAMES: tuple[str, ...] = GAIT_GENE_NAMES
#: Table I lower bounds.
TABLE_I_LOWER: tuple[float, ...] = tuple(PAPER_BOUNDS[n][0] for n in GENE_NAMES)
#: Table I upper bounds.
TABLE_I_UPPER: tuple[float, ...] = tuple(PAPER_BOUNDS[n][1] for n in GENE_NAMES)


class GAStateError(ValueError):
    """Inconsistent GA input/state (wrong shapes, tell before ask, bad checkpoint data)."""


class GeneBounds:
    """Gene bounds of an optimiser config (fields ``lower``, ``upper``, ``gene_names``): checks and arrays."""

    lower: tuple[float, ...]
    upper: tuple[float, ...]
    gene_names: tuple[str, ...]

    def _normalise_bounds(self, error: type[Exception], strict: bool) -> None:
        """Coerce the bounds to float tuples and check them; ``strict``: every lower < upper (else <=)."""
        object.__setattr__(self, "lower", tuple(float(v) for v in self.lower))
        object.__setattr__(self, "upper", tuple(float(v) for v in self.upper))
        object.__setattr__(self, "gene_names", tuple(self.gene_names))
        n = len(self.lower)
        if n == 0 or len(self.upper) != n or len(self.gene_names) != n:
            raise error("lower, upper and gene_names must have the same non-zero length")
        ok = (lo < hi if strict else lo <= hi for lo, hi in zip(self.lower, self.upper, strict=True))
        if not all(ok):
            raise error(f"every lower bound must be {'<' if strict else '<='} its upper bound: "
                        f"{self.lower} / {self.upper}")

    @property
    def n_genes(self) -> int:
        return len(self.lower)

    @property
    def lower_array(self) -> np.ndarray:
        return np.asarray(self.lower, dtype=np.float64)

    @property
    def upper_array(self) -> np.ndarray:
        return np.asarray(self.upper, dtype=np.float64)

    @property
    def span_array(self) -> np.ndarray:
        return self.upper_array - self.lower_array


@dataclass(frozen=True)
class GAConfig(GeneBounds):
    """Every constant of the GA (defaults = the paper)."""

    population_size: int = 100
    generations: int = 28
    lower: tuple[float, ...] = TABLE_I_LOWER
    upper: tuple[float, ...] = TABLE_I_UPPER
    gene_names: tuple[str, ...] = GENE_NAMES
    crossover_fraction: float = 0.8
    mutation_rate: float = 0.06
    elite_count: int = 2
    selection: str = "roulette"
    scaling: str = "shift"  # 'shift' (fitness - min + epsilon) or 'rank' (MATLAB fitscalingrank)
    shift_epsilon: float = 1e-6
    repeats: int = 1  # trials per individual; fitness = their mean (the evaluator runs them)

    def __post_init__(self) -> None:
        self._normalise_bounds(GAStateError, strict=False)
        if self.population_size < 1:
            raise GAStateError(f"population_size must be >= 1, got {self.population_size!r}")
        if self.generations < 1:
            raise GAStateError(f"generations must be >= 1, got {self.generations!r}")
        if not 0 <= self.elite_count <= self.population_size:
            raise GAStateError(f"elite_count must be in 0..population_size ({self.population_size}), "
                               f"got {self.elite_count!r}")
        for name in ("crossover_fraction", "mutation_rate"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise GAStateError(f"{name} must be in [0, 1], got {getattr(self, name)!r}")
        if self.selection != "roulette":
            raise GAStateError(f"unknown selection {self.selection!r} (only 'roulette')")
        if self.scaling not in ("shift", "rank"):
            raise GAStateError(f"unknown scaling {self.scaling!r} ('shift' or 'rank')")
        if self.repeats < 1:
            raise GAStateError("repeats must be >= 1")

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        for key in ("lower", "upper", "gene_names"):
            data[key] = list(data[key])
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> GAConfig:
        known = set(cls.__dataclass_fields__)
        unknown = set(data) - known
        if unknown:
            raise GAStateError(f"unknown GA config keys: {sorted(unknown)}")
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in data.items()})


def _round_half_away(x: float) -> int:
    return int(math.floor(x + 0.5)) if x >= 0 else -int(math.floor(-x + 0.5))


def generation_sizes(cfg: GAConfig) -> tuple[int, int, int]:
    """(elites, crossover children, mutation children) of one generation (MATLAB's split)."""
    rest = cfg.population_size - cfg.elite_count
    n_x = _round_half_away(cfg.crossover_fraction * rest)
    return cfg.elite_count, n_x, rest - n_x


def initial_population(cfg: GAConfig, rng: np.random.Generator) -> np.ndarray:
    """(population, genes) array drawn uniformly within the bounds."""
    return rng.uniform(cfg.lower_array, cfg.upper_array, size=(cfg.population_size, cfg.n_genes))


def scattered_crossover(parent1: np.ndarray, parent2: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One child: a random binary mask; gene from ``parent1`` where the mask is 1, else ``parent2``."""
    p1 = np.asarray(parent1, dtype=np.float64)
    p2 = np.asarray(parent2, dtype=np.float64)
    if p1.shape != p2.shape:
        raise GAStateError(f"parents differ in shape: {p1.shape} vs {p2.shape}")
    mask = rng.random(p1.shape) < 0.5
    return np.where(mask, p1, p2)


def uniform_mutation(genes: np.ndarray, cfg: GAConfig, rng: np.random.Generator) -> np.ndarray:
    """Copy of ``genes`` where each gene, with probability ``mutation_rate``, is replaced by a
    uniform draw within its bounds."""
    child = np.array(genes, dtype=np.float64, copy=True)
    mask = rng.random(child.shape) < cfg.mutation_rate
    draws = rng.uniform(cfg.lower_array, cfg.upper_array, size=child.shape)
    child[mask] = draws[mask]
    return child


def clean_fitness(fitness: np.ndarray) -> np.ndarray:
    """A copy in which a non-finite fitness counts as the worst finite one (all non-finite: zeros)."""
    f = np.asarray(fitness, dtype=np.float64).copy()
    bad = ~np.isfinite(f)
    if bad.all():
        return np.zeros_like(f)
    if bad.any():
        f[bad] = f[~bad].min()
    return f


def selection_weights(fitness: Sequence[float] | np.ndarray, scaling: str = "shift",
                      epsilon: float = 1e-6) -> np.ndarray:
    """Roulette weights (sum 1) of each individual; see the module docstring for the scalings."""
    f = clean_fitness(np.asarray(fitness, dtype=np.float64))
    if f.size == 0:
        raise GAStateError("no fitness values")
    if scaling == "shift":
        w = f - f.min() + epsilon
    elif scaling == "rank":
        order = np.argsort(-f, kind="stable")
        ranks = np.empty(f.size, dtype=np.float64)
        ranks[order] = np.arange(1, f.size + 1)
        w = 1.0 / np.sqrt(ranks)
    else:
        raise GAStateError(f"unknown scaling {scaling!r}")
    return w / w.sum()


def roulette_select(fitness: Sequence[float] | np.ndarray, k: int, rng: np.random.Generator,
                    scaling: str = "shift", epsilon: float = 1e-6) -> np.ndarray:
    """``k`` indices drawn with replacement, each with probability proportional to its weight."""
    p = selection_weights(fitness, scaling, epsilon)
    cumulative = np.cumsum(p)
    picks = np.searchsorted(cumulative, rng.random(k) * cumulative[-1], side="right")
    return np.minimum(picks, p.size - 1).astype(np.int64)


def next_generation(population: np.ndarray, fitness: Sequence[float] | np.ndarray, cfg: GAConfig,
                    rng: np.random.Generator) -> np.ndarray:
    """The next population (elites, crossover children, mutation children; module docstring)."""
    pop = np.asarray(population, dtype=np.float64)
    f = np.asarray(fitness, dtype=np.float64)
    if pop.ndim != 2 or pop.shape[1] != cfg.n_genes or f.shape != (pop.shape[0],):
        raise GAStateError(f"population {pop.shape} / fitness {f.shape} do not match {cfg.n_genes} genes")
    n_elite, n_x, n_m = generation_sizes(cfg)
    if pop.shape[0] != cfg.population_size:
        raise GAStateError(f"population has {pop.shape[0]} rows, config says {cfg.population_size}")
    ranked = np.argsort(-np.where(np.isfinite(f), f, -np.inf), kind="stable")
    elites = pop[ranked[:n_elite]]
    parents = roulette_select(f, 2 * n_x + n_m, rng, cfg.scaling, cfg.shift_epsilon)
    children = [scattered_crossover(pop[parents[2 * i]], pop[parents[2 * i + 1]], rng) for i in range(n_x)]
    children += [uniform_mutation(pop[parents[2 * n_x + j]], cfg, rng) for j in range(n_m)]
    rows = [elites] + ([np.vstack(children)] if children else [])
    new_pop = np.vstack(rows)
    # bounds hold by construction; clip guards against float noise in user-supplied populations
    return np.clip(new_pop, cfg.lower_array, cfg.upper_array)


@dataclass(frozen=True)
class GenerationStats:
    generation: int
    best_fitness: float
    mean_fitness: float
    best_index: int
    best_genes: tuple[float, ...]
    evaluated: int

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        data["best_genes"] = list(self.best_genes)
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> GenerationStats:
        return cls(generation=int(data["generation"]), best_fitness=float(data["best_fitness"]),
                   mean_fitness=float(data["mean_fitness"]), best_index=int(data["best_index"]),
                   best_genes=tuple(float(v) for v in data["best_genes"]), evaluated=int(data["evaluated"]))


@dataclass
class GeneticAlgorithm:
    """Ask/tell driver: ``genes = ga.ask()`` -> evaluate each row (in parallel if you like) ->
    ``ga.tell(fitness)``; repeat until :attr:`done`. ``generation`` is the 0-based index of the
    population :meth:`ask` returns. The whole state is JSON-serialisable
    (:meth:`state` / :meth:`from_state`), rng state included. It is the ``ga`` optimiser of
    :mod:`trainer.optimisers.registry` as it is (the members of its ``Optimizer`` protocol).
    """

    #: the optimiser's name (``tfswalk train --optimizer ga``, ``checkpoint.json``)
    name: ClassVar[str] = "ga"

    cfg: GAConfig
    rng: np.random.Generator
    population: np.ndarray | None = None
    generation: int = 0
    history: list[GenerationStats] = field(default_factory=list)
    best_fitness: float = -math.inf
    best_genes: np.ndarray | None = None
    best_generation: int = -1
    last_fitness: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.population is None:
            self.population = initial_population(self.cfg, self.rng)

    @property
    def done(self) -> bool:
        return self.generation >= self.cfg.generations

    def ask(self) -> np.ndarray:
        """Genes of the current generation, (population, genes), float64 (a copy)."""
        if self.done:
            raise GAStateError(f"the GA has finished its {self.cfg.generations} generations")
        assert self.population is not None
        return self.population.copy()

    def tell(self, fitness: Sequence[float] | np.ndarray) -> GenerationStats:
        """Fitness of every row of :meth:`ask` (mean over repeats); builds the next generation."""
        if self.done:
            raise GAStateError("tell() after the last generation")
        assert self.population is not None
        f = np.asarray(fitness, dtype=np.float64)
        if f.shape != (self.population.shape[0],):
            raise GAStateError(f"expected {self.population.shape[0]} fitness values, got shape {f.shape}")
        stats = record_generation(self, self.population, f)
        self.last_fitness = f.copy()
        self.generation += 1
        if not self.done:
            self.population = next_generation(self.population, f, self.cfg, self.rng)
        return stats

    # ------------------------------------------------------------ serialisation
    def state(self) -> dict[str, Any]:
        """JSON-able full state (floats round-trip exactly through ``json``)."""
        assert self.population is not None
        return {
            "config": self.cfg.to_dict(),
            "generation": self.generation,
            "population": self.population.tolist(),
            **progress_state(self),
            "rng_state": self.rng.bit_generator.state,
        }

    @classmethod
    def from_state(cls, state: dict[str, Any]) -> GeneticAlgorithm:
        try:
            cfg = GAConfig.from_dict(state["config"])
            rng_state = state["rng_state"]
            bit_gen_cls = getattr(np.random, str(rng_state["bit_generator"]))
            bit_gen = bit_gen_cls()
            bit_gen.state = rng_state
            population = np.asarray(state["population"], dtype=np.float64)
            if population.shape != (cfg.population_size, cfg.n_genes):
                raise GAStateError(f"checkpoint population has shape {population.shape}")
            return cls(cfg=cfg, rng=np.random.Generator(bit_gen), population=population,
                       generation=int(state["generation"]), **progress_from_state(state))
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            if isinstance(exc, GAStateError):
                raise
            raise GAStateError(f"bad GA state: {exc!r}") from exc


class OptimizerProgress(Protocol):
    """What every optimiser keeps of its run so far (the GA's and CMA-ES's fields of the same names)."""

    generation: int
    history: list[GenerationStats]
    best_fitness: float
    best_genes: np.ndarray | None
    best_generation: int
    last_fitness: np.ndarray | None


def record_generation(opt: OptimizerProgress, population: np.ndarray, fitness: np.ndarray) -> GenerationStats:
    """The stats of generation ``opt.generation`` (``fitness`` of the rows of ``population``; non-finite
    values count as failed), appended to ``opt.history``; ``opt``'s best so far updated."""
    finite = np.isfinite(fitness)
    masked = np.where(finite, fitness, -np.inf)
    best_i = int(np.argmax(masked))
    stats = GenerationStats(
        generation=opt.generation,
        best_fitness=float(masked[best_i]) if finite.any() else math.nan,
        mean_fitness=float(fitness[finite].mean()) if finite.any() else math.nan,
        best_index=best_i,
        best_genes=tuple(float(v) for v in population[best_i]),
        evaluated=int(fitness.size),
    )
    opt.history.append(stats)
    if finite.any() and masked[best_i] > opt.best_fitness:
        opt.best_fitness = float(masked[best_i])
        opt.best_genes = population[best_i].copy()
        opt.best_generation = opt.generation
    return stats


def progress_state(opt: OptimizerProgress) -> dict[str, Any]:
    """The JSON fields of an optimiser's progress (``last_fitness``, ``history``, best so far)."""
    return {
        "last_fitness": None if opt.last_fitness is None else [_json_float(v) for v in opt.last_fitness],
        "history": [h.to_dict() for h in opt.history],
        "best_fitness": _json_float(opt.best_fitness),
        "best_genes": None if opt.best_genes is None else opt.best_genes.tolist(),
        "best_generation": opt.best_generation,
    }


def progress_from_state(state: dict[str, Any]) -> dict[str, Any]:
    """The keyword arguments of an optimiser's progress fields from :func:`progress_state`'s JSON."""
    last = state.get("last_fitness")
    best_genes = state.get("best_genes")
    return {
        "history": [GenerationStats.from_dict(h) for h in state.get("history", [])],
        "best_fitness": _from_json_float(state.get("best_fitness")),
        "best_genes": None if best_genes is None else np.asarray(best_genes, dtype=np.float64),
        "best_generation": int(state.get("best_generation", -1)),
        "last_fitness": None if last is None else np.asarray([_from_json_float(v) for v in last]),
    }


def _json_float(v: float) -> float | str:
    """Floats for strict JSON: non-finite values as strings."""
    v = float(v)
    return v if math.isfinite(v) else repr(v)


def _from_json_float(v: object) -> float:
    if v is None:
        return -math.inf
    return float(v)  # type: ignore[arg-type]


def jittered_starts(base_xy: Sequence[float], base_heading_deg: float, k: int, rng: np.random.Generator,
                    xy_mm: float = 5.0, heading_deg: float = 0.5,
                    include_base: bool = True) -> list[tuple[float, float, float]]:
    """``k`` start poses (x_m, y_m, heading_deg) for repeated trials of one individual.

    Offsets are uniform in ±``xy_mm`` millimetres per axis and ±``heading_deg``. With
    ``include_base`` the first start is the base pose itself (so K = 1 is the paper's setup).
    """
    if k < 1:
        raise GAStateError("k must be >= 1")
    bx, by = float(base_xy[0]), float(base_xy[1])
    starts: list[tuple[float, float, float]] = []
    for i in range(k):
        if include_base and i == 0:
            starts.append((bx, by, float(base_heading_deg)))
            continue
        dx, dy = rng.uniform(-xy_mm, xy_mm, size=2) / 1000.0
        dh = rng.uniform(-heading_deg, heading_deg)
        starts.append((bx + float(dx), by + float(dy), float(base_heading_deg) + float(dh)))
    return starts


def spawn_generators(seed: int, n: int = 2) -> list[np.random.Generator]:
    """Independent generators from one seed (e.g. [GA, trial jitter]) so that jitter draws do not
    shift the GA's random stream."""
    return [np.random.Generator(np.random.PCG64(s)) for s in np.random.SeedSequence(seed).spawn(n)]
