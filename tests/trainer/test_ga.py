"""GA operators and the ask/tell driver (paper section IV, MATLAB-style generations)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trainer.optimisers.ga import (
    GAConfig,
    GAStateError,
    GeneticAlgorithm,
    generation_sizes,
    initial_population,
    jittered_starts,
    next_generation,
    roulette_select,
    scattered_crossover,
    selection_weights,
    spawn_generators,
    uniform_mutation,
)


def _rng(seed: int = 1) -> np.random.Generator:
    return np.random.default_rng(seed)


def _sphere_fitness(pop: np.ndarray) -> np.ndarray:
    """Synthetic fitness, maximal at the middle of the bounds (may be negative)."""
    cfg = GAConfig()
    mid = (cfg.lower_array + cfg.upper_array) / 2
    span = cfg.upper_array - cfg.lower_array
    return 1.0 - np.sum(((pop - mid) / span) ** 2, axis=1) * 4.0


def test_default_config_is_the_paper() -> None:
    cfg = GAConfig()
    assert (cfg.population_size, cfg.generations) == (100, 28)
    assert cfg.lower == (-10.0, -50.0, 0.0, -45.0, -40.0, 0.05)
    assert cfg.upper == (30.0, 0.0, 45.0, 0.0, 0.0, 1.0)
    assert (cfg.crossover_fraction, cfg.mutation_rate, cfg.elite_count) == (0.8, 0.06, 2)
    assert generation_sizes(cfg) == (2, 78, 20)


def test_config_rejects_inverted_bounds_and_unknown_scaling() -> None:
    with pytest.raises(GAStateError):
        GAConfig(lower=(1.0,), upper=(0.0,), gene_names=("a",))
    with pytest.raises(GAStateError):
        GAConfig(scaling="tournament")


def test_initial_population_is_uniform_within_bounds() -> None:
    cfg = GAConfig(population_size=4000)
    pop = initial_population(cfg, _rng())
    assert pop.shape == (4000, 6) and pop.dtype == np.float64
    assert np.all(pop >= cfg.lower_array) and np.all(pop <= cfg.upper_array)
    # uniform: the mean of each gene is near the middle of its range (4000 samples: ~1% of span)
    mid = (cfg.lower_array + cfg.upper_array) / 2
    span = cfg.upper_array - cfg.lower_array
    assert np.all(np.abs(pop.mean(axis=0) - mid) < 0.03 * span)


def test_scattered_crossover_takes_each_gene_from_one_parent_with_even_odds() -> None:
    rng = _rng(2)
    p1 = np.zeros(6)
    p2 = np.ones(6)
    children = np.array([scattered_crossover(p1, p2, rng) for _ in range(5000)])
    assert set(np.unique(children)) <= {0.0, 1.0}
    frac_from_p2 = children.mean()
    assert frac_from_p2 == pytest.approx(0.5, abs=0.02)
    # genes are chosen independently: correlation between gene 0 and gene 1 near zero
    assert abs(np.corrcoef(children[:, 0], children[:, 1])[0, 1]) < 0.05


def test_uniform_mutation_replaces_about_6_percent_of_genes_within_bounds() -> None:
    cfg = GAConfig()
    rng = _rng(3)
    genes = np.full((20000, 6), np.nan)
    genes[:] = (cfg.lower_array + cfg.upper_array) / 2
    mutated = np.array([uniform_mutation(g, cfg, rng) for g in genes])
    changed = mutated != genes
    assert changed.mean() == pytest.approx(0.06, abs=0.005)
    assert np.all(mutated >= cfg.lower_array) and np.all(mutated <= cfg.upper_array)


def test_roulette_frequencies_are_proportional_to_shifted_fitness() -> None:
    fitness = np.array([-3.0, -1.0, 1.0, 5.0])  # shifted: 0+eps, 2, 4, 8
    picks = roulette_select(fitness, 200_000, _rng(4))
    freq = np.bincount(picks, minlength=4) / picks.size
    expected = (fitness - fitness.min() + 1e-6) / (fitness - fitness.min() + 1e-6).sum()
    assert freq == pytest.approx(expected, abs=0.005)


def test_rank_scaling_weights_are_inverse_sqrt_rank() -> None:
    w = selection_weights([10.0, -5.0, 3.0], scaling="rank")
    raw = np.array([1.0, 1 / np.sqrt(3), 1 / np.sqrt(2)])
    assert w == pytest.approx(raw / raw.sum())


def test_roulette_with_equal_or_non_finite_fitness_stays_valid() -> None:
    picks = roulette_select([2.0, 2.0, 2.0], 30000, _rng(5))
    assert np.bincount(picks, minlength=3) / 30000 == pytest.approx([1 / 3] * 3, abs=0.02)
    picks = roulette_select([np.nan, 1.0, 3.0], 1000, _rng(5))
    assert picks.min() >= 0 and picks.max() <= 2


def test_next_generation_keeps_the_elites_and_respects_bounds() -> None:
    cfg = GAConfig()
    rng = _rng(6)
    pop = initial_population(cfg, rng)
    fitness = _sphere_fitness(pop)
    new = next_generation(pop, fitness, cfg, rng)
    order = np.argsort(-fitness)
    assert new.shape == pop.shape
    np.testing.assert_array_equal(new[0], pop[order[0]])
    np.testing.assert_array_equal(new[1], pop[order[1]])
    assert np.all(new >= cfg.lower_array) and np.all(new <= cfg.upper_array)


def test_next_generation_never_makes_a_nan_individual_an_elite() -> None:
    cfg = GAConfig(population_size=10, elite_count=2)
    rng = _rng(7)
    pop = initial_population(cfg, rng)
    fitness = np.arange(10, dtype=float)
    fitness[9] = np.nan
    new = next_generation(pop, fitness, cfg, rng)
    np.testing.assert_array_equal(new[0], pop[8])
    np.testing.assert_array_equal(new[1], pop[7])


def test_ga_improves_a_synthetic_fitness_and_best_never_decreases() -> None:
    cfg = GAConfig(generations=10)
    ga = GeneticAlgorithm(cfg, _rng(8))
    bests = []
    while not ga.done:
        stats = ga.tell(_sphere_fitness(ga.ask()))
        bests.append(stats.best_fitness)
    # elitism + deterministic fitness: the per-generation best is monotone
    assert all(b2 >= b1 for b1, b2 in zip(bests, bests[1:], strict=False))
    assert ga.history[-1].mean_fitness > ga.history[0].mean_fitness
    assert ga.best_fitness == max(bests)
    with pytest.raises(GAStateError):
        ga.ask()


def test_same_seed_same_run_and_state_round_trips_through_json() -> None:
    def run(n_gen: int, ga: GeneticAlgorithm) -> None:
        for _ in range(n_gen):
            ga.tell(_sphere_fitness(ga.ask()))

    cfg = GAConfig(population_size=20, generations=6)
    a = GeneticAlgorithm(cfg, _rng(9))
    b = GeneticAlgorithm(cfg, _rng(9))
    run(3, a)
    run(3, b)
    np.testing.assert_array_equal(a.ask(), b.ask())
    restored = GeneticAlgorithm.from_state(json.loads(json.dumps(a.state())))
    np.testing.assert_array_equal(restored.ask(), a.ask())
    run(3, a)
    run(3, restored)
    np.testing.assert_array_equal(restored.population, a.population)
    assert [h.best_fitness for h in restored.history] == [h.best_fitness for h in a.history]


def test_tell_checks_the_number_of_fitness_values() -> None:
    ga = GeneticAlgorithm(GAConfig(population_size=5), _rng())
    with pytest.raises(GAStateError):
        ga.tell([1.0, 2.0])


def test_jittered_starts_stay_within_the_jitter_and_keep_the_base_first() -> None:
    starts = jittered_starts((-21.0, -21.0), 45.0, 50, _rng(10), xy_mm=5.0, heading_deg=0.5)
    assert len(starts) == 50
    assert starts[0] == (-21.0, -21.0, 45.0)
    xs = np.array([s[0] for s in starts[1:]])
    hs = np.array([s[2] for s in starts[1:]])
    assert np.all(np.abs(xs + 21.0) <= 0.005) and np.all(np.abs(hs - 45.0) <= 0.5)
    assert len(set(xs)) == 49


def test_spawned_generators_are_independent_and_reproducible() -> None:
    a1, b1 = spawn_generators(42)
    a2, b2 = spawn_generators(42)
    assert a1.random() == a2.random() and b1.random() == b2.random()
    assert spawn_generators(42)[0].random() != spawn_generators(42)[1].random()



@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1),
       lows=st.lists(st.floats(-100, 100, allow_nan=False), min_size=1, max_size=8),
       width=st.floats(0.0, 50.0, allow_nan=False))
def test_every_operator_keeps_genes_within_bounds(seed: int, lows: list[float], width: float) -> None:
    n = len(lows)
    cfg = GAConfig(population_size=12, lower=tuple(lows), upper=tuple(lo + width for lo in lows),
                   gene_names=tuple(f"g{i}" for i in range(n)), mutation_rate=0.5)
    rng = np.random.default_rng(seed)
    pop = initial_population(cfg, rng)
    for _ in range(3):
        pop = next_generation(pop, rng.normal(size=12), cfg, rng)
        assert np.all(pop >= cfg.lower_array) and np.all(pop <= cfg.upper_array)
