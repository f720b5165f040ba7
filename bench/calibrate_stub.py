"""Calibration table: how each stub physics variant ranks gait sets against the real rcssserver3d.

    python bench/calibrate_stub.py --variant "" --variant "impratio=0.3" \
        gaits/sets/real-ga-history.yaml gaits/sets/stub-ga-history.yaml ...

Each gait set is walked once on a real rcssserver3d 0.7.3 (started here: ``--rcssserver3d``,
``$RCSSSERVER3D`` or PATH; cached in ``--cache`` so reruns of the stub side reuse it) and once on
a stub per variant (``KEY=VALUE;KEY=VALUE`` of ``server_stub.physics.params.PhysicsParams``; ""
is the default model; the stub sides on one worker process per core, the real sides on
``--real-servers`` servers at once). ``--controller`` walks the sets with named agent settings
(``trainer/instruments/controllers.py``), each reported apart; ``--validation SET_NAME`` keeps a set out of the
calibration pool and reports it apart. Prints, per controller and variant, the instrument's figures
per set and pooled: Spearman of fitness, fall agreement, speed difference.
Without an rcssserver3d the real half is skipped and only cached results are used.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from trainer.instruments.compare import (  # noqa: E402
    GaitOutcome,
    SideSpec,
    agreement,
    outcomes_from_json,
    outcomes_to_json,
    run_side,
)
from trainer.instruments.controllers import CONTROLLERS, controller_template  # noqa: E402
from trainer.instruments.gait_set import GaitSet, load_gait_set  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from readme_results import servers_here, write_block  # noqa: E402  (bench/: the script's folder)


def _stub_side(variant: str) -> str:
    """``"K=V;K=V"`` -> a ``stub:`` side; ``timestep=S`` is the MuJoCo step, every other key a physics setting."""
    items = [x.strip() for x in variant.split(";") if x.strip()]
    args = [f"--timestep={x.split('=', 1)[1]}" if x.startswith("timestep=") else f"--physics={x}" for x in items]
    return "stub" + (":" + ",".join(args) if args else "")


def _run(server: str, spec_kw: dict, gs: GaitSet, workers: int | None = None) -> tuple[list[dict], float]:
    t0 = time.perf_counter()
    res = run_side(SideSpec(server=server, workers=workers, **spec_kw), gs)
    return outcomes_to_json(res), time.perf_counter() - t0


def _cache_key(gs: GaitSet, controller: str | None, key: str) -> str:
    return f"{gs.name}|{key}" if controller is None else f"{gs.name}|{controller}|{key}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sets", nargs="+")
    ap.add_argument("--variant", action="append", default=None, help='physics overrides "K=V;K=V" ("" = default)')
    ap.add_argument("--controller", action="append", default=None, choices=sorted(CONTROLLERS),
                    help="walk the sets with this controller (repeatable; default: each set's own template, "
                         "the open-loop starter unless it names one); each is reported apart")
    ap.add_argument("--trial-duration", type=float, default=20.0)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--rcssserver3d", default=None)
    ap.add_argument("--cache", default="runs/calibration-real-cache.json")
    ap.add_argument("--out", default=None, help="write all results (JSON) here")
    ap.add_argument("--workers", type=int, default=None, help="processes walking a stub side (default: one per core)")
    ap.add_argument("--real-servers", type=int, default=2, help="real servers walking the real sides at once")
    ap.add_argument("--doc", default=None,
                    help="write the first variant's per-gait table (Markdown) here, its scatter plot (.png) beside it")
    ap.add_argument("--write", metavar="FILE.md",
                    help="also write the pooled table (per controller and variant) between the "
                         "<!-- controllers:begin --> and <!-- controllers:end --> lines of this file "
                         "(docs/instrument.md's Pooled section)")
    ap.add_argument("--validation", action="append", default=[], metavar="SET_NAME",
                    help="a set kept out of calibration: pooled apart as the validation figure (repeatable)")
    ap.add_argument("--tables-from", metavar="OUT.json", action="append", default=[],
                    help="walk nothing: the tables of the results an earlier run wrote with --out (repeatable; "
                         "the sets, controllers and variants given select from them)")
    a = ap.parse_args()
    variants = a.variant if a.variant is not None else [""]
    controllers: list[str | None] = list(a.controller) if a.controller else [None]
    sets = [load_gait_set(p) for p in a.sets]
    base_kw = {"trial_duration_s": a.trial_duration, "repeats": a.repeats, "seed": a.seed,
               "rcssserver3d": a.rcssserver3d}
    key = f"{a.trial_duration}:{a.repeats}:{a.seed}"
    cache_path = Path(a.cache)
    cache: dict = json.loads(cache_path.read_text()) if cache_path.exists() else {}
    real_have_server = "real" in servers_here(a.rcssserver3d)  # else the cached real results only

    def kw(controller: str | None) -> dict:
        return base_kw if controller is None else {**base_kw, "template": controller_template(controller)}

    results: dict[tuple[str | None, str, str], list[GaitOutcome]] = {}
    wall: dict[str, float] = {}
    lock = threading.Lock()
    for path in a.tables_from:
        for k, rows in json.loads(Path(path).read_text()).items():
            c, side, set_name = k.split("|")
            results[(c or None, side, set_name)] = outcomes_from_json(rows)

    def real_job(controller: str | None, gs: GaitSet) -> None:
        rows, dt = _run("real", kw(controller), gs)
        with lock:
            cache[_cache_key(gs, controller, key)] = rows
            cache_path.parent.mkdir(parents=True, exist_ok=True)
            cache_path.write_text(json.dumps(cache))
            wall["real"] = wall.get("real", 0.0) + dt
        print(f"  done real {controller or 'set template'} {gs.name} in {dt:.1f} s", flush=True)

    # the real sides walk on their own servers in threads while this thread walks the stub sides
    # on worker processes (one per core)
    real_jobs = [(c, gs) for c in controllers for gs in sets
                 if _cache_key(gs, c, key) not in cache and real_have_server and not a.tables_from]
    with ThreadPoolExecutor(max_workers=max(1, a.real_servers)) as ex:
        futures = [ex.submit(real_job, c, gs) for c, gs in real_jobs]
        for c in controllers:
            for gs in sets:
                for v in variants:
                    side = _stub_side(v)
                    if a.tables_from:
                        continue
                    rows, dt = _run(side, kw(c), gs, a.workers)
                    results[(c, side, gs.name)] = outcomes_from_json(rows)
                    wall[side] = wall.get(side, 0.0) + dt
                    print(f"  done {side} {c or 'set template'} {gs.name} in {dt:.1f} s", flush=True)
        for f in futures:
            f.result()
    for c in controllers:
        for gs in sets:
            if _cache_key(gs, c, key) in cache and not a.tables_from:
                results[(c, "real", gs.name)] = outcomes_from_json(cache[_cache_key(gs, c, key)])
    print("\n| controller | variant | set | n | Spearman | falls agree | falls real / stub | walk on both | "
          "speed stub-real mean | mean abs |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    docs_written = False
    pooled_rows: list[str] = []
    for c in controllers:
        for v in variants:
            side = _stub_side(v)
            pools: dict[str, tuple[list[GaitOutcome], list[GaitOutcome]]] = {}
            for gs in sets:
                if (c, "real", gs.name) not in results or (c, side, gs.name) not in results:
                    continue
                r, s = results[(c, "real", gs.name)], results[(c, side, gs.name)]
                pool = "validation" if gs.name in a.validation else "calibration"
                pr, ps = pools.setdefault(pool, ([], []))
                pr += [dataclasses.replace(o, name=f"{gs.name}/{o.name}") for o in r]
                ps += [dataclasses.replace(o, name=f"{gs.name}/{o.name}") for o in s]
                _row(c, v, gs.name, agreement(s, r))
            for pool, (pr, ps) in pools.items():
                pooled_rows.append(_row(c, v, f"**all {pool}**", agreement(ps, pr)))
                if a.doc and not docs_written and pool == "calibration":
                    _write_doc(Path(a.doc), v, ps, pr, a)
                    docs_written = True
    if a.write and pooled_rows:
        head = ("| controller | stub physics | pool | gaits | Spearman | falls agree | falls real / stub | "
                "walk on both | speed stub − real mean | mean abs |")
        write_block(Path(a.write), [head, "|---|---|---|---|---|---|---|---|---|---|", *pooled_rows],
                    marker="controllers")
        print(f"(written into {a.write})")
    if a.out and not a.tables_from:
        Path(a.out).write_text(json.dumps({f"{k[0] or ''}|{k[1]}|{k[2]}": outcomes_to_json(x)
                                           for k, x in results.items()}))
    print("\nwall s per server:", {k: round(x, 1) for k, x in wall.items()})
    return 0


def _write_doc(path: Path, variant: str, stub: list[GaitOutcome], real: list[GaitOutcome],
               a: argparse.Namespace) -> None:
    """The per-gait table of ``variant`` against the real server, and its scatter plot beside it."""
    from trainer.instruments.compare import plot_comparison, table_text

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


def _row(controller: str | None, variant: str, name: str, ag) -> str:  # noqa: ANN001
    """Print and return one Markdown row of the table."""
    row = (f"| {controller or 'set template'} | {variant or 'calibrated'} | {name} | {ag.n} |"
           f" {ag.spearman:.3f} | {ag.fall_agreement * 100:.0f} % | "
           f"{ag.falls_b} / {ag.falls_a} | {ag.both_walk} | {ag.speed_diff_mean_m_s:+.3f} | "
           f"{ag.speed_diff_abs_m_s:.3f} |")
    print(row, flush=True)
    return row


if __name__ == "__main__":
    raise SystemExit(main())
