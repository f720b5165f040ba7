"""The shipped gait of every NAO type on the stub and on a real rcssserver3d, and the sim-vs-real
instrument per type: the README's "Every robot type" table.

    python bench/robot_types.py [--types 0 1 2 3 4] [--repeats-instrument 3] [--walks-only] [--write README.md]

For each type N (each on the trainer's own stub and on a local real rcssserver3d 0.7.3 at once,
``$RCSSSERVER3D`` or PATH; the real half is left out without one):

* the shipped gait (``gaits/paper-ga.yaml`` for type 0, ``gaits/typeN.yaml``) from 10 jittered 77 s
  starts, seed 2 — what ``tfswalk evaluate GAIT --robot-type N [--real-server] --repeats 10 --seed 2``
  walks;
* the instrument: ``gaits/sets/random40.yaml`` (random Table I gaits) and the type's own stub GA
  history ``gaits/sets/typeN-stub-ga-history.yaml`` (type 0: ``stub-ga-history.yaml``) in 20 s
  trials, ``--repeats-instrument`` jittered starts per gait (seed 1), robot type N on both servers —
  what ``tfswalk compare SETS... --robot-type N --repeats R`` walks; Spearman and fall agreement
  over both sets pooled.

``--walks-only`` reruns only the shipped gaits (after new gaits were shipped) and keeps each type's
stored instrument figures. The figures of each type are kept in ``docs/robot-types/typeN.json``;
``--write README.md`` puts the table of every type found there between the README's ``<!-- types:begin -->`` and
``<!-- types:end -->`` lines (types not rerun keep their stored figures).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from readme_results import servers_here, write_block  # noqa: E402  (bench/ is on the path: the script's folder)

from trainer.instruments.compare import (  # noqa: E402
    GaitOutcome,
    SideSpec,
    agreement,
    outcomes_from_json,
    outcomes_to_json,
    run_side,
)
from trainer.instruments.gait_set import load_gait_set  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
STORE = ROOT / "docs" / "robot-types"


def gait_path(robot_type: int) -> str:
    """The repository's shipped gait of ``robot_type`` (relative to the repository)."""
    return "gaits/paper-ga.yaml" if robot_type == 0 else f"gaits/type{robot_type}.yaml"


def instrument_sets(robot_type: int) -> tuple[str, ...]:
    """The instrument's gait sets of ``robot_type`` (relative to the repository)."""
    own = "gaits/sets/stub-ga-history.yaml" if robot_type == 0 else f"gaits/sets/type{robot_type}-stub-ga-history.yaml"
    return ("gaits/sets/random40.yaml", own)


def _side(server: str, robot_type: int, repeats_instrument: int, instrument: bool = True) -> dict[str, Any]:
    walk = run_side(SideSpec(server=server, trial="paper", trial_duration_s=None, repeats=10, seed=2,
                             robot_type=robot_type), load_gait_set(ROOT / gait_path(robot_type)))[0]
    inst: list[GaitOutcome] = []
    for path in instrument_sets(robot_type) if instrument else ():
        gs = load_gait_set(ROOT / path)
        res = run_side(SideSpec(server=server, trial_duration_s=20.0, repeats=repeats_instrument, seed=1,
                                robot_type=robot_type), gs)
        inst += [dataclasses.replace(o, name=f"{gs.name}/{o.name}") for o in res]
    return {"walk": outcomes_to_json([walk]), "instrument": outcomes_to_json(inst)}


def _fmt_walk(row: dict[str, Any]) -> str:
    o = outcomes_from_json([row])[0]
    dev = statistics.fmean(abs(d) for d in o.deviation_m)
    return (f"{o.mean_speed_m_s:.3f} m/s, {statistics.fmean(o.distance_m):.1f} m, sideways {dev:.2f} m, "
            f"falls {sum(o.fell)}/{len(o.fell)}")


def table(stored: dict[int, dict[str, Any]]) -> list[str]:
    """The README's table: a row per stored type."""
    lines = ["| type | shipped gait | stub, 77 s, 10 jittered starts | real rcssserver3d 0.7.3, the same starts | "
             "instrument, 20 s (random40 + the type's stub GA history) |", "|---|---|---|---|---|"]
    for t in sorted(stored):
        d = stored[t]
        real = d.get("real")
        inst = "no real server"
        if real is not None:
            ag = agreement(outcomes_from_json(real["instrument"]), outcomes_from_json(d["stub"]["instrument"]))
            inst = (f"Spearman {ag.spearman:.2f}, falls agree {100 * ag.fall_agreement:.0f} % (real {ag.falls_a} / "
                    f"stub {ag.falls_b} of {ag.n}; {d['repeats_instrument']} start(s) per gait)")
        lines.append(f"| {t} | `{gait_path(t)}` | {_fmt_walk(d['stub']['walk'][0])} | "
                     f"{_fmt_walk(real['walk'][0]) if real else '—'} | {inst} |")
    lines += ["", "Each row: `tfswalk evaluate GAIT --robot-type N --repeats 10 --seed 2` (stub) and the same with "
              "`--real-server`; `tfswalk compare gaits/sets/random40.yaml gaits/sets/typeN-stub-ga-history.yaml "
              "--robot-type N --repeats R` (type 0: `stub-ga-history.yaml`; R in the column). "
              "Rerun: `python bench/robot_types.py --write README.md`."]
    return lines


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--types", type=int, nargs="*", default=[0, 1, 2, 3, 4], help="types to rerun (none: only write)")
    ap.add_argument("--repeats-instrument", type=int, default=3, help="starts per instrument gait")
    ap.add_argument("--write", metavar="README", help="also write the table into this README")
    ap.add_argument("--walks-only", action="store_true",
                    help="rerun only the shipped gaits' walks; keep each type's stored instrument figures")
    a = ap.parse_args()
    servers = servers_here()
    STORE.mkdir(parents=True, exist_ok=True)
    for t in a.types:
        # one thread per server: a stub side walks on its own worker processes, a real side on its server
        with ThreadPoolExecutor(len(servers)) as ex:
            sides = list(ex.map(lambda s, t=t: _side(s, t, a.repeats_instrument, not a.walks_only), servers))
        data: dict[str, Any] = dict(zip(servers, sides, strict=True))
        data["repeats_instrument"] = a.repeats_instrument
        stored_path = STORE / f"type{t}.json"
        if a.walks_only and stored_path.is_file():  # the instrument as it was measured before
            before = json.loads(stored_path.read_text())
            data["repeats_instrument"] = before["repeats_instrument"]
            for server in servers:
                if server in before:
                    data[server]["instrument"] = before[server]["instrument"]
        (STORE / f"type{t}.json").write_text(json.dumps(data) + "\n", encoding="utf-8")
        print("\n".join(table({t: data})[:3]), flush=True)
    stored = {int(p.stem[4:]): json.loads(p.read_text()) for p in sorted(STORE.glob("type[0-9].json"))}
    block = table(stored)
    print("\n".join(block))
    if a.write:
        write_block(Path(a.write), block, marker="types")
        print(f"(written into {a.write})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
