"""Rerun the README's Results table: every headline figure on the stub and on a real rcssserver3d.

    python bench/readme_results.py [--quick] [--walks-only] [--write README.md]

Walks (robot type 0; every type's shipped gait: ``bench/robot_types.py``), each on the trainer's
own stub and on a local real rcssserver3d 0.7.3 (``$RCSSSERVER3D``
or PATH; the real column is left out without one), with the same agent and jittered starts
(seed 2, as ``tfswalk evaluate --repeats 10 --seed 2``):

* ``gaits/paper-ga.yaml`` (the paper's GA run on the stub) over 77 s from 10 starts;
* ``gaits/starter.yaml`` over 20 s from 5 starts;
* the paper-run gait in the league's run challenge (``--trial run``, 20 s);
* the share of random Table I gaits that fall within 20 s (40 gaits, the GA's generation 0).

With both servers it also walks the sim-vs-real instrument's headline figures: the committed
gait sets (``gaits/sets/``, 120 gaits) in 20 s trials, and the stub run's 30 best gaits in 77 s
trials, three jittered starts per gait on each server (a gait falls when at least 2 of its 3 trials
do; Spearman of the mean fitness, fall agreement, speed difference).

Prints the Markdown block the README's Results section shows; ``--write README.md`` also puts it
between the README's ``<!-- results:begin -->`` and ``<!-- results:end -->`` lines. ``--quick``
shortens every trial and the gait sets (a smoke test; never written to the README).
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from trainer.instruments.compare import Agreement, GaitOutcome, SideSpec, agreement, run_side  # noqa: E402
from trainer.instruments.gait_set import GaitSet, load_gait_set  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def _walk(server: str, gait: str, trial: str, duration: float | None, repeats: int, seed: int) -> GaitOutcome:
    """``gait`` walked ``repeats`` times from the starts ``tfswalk evaluate --seed`` uses."""
    gs = load_gait_set(ROOT / gait)
    return run_side(SideSpec(server=server, trial=trial, trial_duration_s=duration, repeats=repeats, seed=seed), gs)[0]


def _random_falls(server: str, duration: float) -> tuple[int, int]:
    res = run_side(SideSpec(server=server, trial_duration_s=duration), load_gait_set(ROOT / "gaits/sets/random40.yaml"))
    return sum(o.falls for o in res), len(res)


#: the instrument's gait sets: (file, trial s) — every committed set at 20 s, the stub run's best at 77 s
INSTRUMENT_SETS = (("real-ga-history", 20.0), ("stub-ga-history", 20.0), ("random40", 20.0),
                   ("omega-starter", 20.0), ("omega-paper-ga", 20.0), ("stub-ga-best", 77.0))


def _instrument_set(name: str, quick: bool) -> GaitSet:
    gs = load_gait_set(ROOT / "gaits" / "sets" / f"{name}.yaml")
    return dataclasses.replace(gs, gaits=gs.gaits[:3]) if quick else gs


#: trials per gait in the instrument (jittered starts, seed 1 as ``bench/calibrate_stub.py --repeats 3``)
INSTRUMENT_REPEATS = 3


def _instrument(server: str, quick: bool) -> dict[str, list[GaitOutcome]]:
    """Every instrument set walked from ``INSTRUMENT_REPEATS`` starts per gait (gait names prefixed with the set's)."""
    out: dict[str, list[GaitOutcome]] = {}
    for name, duration in INSTRUMENT_SETS:
        res = run_side(SideSpec(server=server, trial_duration_s=2.0 if quick else duration,
                                repeats=1 if quick else INSTRUMENT_REPEATS),
                       _instrument_set(name, quick))
        out[name] = [dataclasses.replace(o, name=f"{name}/{o.name}") for o in res]
    return out


def _side(server: str, quick: bool, instrument: bool) -> dict[str, Any]:
    d77, d20 = (10.0, 5.0) if quick else (None, 20.0)
    return {
        "paper": _walk(server, "gaits/paper-ga.yaml", "paper", d77, 3 if quick else 10, 2),
        "starter": _walk(server, "gaits/starter.yaml", "paper", d20, 2 if quick else 5, 2),
        "run": _walk(server, "gaits/paper-ga.yaml", "run", 5.0 if quick else None, 1, 2),
        "random": _random_falls(server, d20),
        "instrument": _instrument(server, quick) if instrument else {},
    }


def _fmt_agreement(ag: Agreement) -> str:
    """``ag`` of real (a) against stub (b): its speed difference is real - stub."""
    return (f"Spearman {ag.spearman:.2f}, falls agree {100 * ag.fall_agreement:.0f} % "
            f"(real {ag.falls_a} / stub {ag.falls_b} of {ag.n}), speed of the {ag.both_walk} gaits that walk "
            f"on both {-ag.speed_diff_mean_m_s:+.3f} m/s faster on the stub (mean abs {ag.speed_diff_abs_m_s:.3f})")


def results_block(out: dict[str, dict[str, Any]]) -> list[str]:
    """The README's Results block: the table (a column per server) and the instrument's figures."""
    servers = list(out)
    lines = ["| figure | " + " | ".join("stub" if s == "stub" else "real rcssserver3d 0.7.3" for s in servers) + " |",
             "|---" * (len(servers) + 1) + "|"]
    rows = [
        ("`gaits/paper-ga.yaml` (type 0), 77 s, 10 jittered starts", lambda r: _fmt_walks(r["paper"])),
        ("`gaits/starter.yaml` (type 0), 20 s, 5 starts", lambda r: _fmt_walks(r["starter"])),
        ("run challenge (`--trial run`), paper-run gait", lambda r: f"{r['run'].distance_m[0]:.2f} m in "
         f"{r['run'].sim_time_s[0]:.1f} s, score {r['run'].fitness[0]:.2f}"),
        ("random Table I gaits that fall within 20 s", lambda r: f"{r['random'][0]} of {r['random'][1]}"),
    ]
    for label, fn in rows:
        lines.append(f"| {label} | " + " | ".join(fn(out[s]) for s in servers) + " |")
    if "real" in out and out["real"]["instrument"]:
        real, stub = out["real"]["instrument"], out["stub"]["instrument"]
        short = [n for n, d in INSTRUMENT_SETS if d < 77.0]
        pooled = agreement([o for n in short for o in real[n]], [o for n in short for o in stub[n]])
        long = agreement(real["stub-ga-best"], stub["stub-ga-best"])
        lines += ["", "How close the stub is (the sim-vs-real instrument, "
                  f"{INSTRUMENT_REPEATS} jittered starts per gait on each server, a gait falls when at least half "
                  "of its trials do): the "
                  f"{pooled.n} gaits of `gaits/sets/` in 20 s trials: {_fmt_agreement(pooled)}; the earlier stub run's "
                  f"{long.n} best gaits (`gaits/sets/stub-ga-best.yaml`) in 77 s trials: {_fmt_agreement(long)}."]
    return lines


def servers_here(executable: str | None = None) -> list[str]:
    """``["stub", "real"]`` when an rcssserver3d is found (``executable``, ``$RCSSSERVER3D`` or PATH),
    else ``["stub"]`` with one line saying why (the bench scripts then leave the real half out)."""
    from trainer.engines.rcssserver3d import find_rcssserver3d

    try:
        find_rcssserver3d(executable)
    except Exception as exc:  # noqa: BLE001 - any reason: no real half
        print(f"(no rcssserver3d: {exc}; the stub only)")
        return ["stub"]
    return ["stub", "real"]


def write_block(readme: Path, block: list[str], marker: str = "results") -> None:
    """Replace the lines between the README's ``<!-- MARKER:begin -->`` / ``<!-- MARKER:end -->``
    lines with ``block`` (also ``bench/robot_types.py``'s ``types`` block)."""
    text = readme.read_text(encoding="utf-8")
    begin, end = f"<!-- {marker}:begin -->", f"<!-- {marker}:end -->"
    if begin not in text or end not in text:
        raise SystemExit(f"{readme}: no {begin} ... {end} lines to write between")
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    readme.write_text(head + begin + "\n" + "\n".join(block) + "\n" + end + tail, encoding="utf-8")


def _instrument_paragraph(readme: Path) -> list[str]:
    """The instrument's paragraph of the README's Results block as it stands (``--walks-only``)."""
    text = readme.read_text(encoding="utf-8")
    block = text.split("<!-- results:begin -->", 1)[1].split("<!-- results:end -->", 1)[0]
    return ["", *(line for line in block.splitlines() if line.startswith("How close the stub is"))]


def _fmt_walks(o: GaitOutcome) -> str:
    dev = statistics.fmean(abs(d) for d in o.deviation_m)
    return (f"{o.mean_speed_m_s:.3f} m/s, {statistics.fmean(o.distance_m):.1f} m in "
            f"{statistics.fmean(o.sim_time_s):.1f} s, sideways (mean abs) {dev:.2f} m, "
            f"falls {sum(o.fell)}/{len(o.fell)}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short trials and sets (a smoke test)")
    ap.add_argument("--write", metavar="README", help="also write the block into this README")
    ap.add_argument("--walks-only", action="store_true",
                    help="walk only the table's rows; with --write keep the README's instrument paragraph")
    a = ap.parse_args()
    servers = servers_here()
    instrument = len(servers) == 2 and not a.walks_only
    # one thread per server: a stub side walks on its own worker processes, a real side on its server
    with ThreadPoolExecutor(len(servers)) as ex:
        out = dict(zip(servers, ex.map(lambda s: _side(s, a.quick, instrument), servers), strict=True))
    block = results_block(out)
    print("\n".join(block))
    if a.write:
        if a.quick:
            raise SystemExit("--quick figures are a smoke test: not written")
        if a.walks_only:
            block += _instrument_paragraph(Path(a.write))
        write_block(Path(a.write), block)
        print(f"(written into {a.write})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
