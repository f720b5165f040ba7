"""Probes of the walking robot: how long its feet touch in a walk, and how much a walk steers.

Each probe takes a fresh :class:`~trainer.instruments.probe_rig.ProbeRig` (one robot, placed at
``PROBE_XY_M`` facing +x, arms down, legs slightly bent, standing for 2 s under a P hold of its
stand pose) and returns named figures; ``trainer.instruments.probes.PROBES`` lists them by name.

* ``step_contact`` / ``step_contact_quick``: the TFS walk of the starter gait (omega 0.48 rad per
  cycle) / of a quick shuffle (the paper GA's kind: omega 0.976, ck -42) walked for 6 s after
  PlayOn, the FRP of both feet read every cycle from 2 s on: the fraction of cycles with both feet
  in contact, with neither, and the mean length of one foot's contact (cycles). How long a foot
  keeps touching depends on how far the contact lets it sink: ODE's stiff contacts let the lifting
  foot go at once, soft ones keep it touching an extra cycle (double support that steadies the walk).
* ``steer`` / ``steer_quick``: the same two walks with a constant stride asymmetry (the heading
  hold's actuator, ``agent.behaviours.walk.heading_correction``: the left hip's swing scaled by
  1 + u, the right one's by 1 - u) of u = +0.3 and then, from a fresh placement, u = -0.3, no
  feedback: the torso's mean yaw rate from 2 s to 10 s after PlayOn for each (deg/s,
  counter-clockwise positive, a line fitted to the unwrapped yaw of every monitor frame) and the
  steering authority, half their difference (deg/s per 0.3 of asymmetry, positive when u < 0
  turns left). It is what a heading hold can do against a turn: where a server's authority is
  small, the hold saturates and the robot walks a curve.
* ``steer_yaw`` / ``steer_yaw_quick``: the same two walks steered instead by one foot turned out
  by its hip yaw-pitch (``HIP_YAW_STEER_DEG``, 6 deg: the left foot for +, the right for -, the
  other at 0), the same figures.
"""

from __future__ import annotations

import dataclasses
import math
import statistics
from collections.abc import Callable
from typing import Any

from agent.behaviours.walk import WalkBehaviour
from agent.gait.gait_file import Gait
from agent.protocol.timing import CYCLE_S
from agent.protocol.trainer_commands import wrap_deg
from trainer.instruments.probe_rig import PROBE_XY_M, ProbeRig

#: the quick shuffle ``step_contact_quick`` walks (ch, ck, A, B, C deg; omega rad per cycle)
QUICK_SHUFFLE_GENES = (7.4, -42.2, 16.2, -7.1, -38.4, 0.976)


def _step_contact(rig: ProbeRig, genes: tuple[float, ...] | None) -> dict[str, float]:
    from agent.gait.gait_file import load_gait, starter_gait_path
    from agent.protocol.trainer_commands import play_mode_command

    gait = load_gait(starter_gait_path())
    if genes is not None:
        gait = Gait.from_genes(genes, gait)
    walk = WalkBehaviour(gait, rig.robot_type)
    rig.place_standing()
    rig.behaviour.script = lambda w: walk.act(w).joint_speeds_rad_s
    rig.send(play_mode_command("PlayOn"))
    rig.run(2.0)
    left, right = [], []
    for _ in range(round(4.0 / CYCLE_S)):
        rig.cycle()
        left.append("lf" in rig.world.foot_forces)
        right.append("rf" in rig.world.foot_forces)
    rig.send(play_mode_command("BeforeKickOff"))
    rig.cycle()
    runs = contact_runs(left) + contact_runs(right)
    n = len(left)
    return {"both_feet_frac": sum(a and b for a, b in zip(left, right, strict=True)) / n,
            "no_foot_frac": sum(not a and not b for a, b in zip(left, right, strict=True)) / n,
            "contact_run_cycles": statistics.fmean(runs) if runs else math.nan,
            "fell": float(walk.fallen)}


def contact_runs(touching: list[bool]) -> list[int]:
    """Lengths (cycles) of the complete runs of ``True`` in ``touching`` (runs cut by either end are left out)."""
    runs, length, started = [], 0, False
    for t in touching:
        if t:
            length += 1
        else:
            if started and length:
                runs.append(length)
            started, length = True, 0
    return runs


def probe_step_contact(rig: ProbeRig) -> dict[str, float]:
    return _step_contact(rig, None)


def probe_step_contact_quick(rig: ProbeRig) -> dict[str, float]:
    return _step_contact(rig, QUICK_SHUFFLE_GENES)


#: stride asymmetry of the ``steer`` probes (the heading hold's own limit, ``heading_max_fraction``)
STEER_ASYMMETRY = 0.3

#: the ``steer`` probes' starts: (sideways offset m, turn deg) from the probe spot; a walk's yaw rate
#: over 8 s wanders by about 2 deg/s from start to start on either server, so each sign is the mean
#: over these
STEER_STARTS = ((0.0, 0.0), (1.0, 1.0), (2.0, -1.0), (3.0, 2.0))


class SteeredWalk(WalkBehaviour):
    """A walk of ``gait`` with the constant stride asymmetry ``asymmetry`` (no gyro feedback): the
    heading hold's gain set to 1 per degree and its heading held at ``asymmetry`` degrees."""

    def __init__(self, gait: Gait, robot_type: int, asymmetry: float) -> None:
        extras = dataclasses.replace(gait.extras, heading_gain_per_deg=1.0, heading_integral_gain_per_deg_s=0.0,
                                     heading_max_fraction=max(abs(asymmetry), 1e-9))
        self._asymmetry = asymmetry
        super().__init__(dataclasses.replace(gait, extras=extras), robot_type)

    def _integrate_heading(self, world: Any) -> None:
        self.heading_deg = self._asymmetry
        self.heading_integral_deg_s = 0.0


def yaw_rate_deg_s(samples: list[tuple[float, float]]) -> float:
    """Least-squares slope (deg/s) of the unwrapped yaw over (game time s, yaw deg) samples; nan for
    fewer than 10 samples."""
    if len(samples) < 10:
        return math.nan
    unwrapped = [samples[0][1]]
    for _, yaw in samples[1:]:
        unwrapped.append(unwrapped[-1] + wrap_deg(yaw - unwrapped[-1]))
    return statistics.linear_regression([t for t, _ in samples], unwrapped).slope


def _steer(rig: ProbeRig, genes: tuple[float, ...] | None,
           steered: Callable[[Gait, int, float], WalkBehaviour] | None = None, amount: float = STEER_ASYMMETRY,
           ) -> dict[str, float]:
    """Yaw rates of ``steered(gait, robot_type, +amount)`` and ``(-amount)`` walks (default: the
    stride asymmetry's :class:`SteeredWalk`) and the authority, half their difference."""
    from agent.gait.gait_file import load_gait, starter_gait_path
    from agent.protocol.trainer_commands import play_mode_command

    gait = load_gait(starter_gait_path())
    if genes is not None:
        gait = Gait.from_genes(genes, gait)
    out: dict[str, float] = {}
    for sign, key in ((1.0, "plus"), (-1.0, "minus")):
        rates, falls = [], 0
        for dy_m, turn_deg in STEER_STARTS:
            walk = (steered or SteeredWalk)(gait, rig.robot_type, sign * amount)
            rig.place_standing(PROBE_XY_M[0], PROBE_XY_M[1] - dy_m, turn_deg)
            rig.behaviour.script = lambda w, walk=walk: walk.act(w).joint_speeds_rad_s
            rig.send(play_mode_command("PlayOn"))
            rig.run(2.0)
            rig.monitor.pop_snapshots()
            samples: list[tuple[float, float]] = []
            for _ in range(round(8.0 / CYCLE_S)):
                rig.cycle()
                for snap in rig.monitor.pop_snapshots():
                    pose = snap.agents.get((rig.team, rig.unum))
                    if pose is not None and snap.game_time_s is not None and pose.up_z > 0.6:
                        samples.append((float(snap.game_time_s), float(pose.yaw_deg)))
                if walk.fallen:
                    break
            rig.send(play_mode_command("BeforeKickOff"))
            rig.cycle()
            falls += int(walk.fallen)
            if not walk.fallen:
                rates.append(yaw_rate_deg_s(samples))
        out[f"yaw_rate_{key}_deg_s"] = statistics.fmean(rates) if rates else math.nan
        out[f"falls_{key}"] = float(falls)
    out["authority_deg_s"] = (out["yaw_rate_minus_deg_s"] - out["yaw_rate_plus_deg_s"]) / 2.0
    return out


#: hip yaw-pitch offset of the ``steer_yaw`` probes, deg (the joint's range is -90..1 deg: a toe-out)
HIP_YAW_STEER_DEG = 6.0


def yaw_steered_gait(gait: Gait, toe_out_deg: float) -> Gait:
    """``gait`` with one foot turned out by its hip yaw-pitch held at -|toe_out_deg| (deg): the left
    one (llj1) for toe_out_deg > 0, the right one (rlj1) for < 0, the other at 0."""
    posture = dict(gait.posture_deg)
    posture["llj1"] = -max(toe_out_deg, 0.0)
    posture["rlj1"] = -max(-toe_out_deg, 0.0)
    return dataclasses.replace(gait, posture_deg=posture)


def _yaw_steered_walk(gait: Gait, robot_type: int, toe_out_deg: float) -> WalkBehaviour:
    return WalkBehaviour(yaw_steered_gait(gait, toe_out_deg), robot_type)


def probe_steer(rig: ProbeRig) -> dict[str, float]:
    return _steer(rig, None)


def probe_steer_quick(rig: ProbeRig) -> dict[str, float]:
    return _steer(rig, QUICK_SHUFFLE_GENES)


def probe_steer_yaw(rig: ProbeRig) -> dict[str, float]:
    return _steer(rig, None, _yaw_steered_walk, HIP_YAW_STEER_DEG)


def probe_steer_yaw_quick(rig: ProbeRig) -> dict[str, float]:
    return _steer(rig, QUICK_SHUFFLE_GENES, _yaw_steered_walk, HIP_YAW_STEER_DEG)
