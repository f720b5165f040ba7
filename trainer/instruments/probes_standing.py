"""Probes of the standing robot: its motors, joint stops, falls and feet on the ground.

Each probe takes a fresh :class:`~trainer.instruments.probe_rig.ProbeRig` (one robot, placed at
``PROBE_XY_M`` facing +x, arms down, legs slightly bent, standing for 2 s under a P hold of its
stand pose) and returns named figures; ``trainer.instruments.probes.PROBES`` lists them by name.

* ``hip_pitch_hold``: ``(lle3 -0.5)`` with every other joint commanded 0, for 1 s: change of
  llj3 (deg; a perfect motor gives -28.65), and the torso height after it.
* ``arm_track``: ``(lae1 1.0)`` for 0.5 s on a free arm: change of laj1 (deg; perfect 28.65).
* ``speed_clamp``: ``(lae1 20)`` from the arm-down pose (far from the stop): the fastest laj1 rate seen
  between two perceptions (rad/s).
* ``drop``: a ``move`` to z = 0.4 m while holding the stand: lowest torso height and the height
  2 s later (m).
* ``knock_over``: both hip pitches driven forward at 4 rad/s for 0.3 s, then all joints 0: time
  until the torso is below 0.25 m or tilted past up_z 0.6 (s), and the resting height (m).
* ``move_hang``: the knocked-over robot, left 2 s still with all joints 0, placed with ``move``
  at (-5, 3, 0.4) rot -90 and left 1 s with all joints 0: torso height and up_z; then one joint
  (``he1``) commanded 0.1 rad/s for 1 s: torso height again.
* ``foot_slip``: standing, both hip rolls swung ±0.3 rad/s alternately (0.5 s each way) for 3 s
  with the feet planted, then held: drift of the torso in the ground plane (m) and yaw (deg).
  (At ±0.6 rad/s both servers topple the robot, which measures the fall, not the slip.)
* ``hip_twist``: standing, the left hip yaw-pitch ``llj1`` swung at ±1 rad/s (0.3 s each way, away
  from its +1° stop first) six times with every other joint commanded 0: the torso's yaw range
  and net yaw change (deg) — how far the planted feet twist on the ground (ODE's force-dependent
  slip lets both feet turn) — and the range llj1 covered (deg; 17.2 when the motor keeps up).
* ``stop_release``: a free arm driven slowly into a stop (``laj2`` at -0.5 rad/s for 0.8 s, against
  its -1° stop), then commanded +1 rad/s for 0.5 s: how far it comes back (deg; the 0.7.3 rule
  ignores a command while the joint is at or past a stop, but ODE's hard stop keeps putting the
  joint back inside, so it comes back at once: about +20).
"""

from __future__ import annotations

import math
import statistics

from agent.protocol.timing import CYCLE_S
from agent.protocol.trainer_commands import wrap_deg
from trainer.instruments.probe_rig import PROBE_XY_M, ProbeRig


def probe_hip_pitch_hold(rig: ProbeRig) -> dict[str, float]:
    rig.place_standing()
    a0 = rig.world.joint_angles_deg["llj3"]
    rig.run(1.0, rig.commands({"llj3": -0.5}))
    rig.run(0.06)  # the pipeline delay: the last commands show two perceptions later
    return {"llj3_change_deg": rig.world.joint_angles_deg["llj3"] - a0, "torso_z_m": rig.torso_z()}


def probe_arm_track(rig: ProbeRig) -> dict[str, float]:
    rig.place_standing()
    a0 = rig.world.joint_angles_deg["laj1"]
    rig.run(0.5, rig.commands({"laj1": 1.0}))
    rig.run(0.04, rig.commands({}))
    return {"laj1_change_deg": rig.world.joint_angles_deg["laj1"] - a0}


def probe_speed_clamp(rig: ProbeRig) -> dict[str, float]:
    rig.place_standing()
    rig.behaviour.script = rig.commands({"laj1": 20.0})  # from -90 deg towards +120: 0.6 s before the stop
    rates = []
    prev = rig.world.joint_angles_deg["laj1"]
    for _ in range(8):
        rig.cycle()
        a = rig.world.joint_angles_deg["laj1"]
        rates.append(abs(a - prev) / CYCLE_S)
        prev = a
    return {"max_rate_rad_s": math.radians(max(rates))}


def probe_drop(rig: ProbeRig) -> dict[str, float]:
    from agent.protocol.trainer_commands import agent_move_command, play_mode_command

    rig.place_standing()
    rig.send(play_mode_command("BeforeKickOff"),
             agent_move_command(rig.unum, rig.team, PROBE_XY_M[0], PROBE_XY_M[1], rig.place_z_m, -90.0))
    zs = []
    for _ in range(100):
        rig.cycle()
        zs.append(rig.torso_z())
    zs = [z for z in zs[5:] if math.isfinite(z)]
    return {"min_z_m": min(zs), "settled_z_m": statistics.fmean(zs[-10:])}


def _knock_over(rig: ProbeRig) -> float:
    rig.place_standing()
    rig.run(0.3, rig.commands({"llj3": 4.0, "rlj3": 4.0}))
    rig.behaviour.script = rig.commands({})
    t = 0.3
    for _ in range(150):
        p = rig.pose()
        if p is not None and (p.pos_m[2] < 0.25 or p.up[2] < 0.6):
            return t
        rig.cycle()
        t += CYCLE_S
    return math.nan


def probe_knock_over(rig: ProbeRig) -> dict[str, float]:
    t_fall = _knock_over(rig)
    rig.run(2.0, rig.commands({}))
    p = rig.pose()
    return {"fall_time_s": t_fall, "rest_z_m": rig.torso_z(), "rest_up_z": float(p.up[2]) if p else math.nan}


def probe_move_hang(rig: ProbeRig) -> dict[str, float]:
    from agent.protocol.trainer_commands import agent_move_command, play_mode_command

    _knock_over(rig)
    rig.run(2.0, rig.commands({}))
    rig.send(play_mode_command("BeforeKickOff"), agent_move_command(rig.unum, rig.team, -5.0, 3.0, 0.4, -90.0))
    rig.run(1.0)
    p = rig.pose()
    out = {"z_after_move_m": rig.torso_z(), "up_z_after_move": float(p.up[2]) if p else math.nan}
    rig.run(1.0, rig.commands({"hj1": 0.1}))
    out["z_after_joint_moves_m"] = rig.torso_z()
    return out


def probe_foot_slip(rig: ProbeRig) -> dict[str, float]:
    rig.place_standing()
    p0 = rig.pose()
    for k in range(6):
        sign = 1.0 if k % 2 == 0 else -1.0
        rig.run(0.5, rig.commands({"llj2": 0.3 * sign, "rlj2": 0.3 * sign}))
    rig.run(1.0, rig.commands({}))
    p1 = rig.pose()
    if p0 is None or p1 is None:
        return {"drift_m": math.nan, "yaw_change_deg": math.nan}
    d_yaw = wrap_deg(p1.yaw_deg - p0.yaw_deg)
    return {"drift_m": math.hypot(p1.pos_m[0] - p0.pos_m[0], p1.pos_m[1] - p0.pos_m[1]), "yaw_change_deg": d_yaw,
            "torso_z_m": float(p1.pos_m[2])}


def probe_hip_twist(rig: ProbeRig) -> dict[str, float]:
    rig.place_standing()
    p0 = rig.pose()
    if p0 is None:
        return {"torso_yaw_range_deg": math.nan, "torso_yaw_change_deg": math.nan, "llj1_range_deg": math.nan}
    yaws, angles = [], []
    for k in range(6):
        sign = -1.0 if k % 2 == 0 else 1.0
        rig.behaviour.script = rig.commands({"llj1": 1.0 * sign})
        for _ in range(round(0.3 / CYCLE_S)):
            rig.cycle()
            p = rig.pose()
            if p is not None:
                yaws.append(wrap_deg(p.yaw_deg - p0.yaw_deg))
            angles.append(rig.world.joint_angles_deg["llj1"])
    rig.run(1.0, rig.commands({}))
    p1 = rig.pose()
    return {"torso_yaw_range_deg": max(yaws) - min(yaws) if yaws else math.nan,
            "torso_yaw_change_deg": wrap_deg(p1.yaw_deg - p0.yaw_deg) if p1 is not None else math.nan,
            "llj1_range_deg": max(angles) - min(angles)}


def probe_stop_release(rig: ProbeRig) -> dict[str, float]:
    rig.place_standing()
    rig.run(0.8, rig.commands({"laj2": -0.5}))
    a0 = rig.world.joint_angles_deg["laj2"]
    rig.run(0.5, rig.commands({"laj2": 1.0}))
    return {"at_stop_deg": a0, "laj2_change_deg": rig.world.joint_angles_deg["laj2"] - a0}
