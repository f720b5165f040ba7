"""The probe rig: one robot on any server (stub or real rcssserver3d), driven cycle by cycle.

Contract: ``ProbeRig(host, agent_port, monitor_port, robot_type)`` connects one agent of
``robot_type`` (sync mode, team "probe") through the agent port and a monitor client through the
monitor port, and returns once the robot has its number and shows in the scene graph. Each cycle
the probe's script (a function of the world model giving hinge velocities, rad/s; ``commands``,
``hold``) sets the joint speeds, and the trainer commands queued with ``send`` (``move``,
``playMode``, ``ball``) go out just before the agent's reply. ``place_standing`` is every probe's
start: the robot moved upright to ``PROBE_XY_M`` facing +x, arms down, legs slightly bent, standing
2 s under a P hold of its stand pose. ``pose`` / ``torso_z`` read the torso from the latest monitor
frame. A server that sends no perception for ``STEP_TIMEOUT_S`` raises ``TimeoutError``; ``close``
ends both connections. Nothing here uses a tfswalk extension, so a real server and the stub are
measured by the very same bytes.

The probes that drive it: ``trainer/instruments/probes_standing.py``, ``probes_walking.py`` and
``probes_ball.py``; their registry and runners: ``trainer/instruments/probes.py``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

from agent.behaviours.base import Action
from agent.behaviours.stand import p_hold_speeds_rad_s, stand_pose_deg
from agent.loop import AgentConfig, AgentSession
from agent.protocol.timing import CYCLE_S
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
