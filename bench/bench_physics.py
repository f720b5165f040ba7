"""Benchmark and sanity check of ``NaoWorld`` physics (no protocol).

Prints, for each substep given:
* standing robot: us per 0.02 s cycle, MuJoCo steps per second, simulated s per wall s;
* stepping robot (a hand-made sinusoidal gait, PD v = 20*(target - angle) with the server's
  one-cycle action delay): the same timing plus the walked distance, speed and whether it fell;
* optionally two worlds in two processes side by side (``--two-proc``).

* a world of ``--robots`` NAOs (default 22, a full game) all stepping: ms per cycle.

Usage: ``python bench/bench_physics.py [--substeps 0.002,0.005] [--seconds 20] [--two-proc] [--robots 22]``.
"""

from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import time

import numpy as np

from server_stub.physics.world import NaoWorld


def stepping_targets_deg(t_s: float, period_s: float = 0.5, ch: float = 18.0, ck: float = -36.0,
                         amp: float = 10.0, lift: float = 22.0) -> dict[str, float]:
    """A simple alternating stepping gait (not a product gait): hip pitch ch ± amp*sin, knee lift in swing,
    ankle keeping the sole parallel to the torso, arms down."""
    out: dict[str, float] = {"raj1": -90.0, "laj1": -90.0, "raj2": 0.0, "laj2": 0.0}
    for side, phase0 in (("l", 0.0), ("r", math.pi)):
        ph = 2 * math.pi * t_s / period_s + phase0
        hip = ch + amp * math.sin(ph)
        knee = ck - lift * max(0.0, math.cos(ph))
        out[f"{side}lj3"] = hip
        out[f"{side}lj4"] = knee
        out[f"{side}lj5"] = -(hip + knee)
        out[f"{side}lj1"] = 0.0
        out[f"{side}lj2"] = 0.0
        out[f"{side}lj6"] = 0.0
    return out


def crouch_targets_deg(ch: float = 18.0, ck: float = -36.0) -> dict[str, float]:
    """The gait's mean posture (both feet flat)."""
    out = stepping_targets_deg(0.0, ch=ch, ck=ck, amp=0.0, lift=0.0)
    return out


def run_gait(world: NaoWorld, rid: int, seconds: float, gain: float = 20.0, warmup_s: float = 1.0,
             target_fn=stepping_targets_deg) -> dict[str, float]:
    """Drive robot ``rid`` with PD velocity commands (one-cycle delay like the real server).

    First ``warmup_s`` moves to the crouch, then the gait runs for ``seconds``. Returns distance,
    speed, lateral drift, fall flag and the torso height at the end.
    """
    queued: dict[str, float] | None = None
    cycles_warm = int(round(warmup_s / world.cycle_s))
    cycles = int(round(seconds / world.cycle_s))
    start = None
    fell_at = None
    for k in range(cycles_warm + cycles):
        if queued is not None:
            world.set_joint_velocities(rid, queued)
        world.step_cycle()
        ang = world.joint_angles_deg(rid)  # the perception of this cycle
        if k < cycles_warm:
            tgt = crouch_targets_deg()
        else:
            if start is None:
                start = world.torso_pos_m(rid)
            tgt = target_fn((k - cycles_warm) * world.cycle_s)
        queued = {n: gain * math.radians(tgt[n] - ang[n]) for n in tgt}
        up_z = world.body_poses(rid)["torso"][2, 2] if k % 10 == 0 else 1.0
        if fell_at is None and (world.torso_pos_m(rid)[2] < 0.25 or up_z < 0.6):
            fell_at = world.sim_time_s
            break
    end = world.torso_pos_m(rid)
    assert start is not None
    walked_s = (fell_at - warmup_s) if fell_at is not None else seconds
    fwd = float(end[0] - start[0])  # robot faces +x
    return {
        "distance_m": fwd,
        "speed_m_s": fwd / max(walked_s, 1e-9),
        "drift_m": float(end[1] - start[1]),
        "fell_at_s": float("nan") if fell_at is None else fell_at,
        "torso_z_m": float(end[2]),
    }


def _timed(fn) -> tuple[float, object]:
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def bench_one(substep_s: float, seconds: float) -> dict[str, float]:
    w = NaoWorld(substep_s=substep_s)
    w.add_robot(0, (-5.0, 0.0, 0.385), yaw_deg=-90.0)
    n = int(round(seconds / w.cycle_s))
    dt_stand, _ = _timed(lambda: [w.step_cycle() for _ in range(n)])
    w2 = NaoWorld(substep_s=substep_s)
    r2 = w2.add_robot(0, (-5.0, 0.0, 0.385), yaw_deg=-90.0)
    dt_walk, res = _timed(lambda: run_gait(w2, r2, seconds))
    walked_cycles = w2.cycle
    res = dict(res)  # type: ignore[arg-type]
    res.update(
        substep_s=substep_s,
        stand_us_per_cycle=dt_stand / n * 1e6,
        stand_steps_per_s=n * w._nsub / dt_stand,
        stand_sim_s_per_wall_s=seconds / dt_stand,
        walk_us_per_cycle=dt_walk / walked_cycles * 1e6,
        walk_sim_s_per_wall_s=walked_cycles * w2.cycle_s / dt_walk,
    )
    return res


def warm_start_ab(substep_s: float, seconds: float, gain: float = 20.0) -> dict[str, float]:
    """The solver warm-start prediction on and off, timed on the very same states.

    Walks the stepping gait with the prediction on; every cycle is run twice from the same saved state
    (on, then off, the order alternating), so both see identical physics and the same machine phase.
    Returns mean us per cycle for each and their ratio, plus the largest relative difference of the
    joint velocities the two reach (the solver's tolerance).
    """
    w = NaoWorld(substep_s=substep_s)
    rid = w.add_robot(0, (-5.0, 0.0, 0.385), yaw_deg=-90.0)
    cycles = int(round(seconds / w.cycle_s))
    t_on = t_off = 0.0
    worst = 0.0
    for k in range(cycles):
        ang = w.joint_angles_deg(rid)
        tgt = stepping_targets_deg(k * w.cycle_s) if k >= 50 else crouch_targets_deg()
        cmd = {n: gain * math.radians(tgt[n] - ang[n]) for n in tgt}
        state = w.save_state()
        qvel = {}
        for flag in ((True, False) if k % 2 == 0 else (False, True)):
            w.restore_state(state)
            w.predict_warm_start = flag
            w.set_joint_velocities(rid, cmd)
            t0 = time.perf_counter()
            w.step_cycle()
            dt = time.perf_counter() - t0
            if flag:
                t_on += dt
            else:
                t_off += dt
            qvel[flag] = w.data.qvel.copy()
        worst = max(worst, float(np.max(np.abs(qvel[True] - qvel[False])) / max(np.max(np.abs(qvel[False])), 1e-9)))
        if not (k % 2):  # continue from the predicted run
            w.restore_state(state)
            w.predict_warm_start = True
            w.set_joint_velocities(rid, cmd)
            w.step_cycle()
    return {"on_us": t_on / cycles * 1e6, "off_us": t_off / cycles * 1e6, "ratio": t_off / t_on, "worst_rel": worst}


def bench_many(n_robots: int, seconds: float, substep_s: float, gain: float = 20.0) -> dict[str, float]:
    """``n_robots`` NAOs in one world (columns at x = -13 and 0, rows 2 m apart in y), all stepping
    the gait, facing +x: us per cycle, simulated s per wall s and how many are still upright."""
    w = NaoWorld(substep_s=substep_s)
    rids = [w.add_robot(0, (-13.0 + 13.0 * (i // 11), -10.0 + 2.0 * (i % 11), 0.385), yaw_deg=-90.0)
            for i in range(n_robots)]
    cycles = int(round(seconds / w.cycle_s))
    queued: list[dict[str, float] | None] = [None] * n_robots  # the server's one-cycle action delay
    t0 = time.perf_counter()
    for k in range(cycles):
        for i, rid in enumerate(rids):
            if queued[i] is not None:
                w.set_joint_velocities(rid, queued[i])  # type: ignore[arg-type]
        w.step_cycle()
        for i, rid in enumerate(rids):
            ang = w.joint_angles_deg(rid)
            tgt = stepping_targets_deg((k - 50) * w.cycle_s) if k >= 50 else crouch_targets_deg()
            queued[i] = {n: gain * math.radians(tgt[n] - ang[n]) for n in tgt}
    dt = time.perf_counter() - t0
    upright = sum(1 for rid in rids if w.torso_pos_m(rid)[2] > 0.25)
    return {"us_per_cycle": dt / cycles * 1e6, "sim_s_per_wall_s": seconds / dt, "upright": upright,
            "islands": int(w.data.nisland)}


def _proc(args: tuple[float, float]) -> dict[str, float]:
    return bench_one(*args)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--substeps", default="0.002,0.005", help="comma-separated substeps (s)")
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--two-proc", action="store_true", help="also run two worlds in two processes at once")
    ap.add_argument("--robots", type=int, default=22, help="robots in the many-robot world (0 = skip it)")
    args = ap.parse_args()
    for sub in (float(s) for s in args.substeps.split(",")):
        r = bench_one(sub, args.seconds)
        print(
            f"substep {sub * 1e3:.1f} ms | standing: {r['stand_us_per_cycle']:.0f} us/cycle, "
            f"{r['stand_steps_per_s']:.0f} steps/s, {r['stand_sim_s_per_wall_s']:.0f} sim s/wall s | stepping: "
            f"{r['walk_us_per_cycle']:.0f} us/cycle, {r['walk_sim_s_per_wall_s']:.0f} sim s/wall s, "
            f"distance {r['distance_m']:.2f} m, speed {r['speed_m_s']:.3f} m/s, drift {r['drift_m']:.2f} m, "
            f"fell at {r['fell_at_s']:.2f} s, torso z {r['torso_z_m']:.3f} m"
        )
        ab = warm_start_ab(sub, min(args.seconds, 10.0))
        print(
            f"  solver warm start from the new commands, same states: {ab['on_us']:.0f} us/cycle on, "
            f"{ab['off_us']:.0f} off ({ab['ratio']:.2f}x); joint velocities agree to {ab['worst_rel']:.1e} (relative)"
        )
        if args.two_proc:
            with mp.get_context("spawn").Pool(2) as pool:
                rs = pool.map(_proc, [(sub, args.seconds)] * 2)
            print(
                "  two processes side by side: standing "
                + ", ".join(f"{x['stand_sim_s_per_wall_s']:.0f}" for x in rs)
                + " sim s/wall s; stepping "
                + ", ".join(f"{x['walk_sim_s_per_wall_s']:.0f}" for x in rs)
                + f" sim s/wall s (sum {sum(x['walk_sim_s_per_wall_s'] for x in rs):.0f})"
            )
        if args.robots:
            many = bench_many(args.robots, min(args.seconds, 4.0), sub)
            print(
                f"  {args.robots} robots stepping in one world: {many['us_per_cycle'] / 1e3:.1f} ms/cycle, "
                f"{many['sim_s_per_wall_s']:.2f} sim s/wall s (real time needs 1), {many['upright']} upright, "
                f"{many['islands']} solver islands"
            )


if __name__ == "__main__":
    main()
