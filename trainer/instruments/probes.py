"""Low-level response probes, run the same way on any server (stub or real rcssserver3d).

Each probe drives one robot through the agent port (scripted hinge velocities, rad/s) and the
monitor port (trainer ``move`` / ``playMode`` commands, torso pose from the scene graph) and
returns named figures. Nothing here uses a tfswalk extension, so a real server and the stub
are measured by the very same bytes.

Probes (all start from a robot placed at ``PROBE_XY_M`` facing +x, arms down, legs slightly bent,
standing for 2 s under a P hold of its stand pose):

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
* ``ball_roll``: the ball (far from the robot, PlayOn) launched along +x at 1 and 3 m/s by a
  trainer ``ball`` command: its travel after 0.5 s and 2 s and where it is after 6 s (m), read
  from every monitor frame. ``ball_bounce``: the ball dropped from 1 m: the top of its first
  rebound above the resting height (m) and where it rests.
* ``kick``: the standing robot, the ball 1 cm in front of its right toe (PlayOn), draws the right
  leg back (hip -25, knee -50, ankle 20 deg, 0.4 s), then drives hip and knee forward at 7 rad/s
  (clamped at the motor's speed) for 0.3 s: how far the ball goes in 3.5 s (m) and its direction
  (deg from +x).
* ``ball_rebound``: the standing robot, the ball thrown at its right shin at 3 m/s from 0.45 m
  (0.16 m up): its speed back along +x in the frames after it hit (m/s; ODE's bounce 0.8 sends it
  back at about 2.4) and where it came closest (m in front of the torso).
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
"""

from __future__ import annotations

import dataclasses
import math
import statistics
from collections.abc import Callable, Mapping
from typing import Any

from agent.behaviours.base import Action
from agent.behaviours.stand import p_hold_speeds_rad_s, stand_pose_deg
from agent.behaviours.walk import WalkBehaviour
from agent.gait.gait_file import Gait
from agent.loop import AgentConfig, AgentSession
from agent.protocol.timing import CYCLE_S
from agent.protocol.trainer_commands import wrap_deg
from agent.robot_types import place_height_m
from agent.world_model import WorldModel

PROBE_XY_M = (-8.0, 5.0)
PLACE_Z_M = 0.4
STEP_TIMEOUT_S = 10.0


class ScriptedBehaviour:
    """Acts by a replaceable function of the world model (the probe's script)."""

    uses_vision = False

    def __init__(self) -> None:
        self.script: Callable[[WorldModel], Mapping[str, float]] = lambda w: {}

    def act(self, world: WorldModel) -> Action:
        return Action(joint_speeds_rad_s=dict(self.script(world)))


class ProbeRig:
    """One robot, its agent connection and a monitor client on one server, driven cycle by cycle."""

    def __init__(self, host: str, agent_port: int, monitor_port: int, robot_type: int = 0) -> None:
        from trainer.engines.monitor_client import MonitorClient

        self.behaviour = ScriptedBehaviour()
        self.monitor = MonitorClient(host, monitor_port, timeout_s=10.0)
        cfg = AgentConfig(host=host, port=agent_port, team="probe", unum=0, robot_type=robot_type, sync=True,
                          perception_timeout_s=STEP_TIMEOUT_S)
        self.agent = AgentSession(cfg, self.behaviour)
        self.agent.connect()
        self.world = self.agent.world
        self.stand = stand_pose_deg(robot_type)
        self.robot_type = robot_type
        self.place_z_m = place_height_m(robot_type)
        self.zero = {n: 0.0 for n in self.stand}
        self._outbox: list[str] = []
        self.run_until(lambda: self.world.unum is not None, 200)
        self.team = "Left" if self.world.team_side == "left" else "Right"
        self.unum = int(self.world.unum or 0)
        self.run_until(lambda: self.pose() is not None, 200)

    def close(self) -> None:
        self.agent.close()
        self.monitor.close()

    def cycle(self) -> None:
        def flush() -> None:
            if self._outbox:
                self.monitor.send_commands(self._outbox)
                self._outbox = []

        if not self.agent.step(timeout_s=STEP_TIMEOUT_S, before_reply=flush):
            raise TimeoutError("no perception: the server looks hung")
        self.monitor.poll(0.0)

    def run(self, seconds: float, script: Callable[[WorldModel], Mapping[str, float]] | None = None) -> None:
        if script is not None:
            self.behaviour.script = script
        for _ in range(max(1, round(seconds / CYCLE_S))):
            self.cycle()

    def run_until(self, cond: Callable[[], bool], max_cycles: int) -> None:
        for _ in range(max_cycles):
            if cond():
                return
            self.cycle()
        if not cond():
            raise TimeoutError("probe condition not reached")

    def pose(self) -> Any:
        snap = self.monitor.latest
        return None if snap is None else snap.agents.get((self.team, self.unum))

    def send(self, *commands: str) -> None:
        self._outbox.extend(commands)

    def hold(self, targets: Mapping[str, float] | None = None) -> Callable[[WorldModel], Mapping[str, float]]:
        goal = dict(self.stand if targets is None else targets)
        return lambda w: p_hold_speeds_rad_s(goal, w.joint_angles_deg)

    def commands(self, speeds: Mapping[str, float]) -> Callable[[WorldModel], Mapping[str, float]]:
        """``speeds`` (rad/s) and 0 for every other joint: the motors hold where they are."""
        out = {**self.zero, **speeds}
        return lambda w: out

    def place_standing(self, x_m: float = PROBE_XY_M[0], y_m: float = PROBE_XY_M[1],
                       turn_deg: float = 0.0) -> None:
        """Move the robot upright to (x, y, 0.4) facing +x (turned ``turn_deg`` counter-clockwise from
        it) and stand 2 s holding the stand pose."""
        from agent.protocol.trainer_commands import agent_move_command, play_mode_command

        self.behaviour.script = self.hold()
        self.send(play_mode_command("BeforeKickOff"), agent_move_command(self.unum, self.team, x_m, y_m,
                                                                           self.place_z_m, -90.0 + turn_deg))
        self.run(2.5)

    def torso_z(self) -> float:
        p = self.pose()
        return float(p.pos_m[2]) if p is not None else math.nan


# ----------------------------------------------------------------------------- the probes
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



def _ball_track(rig: ProbeRig, seconds: float) -> list[tuple[float, float, float]]:
    """Ball centre (m) in every monitor frame from now on, ``seconds`` of them (0.04 s apart).

    Every frame counts, not the latest one at each cycle: rcssserver3d's monitor stream arrives
    in bursts (the frames are all there, late), so sampling the latest frame would see a ball that
    jumps every 0.7 s.
    """
    frames = round(seconds / 0.04)
    out: list[tuple[float, float, float]] = []
    for _ in range(round(seconds / CYCLE_S) + 200):
        rig.cycle()
        out += [s.ball_pos_m for s in rig.monitor.pop_snapshots() if s.ball_pos_m is not None]
        if len(out) >= frames:
            break
    return out[:frames]


def _ball_launch(rig: ProbeRig, pos_m: tuple[float, float, float], vel_m_s: tuple[float, float, float],
                 seconds: float) -> list[tuple[float, float, float]]:
    """The ball set at ``pos_m`` with ``vel_m_s`` in PlayOn; its track from the frame it first moves."""
    from agent.field import BALL_RADIUS_M
    from agent.protocol.trainer_commands import ball_command, play_mode_command

    rig.place_standing()
    rig.send(play_mode_command("PlayOn"), ball_command((pos_m[0], pos_m[1], BALL_RADIUS_M), (0.0, 0.0, 0.0)))
    rig.run(0.5)
    rig.run(1.0)  # settled where it was put
    rig.monitor.pop_snapshots()
    rig.send(ball_command(pos_m, vel_m_s))
    track = _ball_track(rig, seconds + 2.5)
    # the stream may lag (bursts): the launch is the last frame that shows the ball at its start
    near = [i for i, p in enumerate(track) if math.dist(p, pos_m) < 0.02]
    first = near[-1] if near else 0
    return track[first:first + round(seconds / 0.04)]


def probe_ball_roll(rig: ProbeRig) -> dict[str, float]:
    from agent.field import BALL_RADIUS_M

    start = (0.0, -5.0, BALL_RADIUS_M)
    out: dict[str, float] = {}
    for speed in (1.0, 3.0):
        track = _ball_launch(rig, start, (speed, 0.0, 0.0), 6.0)
        xs = [p[0] - start[0] for p in track]
        # a monitor frame every 0.04 s from the launch: travel after 0.5 s and 2 s, and at 6 s
        out[f"v{speed:g}_travel_0_5s_m"] = xs[min(len(xs) - 1, 12)] if xs else math.nan
        out[f"v{speed:g}_travel_2s_m"] = xs[min(len(xs) - 1, 50)] if xs else math.nan
        out[f"v{speed:g}_rest_m"] = xs[-1] if xs else math.nan
    return out


def probe_ball_bounce(rig: ProbeRig) -> dict[str, float]:
    from agent.field import BALL_RADIUS_M

    track = _ball_launch(rig, (0.0, -5.0, 1.0), (0.0, 0.0, 0.0), 3.0)
    zs = [p[2] for p in track]
    low = next((i for i in range(1, len(zs) - 1) if zs[i] <= zs[i - 1] and zs[i] < zs[i + 1]), None)
    top = max(zs[low:]) if low is not None else math.nan
    return {"first_rebound_top_m": top - BALL_RADIUS_M if low is not None else math.nan,
            "rest_z_m": zs[-1] if zs else math.nan}


def probe_kick(rig: ProbeRig) -> dict[str, float]:
    from agent.field import BALL_RADIUS_M
    from agent.protocol.trainer_commands import ball_command, play_mode_command

    x0, y0 = PROBE_XY_M
    ball = (x0 + 0.16, y0 - 0.055, BALL_RADIUS_M)  # 1 cm in front of the standing robot's right toe
    rig.place_standing()
    rig.send(play_mode_command("PlayOn"), ball_command(ball, (0.0, 0.0, 0.0)))
    rig.run(0.5, rig.hold())
    back = {**rig.stand, "rlj3": -25.0, "rlj4": -50.0, "rlj5": 20.0}
    rig.run(0.4, rig.hold(back))
    rig.monitor.pop_snapshots()
    swing = {**rig.zero, "rlj3": 7.0, "rlj4": 7.0}
    rig.run(0.3, lambda w: swing)
    rig.behaviour.script = rig.hold()
    track = _ball_track(rig, 3.5)
    dists = [math.dist(p[:2], ball[:2]) for p in track]
    far = max(range(len(dists)), key=lambda i: dists[i]) if dists else 0
    return {"ball_travel_m": dists[far] if dists else math.nan,
            "ball_heading_deg": math.degrees(math.atan2(track[far][1] - ball[1], track[far][0] - ball[0]))
            if track else math.nan}


def probe_ball_rebound(rig: ProbeRig) -> dict[str, float]:
    from agent.protocol.trainer_commands import ball_command, play_mode_command

    x0, y0 = PROBE_XY_M
    start = (x0 + 0.45, y0 - 0.055, 0.16)  # in front of the right shin, thrown back at it
    rig.place_standing()
    rig.send(play_mode_command("PlayOn"), ball_command((start[0], start[1], 0.042), (0.0, 0.0, 0.0)))
    rig.run(0.5, rig.hold())
    rig.monitor.pop_snapshots()
    rig.send(ball_command(start, (-3.0, 0.0, 0.0)))
    track = _ball_track(rig, 2.0)
    first = next((i for i, p in enumerate(track) if p[2] > 0.1), 0)  # thrown: it rested at 0.042 before
    track = track[first:]
    xs = [p[0] for p in track]
    hit = min(range(len(xs)), key=lambda i: xs[i]) if xs else 0
    after = xs[hit + 1:hit + 4]
    speed = (after[-1] - after[0]) / (0.04 * (len(after) - 1)) if len(after) >= 2 else math.nan
    return {"rebound_speed_m_s": speed, "closest_x_m": xs[hit] - x0 if xs else math.nan}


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
