"""Does a robot walk the same bits with other robots in its world (separate solver islands)?

Drives robot A through bench_physics' stepping gait (the same commands from the same states)
alone in a ``NaoWorld``, then with ``--others`` more robots stepping far away (no contacts
between them: their own solver islands), and prints how far A's joint positions drift from
the solo run per cycle, with the world's mean inertia (the solver's tolerance scale) as
compiled and set to the solo world's. Also the time per cycle of each world.

    python bench/bench_batched_world.py [--cycles 600] [--others 1]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from bench_physics import crouch_targets_deg, stepping_targets_deg  # this folder (run as a script)

from server_stub.physics.world import NaoWorld


def drive(world: NaoWorld, rids: list[int], cycles: int) -> tuple[np.ndarray, float]:
    """Robot ``rids[0]``'s joint positions after each cycle (all robots stepping, each with its own
    phase, PD and the one-cycle delay), and the wall time per cycle, s."""
    queued: dict[int, dict[str, float] | None] = dict.fromkeys(rids)
    trace = []
    first = world._robot(rids[0]).qpos_adrs
    t0 = time.perf_counter()
    for k in range(cycles):
        for r in rids:
            cmd = queued[r]
            if cmd is not None:
                world.set_joint_velocities(r, cmd)
        world.step_cycle()
        for i, r in enumerate(rids):
            ang = world.joint_angles_deg(r)
            tgt = stepping_targets_deg((k - 50) * 0.02 + 0.13 * i) if k >= 50 else crouch_targets_deg()
            queued[r] = {n: 20.0 * math.radians(tgt[n] - ang[n]) for n in tgt}
        trace.append(world.data.qpos[first].copy())
    return np.array(trace), (time.perf_counter() - t0) / cycles


def world_of(robots: int) -> tuple[NaoWorld, list[int]]:
    world = NaoWorld()
    rids = [world.add_robot(0, (-5.0 + 10.0 * (i % 2), 5.0 * (i // 2), 0.385), yaw_deg=-90.0) for i in range(robots)]
    return world, rids


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=600)
    ap.add_argument("--others", type=int, default=1)
    args = ap.parse_args()
    solo, rids = world_of(1)
    ref, dt_solo = drive(solo, rids, args.cycles)
    print(f"robot A alone: {dt_solo * 1e6:.0f} us/cycle, {int(solo.data.nisland)} solver islands")
    for same_inertia in (False, True):
        world, rids = world_of(1 + args.others)
        note = "as compiled"
        if same_inertia:
            world.model.stat.meaninertia = solo.model.stat.meaninertia
            note = "set to the solo world's"
        trace, dt = drive(world, rids, args.cycles)
        diff = np.abs(trace - ref).max(axis=1)
        first = int(np.argmax(diff > 0)) if bool((diff > 0).any()) else None
        print(f"with {args.others} more (mean inertia {note}): {dt * 1e6:.0f} us/cycle "
              f"({dt * 1e6 / (1 + args.others):.0f} per robot), {int(world.data.nisland)} islands; A's joints "
              f"{'the same bits' if first is None else f'differ from cycle {first} on'}: |dq| "
              f"{diff[min(first or 0, len(diff) - 1)]:.1e} rad then, {diff.max():.1e} rad at most")


if __name__ == "__main__":
    main()
