"""Calibration table: how each stub physics variant ranks gait sets against the real rcssserver3d.

    python bench/calibrate_stub.py --variant "" --variant "impratio=0.3" \
        gaits/sets/real-ga-history.yaml gaits/sets/stub-ga-history.yaml ...

Each gait set is walked once on a real rcssserver3d 0.7.3 (started here: ``--rcssserver3d``,
``$RCSSSERVER3D`` or PATH; cached in ``--cache`` so reruns of the stub side reuse it) and once on
a stub per variant (``KEY=VALUE;KEY=VALUE`` of ``server_stub.physics.params.PhysicsParams``; ""
is the default model), two at a time (one per core). Prints, per variant, the instrument's
figures over all sets pooled and per set: Spearman of fitness, fall agreement, speed difference.
Without an rcssserver3d the real half is skipped and only cached results are used.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import multiprocessing as mp
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from trainer.compare import (  # noqa: E402
    GaitOutcome,
    SideSpec,
    agreement,
    outcomes_from_json,
    outcomes_to_json,
    run_side,
)
from trainer.gait_set import GaitSet, load_gait_set  # noqa: E402


def _stub_side(variant: str) -> str:
    """``"K=V;K=V"`` -> a ``stub:`` side; ``timestep=S`` is the MuJoCo step, every other key a physics setting."""
    items = [x.strip() for x in variant.split(";") if x.strip()]
    args = [f"--timestep={x.split('=', 1)[1]}" if x.startswith("timestep=") else f"--physics={x}" for x in items]
    return "stub" + (":" + ",".join(args) if args else "")


def _run(args: tuple[str, dict, GaitSet]) -> tuple[str, str, list[dict], float]:
    server, spec_kw, gs = args
    t0 = time.perf_counter()
    res = run_side(SideSpec(server=server, **spec_kw), gs)
    return server, gs.name, outcomes_to_json(res), time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sets", nargs="+")
    ap.add_argument("--variant", action="append", default=None, help='physics overrides "K=V;K=V" ("" = default)')
    ap.add_argument("--trial-duration", type=float, default=20.0)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--rcssserver3d", default=None)
    ap.add_argument("--cache", default="runs/calibration-real-cache.json")
    ap.add_argument("--out", default=None, help="write all results (JSON) here")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--doc", default=None,
                    help="write the first variant's per-gait table (Markdown) here, its scatter plot (.png) beside it")
    a = ap.parse_args()
    variants = a.variant if a.variant is not None else [""]
    sets = [load_gait_set(p) for p in a.sets]
    spec_kw = {"trial_duration_s": a.trial_duration, "repeats": a.repeats, "seed": a.seed,
               "rcssserver3d": a.rcssserver3d}
    key = f"{a.trial_duration}:{a.repeats}:{a.seed}"
    cache_path = Path(a.cache)
    cache: dict = json.loads(cache_path.read_text()) if cache_path.exists() else {}
    real_have_server = True
    try:
        from trainer.rcssserver3d import find_rcssserver3d

        find_rcssserver3d(a.rcssserver3d)
    except Exception as exc:  # noqa: BLE001 - any reason means: no real half
        real_have_server = False
        print(f"(no rcssserver3d: {exc}; using cached real results only)")
    jobs = []
    for gs in sets:
        if f"{gs.name}|{key}" not in cache and real_have_server:
            jobs.append(("real", spec_kw, gs))
        for v in variants:
            jobs.append((_stub_side(v), spec_kw, gs))
    results: dict[tuple[str, str], list[GaitOutcome]] = {}
    wall: dict[str, float] = {}
    with mp.get_context("spawn").Pool(a.workers) as pool:
        for server, name, rows, dt in pool.imap_unordered(_run, jobs):
            if server == "real":
                cache[f"{name}|{key}"] = rows
                cache_path.parent.mkdir(parents=True, exist_ok=True)
                cache_path.write_text(json.dumps(cache))
            results[(server, name)] = outcomes_from_json(rows)
            wall[server] = wall.get(server, 0.0) + dt
            print(f"  done {server} {name} in {dt:.1f} s", flush=True)
    for gs in sets:
        if f"{gs.name}|{key}" in cache:
            results[("real", gs.name)] = outcomes_from_json(cache[f"{gs.name}|{key}"])
    print("\n| variant | set | n | Spearman | falls agree | falls real / stub | walk on both | "
          "speed stub-real mean | mean abs |")
    print("|---|---|---|---|---|---|---|---|---|")
    docs_written = False
    for v in variants:
        side = _stub_side(v)
        pooled_r: list[GaitOutcome] = []
        pooled_s: list[GaitOutcome] = []
        for gs in sets:
            if ("real", gs.name) not in results:
                continue
            r, s = results[("real", gs.name)], results[(side, gs.name)]
            pooled_r += [dataclasses.replace(o, name=f"{gs.name}/{o.name}") for o in r]
            pooled_s += [dataclasses.replace(o, name=f"{gs.name}/{o.name}") for o in s]
            _row(v, gs.name, agreement(s, r))
        if pooled_r:
            _row(v, "**all**", agreement(pooled_s, pooled_r))
            if a.doc and not docs_written:
                _write_doc(Path(a.doc), v, pooled_s, pooled_r, a)
                docs_written = True
    if a.out:
        Path(a.out).write_text(json.dumps({f"{k[0]}|{k[1]}": outcomes_to_json(x) for k, x in results.items()}))
    print("\nwall s per server:", {k: round(x, 1) for k, x in wall.items()})
    return 0


def _write_doc(path: Path, variant: str, stub: list[GaitOutcome], real: list[GaitOutcome],
               a: argparse.Namespace) -> None:
    """The per-gait table of ``variant`` against the real server, and its scatter plot beside it."""
    from trainer.compare import plot_comparison, table_text

    png = path.with_suffix(".png")
    plot_comparison(png, "stub", "real", stub, real)
    command = " ".join(["python bench/calibrate_stub.py", *a.sets, f'--variant "{variant}"',
                        f"--trial-duration {a.trial_duration:g}", f"--repeats {a.repeats}", f"--seed {a.seed}"])
    text = (f"# The stub ({variant or 'the model'}) against the real rcssserver3d 0.7.3: {len(stub)} gaits, "
            f"{a.trial_duration:g} s trials\n\nMade with `{command} --doc {path}` ({a.repeats} trial(s) per gait "
            f"and server; the gait names carry their set).\n\n![fitness on the stub against the real server]"
            f"({png.name})\n\n" + table_text("stub", "real", stub, real) + "\n")
    path.write_text(text, encoding="utf-8")
    print(f"wrote {path} and {png}")


def _row(variant: str, name: str, ag) -> None:  # noqa: ANN001
    print(f"| {variant or 'default'} | {name} | {ag.n} | {ag.spearman:.3f} | {ag.fall_agreement * 100:.0f} % | "
          f"{ag.falls_b} / {ag.falls_a} | {ag.both_walk} | {ag.speed_diff_mean_m_s:+.3f} | "
          f"{ag.speed_diff_abs_m_s:.3f} |",
          flush=True)


if __name__ == "__main__":
    raise SystemExit(main())
