"""Probes of the ball: rolled and dropped on its own, kicked by the standing robot, thrown at its shin.

Each probe takes a fresh :class:`~trainer.instruments.probe_rig.ProbeRig` (one robot, placed at
``PROBE_XY_M`` facing +x, arms down, legs slightly bent, standing for 2 s under a P hold of its
stand pose) and returns named figures; ``trainer.instruments.probes.PROBES`` lists them by name.
The ball's position is read from every monitor frame (0.04 s apart), not from the latest one at
each cycle: rcssserver3d's monitor stream arrives in bursts.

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
"""

from __future__ import annotations

import math

from agent.protocol.timing import CYCLE_S
from trainer.instruments.probe_rig import PROBE_XY_M, ProbeRig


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


#: the ``kick`` probe's leg: drawn back to these targets (deg, over the stand pose) for KICK_BACK_S, then
#: swung towards these (over the zero pose) for KICK_SWING_S
KICK_BACK_DEG = {"rlj3": -25.0, "rlj4": -50.0, "rlj5": 20.0}
KICK_BACK_S = 0.4
KICK_SWING_DEG = {"rlj3": 7.0, "rlj4": 7.0}
KICK_SWING_S = 0.3


def place_for_kick(rig: ProbeRig) -> tuple[float, float, float]:
    """The ``kick`` probe's start: the robot standing at the probe spot, the ball at rest 1 cm in front
    of its right toe, PlayOn, 0.5 s of standing; the ball's centre (m)."""
    from agent.field import BALL_RADIUS_M
    from agent.protocol.trainer_commands import ball_command, play_mode_command

    x0, y0 = PROBE_XY_M
    ball = (x0 + 0.16, y0 - 0.055, BALL_RADIUS_M)
    rig.place_standing()
    rig.send(play_mode_command("PlayOn"), ball_command(ball, (0.0, 0.0, 0.0)))
    rig.run(0.5, rig.hold())
    return ball


def probe_kick(rig: ProbeRig) -> dict[str, float]:
    ball = place_for_kick(rig)
    rig.run(KICK_BACK_S, rig.hold({**rig.stand, **KICK_BACK_DEG}))
    rig.monitor.pop_snapshots()
    swing = {**rig.zero, **KICK_SWING_DEG}
    rig.run(KICK_SWING_S, lambda w: swing)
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
