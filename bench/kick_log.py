"""The ``kick`` probe's leg and ball, cycle by cycle, on one server (a physics figure, not a speed one).

Walks the ``kick`` probe of ``trainer/instruments/probes_ball.py`` (the standing robot, the ball 1 cm
in front of its right toe, the right leg drawn back for 0.4 s, then swung forward for 0.3 s) and
prints, every cycle, the game time (s), the right hip pitch, knee and ankle pitch (rlj3, rlj4, rlj5,
deg, as perceived) and every ball centre the monitor sent in that cycle (m), each with its frame's game
time (the real server's monitor frames come in bursts). Comparing two servers
shows whether they differ in how the leg moves under load or in how the ball answers the foot.

    python bench/kick_log.py stub [--physics contact_law=ode ...]
    RCSSSERVER3D=/path/to/rcssserver3d python bench/kick_log.py real
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from agent.protocol.timing import CYCLE_S  # noqa: E402
from trainer.instruments.probe_rig import ProbeRig  # noqa: E402
from trainer.instruments.probes_ball import (  # noqa: E402
    KICK_BACK_DEG,
    KICK_BACK_S,
    KICK_SWING_DEG,
    KICK_SWING_S,
    place_for_kick,
)

LEG = ("rlj3", "rlj4", "rlj5")


def _row(rig: ProbeRig, phase: str) -> str:
    a = rig.world.joint_angles_deg
    balls = [(s.game_time_s, s.ball_pos_m) for s in rig.monitor.pop_snapshots() if s.ball_pos_m is not None]
    ball_text = " ".join(f"{t:.2f}:({b[0]:.3f}, {b[1]:.3f}, {b[2]:.3f})" for t, b in balls)
    return f"{phase:5s} {rig.world.sim_time_s:7.2f} " + " ".join(f"{a[n]:6.1f}" for n in LEG) + f"  {ball_text}"


def kick_log(rig: ProbeRig) -> list[str]:
    """The probe's phases as printed rows (see the module docstring)."""
    place_for_kick(rig)
    rows: list[str] = []
    rig.monitor.pop_snapshots()
    swing = {**rig.zero, **KICK_SWING_DEG}
    phases = (("back", rig.hold({**rig.stand, **KICK_BACK_DEG}), round(KICK_BACK_S / CYCLE_S)),
              ("swing", lambda w: swing, round(KICK_SWING_S / CYCLE_S)), ("hold", rig.hold(), round(3.5 / CYCLE_S)))
    for phase, script, cycles in phases:
        rig.behaviour.script = script
        for _ in range(cycles):
            rig.cycle()
            rows.append(_row(rig, phase))
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("server", choices=("stub", "real"))
    ap.add_argument("--physics", action="append", default=[], metavar="K=V", help="a stub physics setting")
    args = ap.parse_args(argv)
    if args.server == "stub":
        from server_stub.config import StubSettings
        from server_stub.launcher import StubProcess

        server = StubProcess.start(extra_args=StubSettings(physics=tuple(args.physics)).args())
    else:
        from trainer.engines.rcssserver3d import RealServer, find_rcssserver3d

        server = RealServer.start(find_rcssserver3d(None))
    with server:
        rig = ProbeRig(server.host, server.agent_port, server.monitor_port)
        try:
            print("phase  time_s   rlj3   rlj4   rlj5  ball centres (m)")
            for row in kick_log(rig):
                print(row)
        finally:
            rig.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
