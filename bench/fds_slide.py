"""How far ODE's force-dependent slip would let the feet slide on the stub's walk (a physics figure, not a speed one).

rcssserver3d's robot-field contacts have FDS 5e-3: a contact slides at 5e-3 m/s per N of tangential
force (reference §6.3). The stub's contacts do not slide. This walks a gait in one process
(``TrialSimulation``, the paper trial's start) and, every cycle after the ramp-in, takes each foot's
contacts with the ground, their mean tangential force F on the foot (world frame), and the slide
a rigid foot would make under FDS in that cycle, ``-5e-3 * F * 0.02 s``. Prints the total slide and its
component along the walk, against the distance walked.

    python bench/fds_slide.py [--gait gaits/paper-ga.yaml] [--seconds 20]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import mujoco
import numpy as np

from agent.gait.gait_file import load_gait
from agent.protocol.timing import CYCLE_S
from trainer.render import TrialSimulation
from trainer.trial_spec import PAPER_TRIAL

FDS_M_S_PER_N = 5e-3
SKIP_S = 4.0  # settle and ramp-in


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gait", default=str(Path(__file__).resolve().parent.parent / "gaits" / "paper-ga.yaml"))
    ap.add_argument("--seconds", type=float, default=20.0)
    args = ap.parse_args()
    sim = TrialSimulation(load_gait(args.gait), PAPER_TRIAL)
    world = sim.world
    rid = world.robot_ids[0]
    heading = math.radians(PAPER_TRIAL.heading_deg)
    forward = np.array([math.cos(heading), math.sin(heading), 0.0])
    f6 = np.zeros(6)
    slide_total_m = slide_along_m = 0.0
    tangential_n: list[float] = []
    start = None
    cycles = 0
    for cycle, _ in enumerate(sim.cycles(args.seconds)):
        if cycle * CYCLE_S < SKIP_S:
            continue
        if start is None:
            start = world.torso_pos_m(rid)
        m, d = world.model, world.data
        per_foot: dict[int, list[np.ndarray]] = {}
        for k in range(d.ncon):
            con = d.contact[k]
            mujoco.mj_contactForce(m, d, k, f6)  # contact frame, force on geom2
            frame = np.asarray(con.frame).reshape(3, 3)
            force = frame.T @ f6[:3]
            normal = frame[0]
            tangential = force - normal * (force @ normal)
            body1, body2 = m.geom_bodyid[con.geom1], m.geom_bodyid[con.geom2]
            if body1 == 0:
                per_foot.setdefault(int(body2), []).append(tangential)
            elif body2 == 0:
                per_foot.setdefault(int(body1), []).append(-tangential)
            else:
                continue
            tangential_n.append(float(np.linalg.norm(tangential)))
        for forces in per_foot.values():
            slide = -FDS_M_S_PER_N * np.mean(forces, axis=0) * CYCLE_S
            slide_total_m += float(np.linalg.norm(slide))
            slide_along_m += float(slide @ forward)
        cycles += 1
    if start is None or not tangential_n:
        raise SystemExit("the walk ended before the measurement began (the gait fell?)")
    walked_m = float((world.torso_pos_m(rid) - start) @ forward)
    print(f"{Path(args.gait).name}: walked {walked_m:.2f} m along the heading in {cycles * CYCLE_S:.1f} s")
    print(f"tangential force per ground contact: median {np.median(tangential_n):.2f} N, "
          f"p90 {np.percentile(tangential_n, 90):.2f} N")
    print(f"FDS {FDS_M_S_PER_N:g} m/s per N would slide the feet {slide_total_m:.2f} m in all, "
          f"{slide_along_m:+.2f} m along the walk ({100 * slide_along_m / walked_m:+.1f} % of it)")


if __name__ == "__main__":
    main()
