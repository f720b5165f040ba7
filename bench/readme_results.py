"""Rerun the README's Results table: every headline figure on the stub and on a real rcssserver3d.

    python bench/readme_results.py [--quick]

Walks, each on the trainer's own stub and on a local real rcssserver3d 0.7.3 (``$RCSSSERVER3D``
or PATH; the real column is left out without one), with the same agent and jittered starts
(seed 2, as ``tfswalk evaluate --repeats 10 --seed 2``):

* ``gaits/paper-ga.yaml`` (the paper's GA run on the stub) over 77 s from 10 starts;
* ``gaits/starter.yaml`` over 20 s from 5 starts;
* the paper-run gait in the league's run challenge (``--trial run``, 20 s);
* the share of random Table I gaits that fall within 20 s (40 gaits, the GA's generation 0).

Prints the Markdown table the README shows. ``--quick`` shortens every trial (a smoke test).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import statistics
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from trainer.compare import GaitOutcome, SideSpec, run_side  # noqa: E402
from trainer.gait_set import load_gait_set  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def _walk(server: str, gait: str, trial: str, duration: float | None, repeats: int, seed: int) -> GaitOutcome:
    """``gait`` walked ``repeats`` times from the starts ``tfswalk evaluate --seed`` uses."""
    gs = load_gait_set(ROOT / gait)
    return run_side(SideSpec(server=server, trial=trial, trial_duration_s=duration, repeats=repeats, seed=seed), gs)[0]


def _random_falls(server: str, duration: float) -> tuple[int, int]:
    res = run_side(SideSpec(server=server, trial_duration_s=duration), load_gait_set(ROOT / "gaits/sets/random40.yaml"))
    return sum(o.falls for o in res), len(res)


def _side(server: str, quick: bool) -> dict[str, Any]:
    d77, d20 = (10.0, 5.0) if quick else (None, 20.0)
    return {
        "paper": _walk(server, "gaits/paper-ga.yaml", "paper", d77, 3 if quick else 10, 2),
        "starter": _walk(server, "gaits/starter.yaml", "paper", d20, 2 if quick else 5, 2),
        "run": _walk(server, "gaits/paper-ga.yaml", "run", 5.0 if quick else None, 1, 2),
        "random": _random_falls(server, d20),
    }


def _fmt_walks(o: GaitOutcome) -> str:
    dev = statistics.fmean(abs(d) for d in o.deviation_m)
    return (f"{o.mean_speed_m_s:.3f} m/s, {statistics.fmean(o.distance_m):.1f} m in "
            f"{statistics.fmean(o.sim_time_s):.1f} s, sideways (mean abs) {dev:.2f} m, "
            f"falls {sum(o.fell)}/{len(o.fell)}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    servers = ["stub"]
    try:
        from trainer.rcssserver3d import find_rcssserver3d

        find_rcssserver3d()
        servers.append("real")
    except Exception as exc:  # noqa: BLE001 - any reason: no real column
        print(f"(no rcssserver3d: {exc}; stub column only)")
    with mp.get_context("spawn").Pool(len(servers)) as pool:
        out = dict(zip(servers, pool.starmap(_side, [(s, a.quick) for s in servers]), strict=True))
    header = "| figure | " + " | ".join("stub" if s == "stub" else "real rcssserver3d 0.7.3" for s in servers) + " |"
    print(header)
    print("|---" * (len(servers) + 1) + "|")
    rows = [
        ("`gaits/paper-ga.yaml`, 77 s, 10 jittered starts", lambda r: _fmt_walks(r["paper"])),
        ("`gaits/starter.yaml`, 20 s, 5 starts", lambda r: _fmt_walks(r["starter"])),
        ("run challenge (`--trial run`), paper-run gait", lambda r: f"{r['run'].distance_m[0]:.2f} m in "
         f"{r['run'].sim_time_s[0]:.1f} s, score {r['run'].fitness[0]:.2f}"),
        ("random Table I gaits that fall within 20 s", lambda r: f"{r['random'][0]} of {r['random'][1]}"),
    ]
    for label, fn in rows:
        print(f"| {label} | " + " | ".join(fn(out[s]) for s in servers) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
