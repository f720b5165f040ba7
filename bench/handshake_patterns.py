"""Sync-mode handshake patterns on the stub and on the real rcssserver3d, side by side.

    python bench/handshake_patterns.py [--tries N] [--pattern NAME ...] [--real] [--record]

Every pattern of :data:`trainer.instruments.handshake_probe.PATTERNS` is run ``--tries`` times against a
fresh stub (``tfswalk stub --sync`` as a process), and with ``--real`` against a fresh real
server (``$RCSSSERVER3D``, sync mode) each time. It prints, per pattern and server, how many
tries completed and the figures of :func:`trainer.instruments.handshake_probe.summarise` (the most common
value over the tries, and the range of the wall time to the first perception).
``--record`` writes the real server's summaries to ``tests/fixtures/handshake/<pattern>.json``,
which the tests replay against the stub.
"""

from __future__ import annotations

import argparse
import collections
import json
import statistics
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from server_stub.launcher import StubProcess  # noqa: E402
from trainer.instruments.handshake_probe import PATTERNS, pattern_digest, run_pattern, summarise  # noqa: E402

FIXTURES = Path(__file__).resolve().parents[1] / "tests" / "fixtures" / "handshake"


def _run_on(kind: str, pattern: str, deadline_s: float) -> dict[str, Any]:
    if kind == "real":
        from trainer.engines.rcssserver3d import RealServer

        server: Any = RealServer.start(mode="sync", rules="standard")
    else:
        server = StubProcess.start(extra_args=["--sync", "--no-vision"])
    try:
        return summarise(run_pattern(pattern, server.host, server.agent_port, deadline_s=deadline_s))
    finally:
        server.stop()


def _typical(summaries: list[dict[str, Any]]) -> dict[str, Any]:
    """Per client: the most common value of each figure, and the first-perception range."""
    out: dict[str, Any] = {}
    for name in summaries[0]["clients"]:
        rows = [s["clients"][name] for s in summaries]
        fig: dict[str, Any] = {}
        for key in ("handshake", "lockstep_cycles"):
            fig[key] = json.loads(collections.Counter(json.dumps(r[key]) for r in rows).most_common(1)[0][0])
        fig["team_reported"] = collections.Counter(r["team_reported"] for r in rows).most_common(1)[0][0]
        fig["lockstep_first_frames"] = collections.Counter(
            r["lockstep_frames"][0] if r["lockstep_frames"] else 0 for r in rows).most_common(1)[0][0]
        firsts = [r["first_perception_wall_s"] for r in rows if r["first_perception_wall_s"] is not None]
        fig["first_perception_wall_s"] = ([round(min(firsts), 3), round(statistics.median(firsts), 3),
                                           round(max(firsts), 3)] if firsts else None)
        fig["errors"] = sorted({r["error"] for r in rows if r["error"]})
        out[name] = fig
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tries", type=int, default=3)
    ap.add_argument("--pattern", action="append", choices=sorted(PATTERNS))
    ap.add_argument("--real", action="store_true", help="also run on the real server ($RCSSSERVER3D)")
    ap.add_argument("--no-stub", action="store_true")
    ap.add_argument("--record", action="store_true", help="write the real summaries to tests/fixtures/handshake/")
    ap.add_argument("--deadline", type=float, default=20.0, help="seconds per pattern run")
    args = ap.parse_args(argv)
    kinds = ([] if args.no_stub else ["stub"]) + (["real"] if args.real else [])
    for pattern in args.pattern or list(PATTERNS):
        for kind in kinds:
            runs = [_run_on(kind, pattern, args.deadline) for _ in range(args.tries)]
            done = sum(r["completed"] for r in runs)
            typical = _typical(runs)
            print(f"{pattern:14s} {kind:5s} completed {done}/{len(runs)}")
            for name, fig in typical.items():
                print(f"    {name}: {json.dumps(fig)}")
            if args.record and kind == "real":
                FIXTURES.mkdir(parents=True, exist_ok=True)
                path = FIXTURES / f"{pattern}.json"
                record = {"pattern": pattern, "digest": pattern_digest(pattern),
                          "server": "rcssserver3d 0.7.3, sync mode", "tries": len(runs), "completed": done,
                          "clients": typical}
                path.write_text(json.dumps(record, indent=1) + "\n")
                print(f"    wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
