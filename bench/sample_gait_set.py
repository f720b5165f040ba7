"""Write a space-filling gait set: a Latin hypercube over Table I, optionally narrowed per gene.

    python bench/sample_gait_set.py --n 30 --seed 11 --name fast-a --omega-min 0.5 --ck-max -35 \
        --out gaits/sets/fast-a.yaml

Each ``--GENE-min`` / ``--GENE-max`` (gene names ch, ck, a, b, c, omega; degrees, omega in rad per
20 ms cycle) narrows that gene's range inside Table I. The set is reproducible from its seed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from agent.gait.gait_file import GENE_NAMES, PAPER_BOUNDS  # noqa: E402
from trainer.gait_set import latin_hypercube_set  # noqa: E402

SHORT = [g.removesuffix("_deg") for g in GENE_NAMES]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=30)
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--name", required=True)
    ap.add_argument("--prefix", default=None, help="gait name prefix (default: the set name's first letter)")
    ap.add_argument("--out", required=True)
    for g in SHORT:
        ap.add_argument(f"--{g}-min", type=float, default=None)
        ap.add_argument(f"--{g}-max", type=float, default=None)
    a = ap.parse_args(argv)
    bounds = []
    for g, full in zip(SHORT, GENE_NAMES, strict=True):
        lo, hi = PAPER_BOUNDS[full]
        lo = max(lo, getattr(a, f"{g}_min")) if getattr(a, f"{g}_min") is not None else lo
        hi = min(hi, getattr(a, f"{g}_max")) if getattr(a, f"{g}_max") is not None else hi
        if hi < lo:
            ap.error(f"{g}: the range [{lo}, {hi}] is empty inside Table I")
        bounds.append((lo, hi))
    gs = latin_hypercube_set(a.name, a.n, bounds, a.seed, a.prefix or a.name[0])
    gs.save(a.out)
    print(f"wrote {a.out}: {a.n} gaits, bounds {bounds}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
