"""The sim-vs-real instrument's statistics and gait sets (pure parts)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from trainer.instruments.compare import GaitOutcome, agreement, parse_side, ranks, spearman, table_text
from trainer.instruments.gait_set import GaitSet, GaitSetError, NamedGenes, load_gait_set, omega_sweep, random_table1
from trainer.optimisers.ga import TABLE_I_LOWER, TABLE_I_UPPER


def outcome(name: str, fitness: float, fell: bool, distance: float = 1.0, t: float = 20.0) -> GaitOutcome:
    return GaitOutcome(name, (0.0,) * 6, (fitness,), (fell,), (t if fell else None,), (distance,), (t,))


def test_ranks_share_ties() -> None:
    assert ranks([3.0, 1.0, 3.0, 2.0]).tolist() == [3.5, 1.0, 3.5, 2.0]


def test_spearman_of_monotone_and_reversed_and_constant_samples() -> None:
    assert spearman([1, 2, 3, 4], [10, 20, 25, 100]) == pytest.approx(1.0)
    assert spearman([1, 2, 3, 4], [4, 3, 2, 1]) == pytest.approx(-1.0)
    assert math.isnan(spearman([1, 2, 3], [5, 5, 5]))
    # a textbook case: d = (1, -1, 0, 0, 0) -> 1 - 6*2/(5*24) = 0.9
    assert spearman([1, 2, 3, 4, 5], [2, 1, 3, 4, 5]) == pytest.approx(0.9)


def test_agreement_counts_falls_and_compares_speeds_of_gaits_that_walk_on_both() -> None:
    a = [outcome("g1", 5.0, False, 10.0), outcome("g2", 1.0, True), outcome("g3", 3.0, False, 6.0)]
    b = [outcome("g1", 4.0, False, 8.0), outcome("g2", 0.5, True), outcome("g3", 2.0, True)]
    ag = agreement(a, b)
    assert ag.n == 3 and ag.spearman == pytest.approx(1.0)
    assert ag.fall_agreement == pytest.approx(2 / 3) and ag.falls_a == 1 and ag.falls_b == 2
    assert ag.both_walk == 1 and ag.speed_diff_mean_m_s == pytest.approx((10 - 8) / 20)
    text = table_text("A", "B", a, b)
    assert "| g3 |" in text and "Spearman 1.000" in text and "falls agree for 67 %" in text


def test_a_gait_falls_when_half_of_its_trials_fell() -> None:
    o = GaitOutcome("g", (0.0,) * 6, (1.0, 2.0), (True, False), (3.0, None), (1.0, 2.0), (3.0, 20.0))
    assert o.falls and o.mean_fitness == 1.5
    assert o.mean_speed_m_s == pytest.approx(2 / 20)  # the walking speed: of the trial that did not fall


def test_a_gaits_speed_is_that_of_its_trials_that_did_not_fall_or_of_all_when_every_one_fell() -> None:
    slump = GaitOutcome("g", (0.0,) * 6, (-0.2, 10.0, 11.0), (True, False, False), (0.04, None, None),
                        (-0.2, 10.0, 11.0), (0.04, 20.0, 20.0))
    assert slump.mean_speed_m_s == pytest.approx((10.0 / 20 + 11.0 / 20) / 2)  # not -5 m/s from the slump
    fallers = GaitOutcome("g", (0.0,) * 6, (1.0, 2.0), (True, True), (2.0, 4.0), (1.0, 2.0), (2.0, 4.0))
    assert fallers.mean_speed_m_s == pytest.approx(0.5)


def test_sides_are_stub_real_or_an_address() -> None:
    assert parse_side("stub") == ("stub", ())
    assert parse_side("stub:--physics=impratio=0.3,--timestep=0.004") == (
        "stub", ("--physics", "impratio=0.3", "--timestep", "0.004"))
    assert parse_side("real") == ("real", ())
    assert parse_side("127.0.0.1:3100:3200") == ("address", ("127.0.0.1:3100:3200",))
    with pytest.raises(ValueError):
        parse_side("nonsense")


def test_random_gait_sets_are_seeded_and_within_table_i(tmp_path: Path) -> None:
    a, b = random_table1(20, 3), random_table1(20, 3)
    assert a == b and random_table1(20, 4) != a
    for g in a.gaits:
        assert all(lo <= x <= hi for x, lo, hi in zip(g.genes, TABLE_I_LOWER, TABLE_I_UPPER, strict=True))
    path = tmp_path / "set.yaml"
    a.save(path)
    back = load_gait_set(path)
    assert [g.name for g in back.gaits] == [g.name for g in a.gaits]
    assert back.gaits[0].genes == pytest.approx(a.gaits[0].genes, abs=1e-6)


def test_omega_sweep_keeps_the_posture() -> None:
    s = omega_sweep((1, 2, 3, -4, -5), (0.2, 0.9))
    assert [g.genes for g in s.gaits] == [(1, 2, 3, -4, -5, 0.2), (1, 2, 3, -4, -5, 0.9)]


def test_bad_gait_set_files_are_named(tmp_path: Path) -> None:
    p = tmp_path / "bad.yaml"
    p.write_text("format: tfswalk-gait-set/1\ngaits:\n  - {name: a, genes: [1, 2, 3]}\n")
    with pytest.raises(GaitSetError, match="gait 0.*6 numbers"):
        load_gait_set(p)
    p.write_text("just: text\n")
    with pytest.raises(GaitSetError, match="not a gait set"):
        load_gait_set(p)


def test_a_gait_file_is_a_set_of_one() -> None:
    s = load_gait_set(Path(__file__).resolve().parents[2] / "gaits" / "starter.yaml")
    assert isinstance(s, GaitSet) and len(s.gaits) == 1 and isinstance(s.gaits[0], NamedGenes)


def test_committed_gait_sets_load() -> None:
    folder = Path(__file__).resolve().parents[2] / "gaits" / "sets"
    sets = [load_gait_set(p) for p in sorted(folder.glob("*.yaml"))]
    assert len(sets) >= 4 and all(len(s.gaits) >= 10 for s in sets)
