"""The probe registry and its runners: every low-level response probe by name, what the real
server gave, and the probes run on one server or on both sides of a comparison.

Contract: ``PROBES`` maps a probe's name to its function (a fresh
:class:`~trainer.instruments.probe_rig.ProbeRig` in, named figures out), in the order
:func:`run_probes` runs them; ``EXPECTED`` holds what rcssserver3d 0.7.3 gave, keyed
``"probe.figure"`` (the reference column of :func:`probe_table_text`). :func:`run_probes` runs every
probe (or ``names``) on one server, each with a fresh robot of ``robot_type``; :func:`run_probes_on`
the same on a server named as in ``trainer.instruments.compare.parse_side`` (starting a stub or a
real server for the run); :func:`run_probes_both` both sides of a comparison;
:func:`probe_table_text` the Markdown table of two sides' figures. Every probe drives its robot
with the plain protocol only, so a real server and the stub are measured by the very same bytes.

The probes: ``probes_standing.py`` (motors, joint stops, falls, feet standing), ``probes_walking.py``
(the feet's contact timing and the steering in a walk), ``probes_ball.py`` (the ball); each
module's docstring describes its probes and figures. The rig: ``probe_rig.py``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

from trainer.instruments.probe_rig import ProbeRig
from trainer.instruments.probes_ball import probe_ball_bounce, probe_ball_rebound, probe_ball_roll, probe_kick
from trainer.instruments.probes_standing import (
    probe_arm_track,
    probe_drop,
    probe_foot_slip,
    probe_hip_pitch_hold,
    probe_hip_twist,
    probe_knock_over,
    probe_move_hang,
    probe_speed_clamp,
    probe_stop_release,
)
from trainer.instruments.probes_walking import (
    probe_steer,
    probe_steer_quick,
    probe_steer_yaw,
    probe_steer_yaw_quick,
    probe_step_contact,
    probe_step_contact_quick,
)

PROBES: dict[str, Callable[[ProbeRig], dict[str, float]]] = {
    "hip_pitch_hold": probe_hip_pitch_hold,
    "arm_track": probe_arm_track,
    "speed_clamp": probe_speed_clamp,
    "drop": probe_drop,
    "knock_over": probe_knock_over,
    "move_hang": probe_move_hang,
    "foot_slip": probe_foot_slip,
    "hip_twist": probe_hip_twist,
    "stop_release": probe_stop_release,
    "step_contact": probe_step_contact,
    "step_contact_quick": probe_step_contact_quick,
    "steer": probe_steer,
    "steer_quick": probe_steer_quick,
    "steer_yaw": probe_steer_yaw,
    "steer_yaw_quick": probe_steer_yaw_quick,
    "ball_roll": probe_ball_roll,
    "ball_bounce": probe_ball_bounce,
    "kick": probe_kick,
    "ball_rebound": probe_ball_rebound,
}

#: What the real server should give (rcssserver3d 0.7.3, for the summary's "target" column).
EXPECTED: dict[str, str] = {
    "hip_pitch_hold.llj3_change_deg": "-28.6 ± 3",
    "arm_track.laj1_change_deg": "28.6 ± 3",
    "speed_clamp.max_rate_rad_s": "6.13",
    "drop.settled_z_m": "0.400 (hangs where placed: auto-disable)",
    "move_hang.z_after_move_m": "0.3-0.45",
    "hip_twist.torso_yaw_range_deg": "13-20",
    "stop_release.laj2_change_deg": "25.8",
    "step_contact_quick.both_feet_frac": "0.08-0.11",
    "step_contact_quick.contact_run_cycles": "3.44-3.52",
    "steer.authority_deg_s": "1.4",
    "steer_quick.authority_deg_s": "-0.7 (no steering)",
    "ball_roll.v1_rest_m": "0.68",
    "ball_roll.v3_rest_m": "2.03",
    "ball_bounce.first_rebound_top_m": "0.345",
}


def run_probes(host: str, agent_port: int, monitor_port: int, names: tuple[str, ...] | None = None,
               robot_type: int = 0) -> dict[str, dict[str, float]]:
    """Every probe (or ``names``) on one server, each with a fresh robot of ``robot_type``."""
    out: dict[str, dict[str, float]] = {}
    for name in names or tuple(PROBES):
        rig = ProbeRig(host, agent_port, monitor_port, robot_type)
        try:
            out[name] = PROBES[name](rig)
        finally:
            rig.close()
    return out


def run_probes_on(server: str, rcssserver3d: str | None = None, robot_type: int = 0,
                  names: tuple[str, ...] | None = None) -> dict[str, dict[str, float]]:
    """:func:`run_probes` (every probe, or ``names``) on a server named as in
    ``trainer.instruments.compare.parse_side``."""
    from server_stub.config import StubSettings
    from server_stub.launcher import StubProcess
    from trainer.engines.rcssserver3d import RealServer, find_rcssserver3d
    from trainer.instruments.compare import parse_side
    from trainer.workers.worker import ServerAddress

    kind, args = parse_side(server)
    if kind == "stub":
        with StubProcess.start(extra_args=(*StubSettings().args(), *args)) as stub:
            return run_probes(stub.host, stub.agent_port, stub.monitor_port, names, robot_type)
    if kind == "real":
        with RealServer.start(find_rcssserver3d(rcssserver3d)) as real:
            return run_probes(real.host, real.agent_port, real.monitor_port, names, robot_type)
    addr = ServerAddress.parse(args[0])
    return run_probes(addr.host, addr.agent_port, addr.monitor_port, names, robot_type)


def run_probes_both(a: Any, b: Any, parallel: bool = True) -> tuple[dict[str, Any], dict[str, Any]]:
    """The probes on both sides of a comparison (``trainer.instruments.compare.SideSpec``)."""
    from trainer.instruments.compare import run_pair

    return run_pair(run_probes_on, (a.server, a.rcssserver3d, a.robot_type), (b.server, b.rcssserver3d, b.robot_type),
                    parallel)


def probe_table_text(a_label: str, b_label: str, pa: Mapping[str, Mapping[str, float]],
                     pb: Mapping[str, Mapping[str, float]]) -> str:
    lines = [f"| probe | figure | {a_label} | {b_label} | real 0.7.3 reference |", "|---|---|---|---|---|"]
    for name, figs in pa.items():
        for key, va in figs.items():
            vb = pb.get(name, {}).get(key, math.nan)
            lines.append(f"| {name} | {key} | {va:.3f} | {vb:.3f} | {EXPECTED.get(f'{name}.{key}', '')} |")
    return "\n".join(lines)
