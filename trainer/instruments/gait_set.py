"""Gait sets: named lists of TFS genes walked together (the sim-vs-real instrument's input).

File format (YAML)::

    format: tfswalk-gait-set/1
    name: random-table1
    template: starter          # optional: a gait file whose posture, PD and ramp the genes use
    gaits:
      - name: g000
        genes: [ch_deg, ck_deg, a_deg, b_deg, c_deg, omega]   # Table I order, omega rad per cycle

Generators (pure, seeded): :func:`random_table1` (uniform in the paper's bounds, as generation 0
of the GA), :func:`latin_hypercube_set` (space-filling over a box inside them) and
:func:`omega_sweep` (one posture over the whole omega range). ``python -m
trainer.instruments.gait_set`` writes the committed sets under ``gaits/sets/``.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from agent.gait.gait_file import GaitFileError, load_gait
from trainer.optimisers.ga import TABLE_I_LOWER, TABLE_I_UPPER

#: gene names on the command line (Table I order): degrees, omega in rad per 20 ms cycle
SHORT_GENE_NAMES = ("ch", "ck", "a", "b", "c", "omega")

FORMAT = "tfswalk-gait-set/1"
#: Folder of the committed gait sets.
SETS_DIR = Path(__file__).resolve().parent.parent / "gaits" / "sets"


class GaitSetError(ValueError):
    """A gait-set file that cannot be used; the message names the file and the entry."""


@dataclass(frozen=True, slots=True)
class NamedGenes:
    name: str
    genes: tuple[float, ...]


@dataclass(frozen=True, slots=True)
class GaitSet:
    name: str
    gaits: tuple[NamedGenes, ...]
    template: str | None = None

    def to_dict(self) -> dict[str, object]:
        out: dict[str, object] = {"format": FORMAT, "name": self.name}
        if self.template is not None:
            out["template"] = self.template
        out["gaits"] = [{"name": g.name, "genes": [round(float(x), 6) for x in g.genes]} for g in self.gaits]
        return out

    def save(self, path: str | Path) -> None:
        Path(path).write_text(yaml.safe_dump(self.to_dict(), sort_keys=False, width=200), encoding="utf-8")


def load_gait_set(path: str | Path) -> GaitSet:
    """Read a gait set; also accepts a single gait file (a set of one). ``GaitSetError`` on bad input."""
    p = Path(path)
    try:
        data = yaml.safe_load(p.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise GaitSetError(f"{p}: cannot read: {exc}") from exc
    if isinstance(data, dict) and data.get("format", "").startswith("tfswalk-gait/"):
        try:
            gait = load_gait(p)
        except GaitFileError as exc:
            raise GaitSetError(str(exc)) from exc
        return GaitSet(gait.name or p.stem, (NamedGenes(gait.name or p.stem, tuple(gait.genes)),), str(p))
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise GaitSetError(f"{p}: not a gait set (needs 'format: {FORMAT}')")
    raw = data.get("gaits")
    if not isinstance(raw, list) or not raw:
        raise GaitSetError(f"{p}: 'gaits' must be a non-empty list")
    gaits = []
    for i, entry in enumerate(raw):
        if not isinstance(entry, dict) or "genes" not in entry:
            raise GaitSetError(f"{p}: gait {i} needs 'genes'")
        genes = entry["genes"]
        if not isinstance(genes, list) or len(genes) != 6 or not all(isinstance(x, int | float) for x in genes):
            raise GaitSetError(f"{p}: gait {i}: 'genes' must be 6 numbers (ch, ck, A, B, C, omega)")
        gaits.append(NamedGenes(str(entry.get("name", f"g{i:03d}")), tuple(float(x) for x in genes)))
    names = [g.name for g in gaits]
    if len(set(names)) != len(names):
        raise GaitSetError(f"{p}: gait names must be unique")
    template = data.get("template")
    if template is not None and not isinstance(template, str):
        raise GaitSetError(f"{p}: 'template' must be a path")
    if template is not None and not Path(template).is_absolute():
        local = p.parent / template
        if local.exists():
            template = str(local)
    return GaitSet(str(data.get("name", p.stem)), tuple(gaits), template)


def random_table1(n: int, seed: int, name: str | None = None) -> GaitSet:
    """``n`` gaits uniform in Table I's bounds (the GA's generation 0)."""
    rng = np.random.default_rng(seed)
    lo, hi = np.array(TABLE_I_LOWER), np.array(TABLE_I_UPPER)
    genes = rng.uniform(lo, hi, size=(n, lo.size))
    return GaitSet(name or f"random{n}-seed{seed}",
                   tuple(NamedGenes(f"r{i:03d}", tuple(float(x) for x in g)) for i, g in enumerate(genes)))


def omega_sweep(base: Sequence[float], omegas: Sequence[float], name: str = "omega-sweep") -> GaitSet:
    """One gait's posture and amplitudes at each of ``omegas`` (rad per cycle)."""
    return GaitSet(name, tuple(NamedGenes(f"w{w:.3f}", (*[float(x) for x in base[:5]], float(w))) for w in omegas))


def from_evaluations(path: str | Path, n: int, seed: int, name: str) -> GaitSet:
    """``n`` distinct genes from a training run's ``evaluations.jsonl``, spread over its fitness range."""
    import gzip

    p = Path(path)
    opener = gzip.open if p.suffix == ".gz" else open
    rows: dict[tuple[float, ...], float] = {}
    with opener(p, "rt", encoding="utf-8") as fh:  # type: ignore[operator]
        for line in fh:
            rec = json.loads(line)
            genes = tuple(float(x) for x in rec.get("genes", ()))
            fit = rec.get("fitness")
            if len(genes) == 6 and isinstance(fit, int | float):
                rows[genes] = max(float(fit), rows.get(genes, -1e9))
    ranked = sorted(rows.items(), key=lambda kv: kv[1])
    if not ranked:
        raise GaitSetError(f"{p}: no evaluations with genes and fitness")
    rng = np.random.default_rng(seed)
    # stratify by fitness quantile: equal numbers from each of n bins
    picks = []
    edges = np.linspace(0, len(ranked), n + 1).astype(int)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        if b > a:
            picks.append(ranked[int(rng.integers(a, b))][0])
    return GaitSet(name, tuple(NamedGenes(f"e{i:03d}", g) for i, g in enumerate(picks)))


def latin_hypercube_set(name: str, n: int, bounds: Sequence[tuple[float, float]], seed: int,
                        prefix: str = "s") -> GaitSet:
    """``n`` gaits spread over the box ``bounds`` (one (low, high) per gene, paper order) by a Latin
    hypercube: each gene's range cut into ``n`` equal strata, one gait per stratum and gene, the
    strata paired at random (``numpy`` generator seeded with ``seed``), each point uniform in its cell.
    Gait names are ``prefix`` plus a three-digit index."""
    if n < 1:
        raise ValueError(f"a gait set needs at least one gait, got n={n}")
    rng = np.random.default_rng(seed)
    lo = np.array([b[0] for b in bounds], dtype=float)
    hi = np.array([b[1] for b in bounds], dtype=float)
    if np.any(hi < lo):
        raise ValueError(f"every bound must be (low, high) with low <= high, got {list(bounds)}")
    strata = np.stack([rng.permutation(n) for _ in bounds], axis=1)
    unit = (strata + rng.uniform(size=strata.shape)) / n
    points = lo + unit * (hi - lo)
    return GaitSet(name=name, gaits=tuple(NamedGenes(f"{prefix}{i:03d}", tuple(float(x) for x in p))
                                          for i, p in enumerate(points)))


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m trainer.instruments.gait_set", description="write a gait set")
    sub = ap.add_subparsers(dest="kind", required=True)
    r = sub.add_parser("random", help="uniform Table I gaits")
    r.add_argument("--n", type=int, default=40)
    r.add_argument("--seed", type=int, default=1)
    w = sub.add_parser("omega", help="one posture over an omega range")
    w.add_argument("--base", type=float, nargs=5, required=True, metavar=("CH", "CK", "A", "B", "C"))
    w.add_argument("--omegas", type=float, nargs="+", required=True)
    h = sub.add_parser("lhs", help="a Latin hypercube over Table I, narrowed by --GENE-min/--GENE-max")
    h.add_argument("--n", type=int, default=30)
    h.add_argument("--seed", type=int, default=1)
    h.add_argument("--prefix", default="s", help="gait name prefix")
    for gene in SHORT_GENE_NAMES:
        h.add_argument(f"--{gene}-min", type=float, default=None, help=f"lower bound of {gene} inside Table I")
        h.add_argument(f"--{gene}-max", type=float, default=None, help=f"upper bound of {gene} inside Table I")
    e = sub.add_parser("evaluations", help="genes sampled over a run's fitness range")
    e.add_argument("path")
    e.add_argument("--n", type=int, default=30)
    e.add_argument("--seed", type=int, default=1)
    for p in (r, w, h, e):
        p.add_argument("--name")
        p.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    if args.kind == "random":
        gs = random_table1(args.n, args.seed, args.name)
    elif args.kind == "lhs":
        bounds = []
        for gene, lo, hi in zip(SHORT_GENE_NAMES, TABLE_I_LOWER, TABLE_I_UPPER, strict=True):
            low, high = getattr(args, f"{gene}_min"), getattr(args, f"{gene}_max")
            lo = lo if low is None else max(lo, low)
            hi = hi if high is None else min(hi, high)
            if hi < lo:
                ap.error(f"--{gene}-min/--{gene}-max leave an empty range inside Table I")
            bounds.append((lo, hi))
        gs = latin_hypercube_set(args.name or f"lhs{args.n}-seed{args.seed}", args.n, bounds, args.seed, args.prefix)
    elif args.kind == "omega":
        gs = omega_sweep(args.base, args.omegas, args.name or "omega-sweep")
    else:
        gs = from_evaluations(args.path, args.n, args.seed, args.name or Path(args.path).parent.name)
    gs.save(args.out)
    print(f"{args.out}: {len(gs.gaits)} gaits")  # noqa: T201 - CLI output
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

