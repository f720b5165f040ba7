"""How much the feet slide on the stub's walk, and how much ODE's force-dependent slip would let them slide
(a physics figure, not a speed one).

rcssserver3d's robot-field contacts have FDS 5e-3: a contact slides at 5e-3 m/s per N of tangential
force (docs/server-facts.md §6.3). The stub's contacts have no FDS, but MuJoCo's soft friction creeps
too. This walks a gait in one process (``trainer.engines.inprocess.InProcessTrial``, the paper trial's
start) and, every cycle after the ramp-in, on a copy of the state with consistent kinematics
(``mj_forward``), takes each foot's loaded contacts with the ground (normal force above ``--min-normal`` N) and compares
* the stub's own creep: the tangential velocity of the contact points (foot velocity at each point),
* ODE's: ``-5e-3 * F`` with F the foot's mean tangential contact force.
Prints the median creep per newton of both, and the slide each would add up to over the walk (per foot,
the mean over its contacts, times the cycle), in all and along the walk.

    python bench/fds_slide.py [--gait gaits/paper-ga.yaml] [--seconds 20] [--min-normal 5]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import mujoco
import numpy as np

from agent.gait.gait_file import load_gait
from agent.protocol.timing import CYCLE_S
from trainer.engines.inprocess import InProcessTrial
from trainer.trials.trial_spec import PAPER_TRIAL

FDS_M_S_PER_N = 5e-3
SKIP_S = 3.0  # the ramp-in (the stand before PlayOn is not walked)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gait", default=str(Path(__file__).resolve().parent.parent / "gaits" / "paper-ga.yaml"))
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--min-normal", type=float, default=5.0, help="contacts with less normal force are skipped, N")
    args = ap.parse_args()
    sim = InProcessTrial(load_gait(args.gait), PAPER_TRIAL)
    sim.start()
    world = sim.world
    rid = world.robot_ids[0]
    heading = math.radians(PAPER_TRIAL.heading_deg)
    forward = np.array([math.cos(heading), math.sin(heading), 0.0])
    f6, v6 = np.zeros(6), np.zeros(6)
    slide = {"stub": [0.0, 0.0], "ode": [0.0, 0.0]}  # [path, along the walk], m
    per_newton: list[float] = []
    start = None
    cycles = 0
    copy: tuple[mujoco.MjModel, mujoco.MjData] | None = None  # one scratch state, made once
    for cycle, _ in enumerate(sim.cycles(args.seconds)):
        if cycle * CYCLE_S < SKIP_S:
            continue
        if start is None:
            start = world.torso_pos_m(rid)
        m = world.model
        if copy is None or copy[0] is not m:
            copy = (m, mujoco.MjData(m))
        d = copy[1]
        mujoco.mj_copyData(d, m, world.data)
        mujoco.mj_forward(m, d)  # positions, velocities and contacts of one instant
        per_foot: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}
        for k in range(d.ncon):
            con = d.contact[k]
            body1, body2 = int(m.geom_bodyid[con.geom1]), int(m.geom_bodyid[con.geom2])
            if (body1 == 0) == (body2 == 0):
                continue  # not a foot-ground contact
            foot = body2 if body1 == 0 else body1
            mujoco.mj_contactForce(m, d, k, f6)  # contact frame, force on geom2
            frame = np.asarray(con.frame).reshape(3, 3)
            normal = frame[0]
            force = frame.T @ f6[:3] * (1.0 if body1 == 0 else -1.0)  # on the foot
            if force @ normal < args.min_normal:
                continue
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, foot, v6, 0)
            point_v = v6[3:] + np.cross(v6[:3], np.asarray(con.pos) - d.xipos[foot])
            f_t = force - normal * (force @ normal)
            v_t = point_v - normal * (point_v @ normal)
            per_foot.setdefault(foot, []).append((f_t, v_t))
            per_newton.append(float(np.linalg.norm(v_t) / max(float(np.linalg.norm(f_t)), 1e-3)))
        for pairs in per_foot.values():
            f_mean = np.mean([f for f, _ in pairs], axis=0)
            v_mean = np.mean([v for _, v in pairs], axis=0)
            for name, step in (("stub", v_mean * CYCLE_S), ("ode", -FDS_M_S_PER_N * f_mean * CYCLE_S)):
                slide[name][0] += float(np.linalg.norm(step))
                slide[name][1] += float(step @ forward)
        cycles += 1
    if start is None or not per_newton:
        raise SystemExit("the walk ended before the measurement began (the gait fell?)")
    walked_m = float((world.torso_pos_m(rid) - start) @ forward)
    print(f"{Path(args.gait).name}: walked {walked_m:.2f} m along the heading in {cycles * CYCLE_S:.1f} s; "
          f"{len(per_newton)} loaded foot contacts")
    print(f"stub's creep: median {1000 * np.median(per_newton):.1f} mm/s per N of tangential force "
          f"(ODE's FDS: {1000 * FDS_M_S_PER_N:.1f})")
    for name, label in (("stub", "the stub's feet slid"), ("ode", "ODE's FDS alone would slide them")):
        path, along = slide[name]
        print(f"{label:34s} {path:5.2f} m in all, {along:+.2f} m along the walk ({100 * along / walked_m:+.1f} %)")


if __name__ == "__main__":
    main()
