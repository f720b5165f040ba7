"""A kinematic stand-in implementing :class:`server_stub.world_protocol.World`, for fast protocol tests.

Joints integrate their commanded speed (clamped to the joint's max speed, stopped at the limits);
no dynamics. Sensors: gyro 0, accelerometer (0, 0, 9.81), both feet in contact below z 0.5 m.
Body parts sit rigidly at their zero-pose offsets from the torso; the ball never rolls (its
pose is a pure translation). ``save_state`` / ``restore_state`` copy the whole fake state.
"""

from __future__ import annotations

import copy
import math
import pickle
from collections.abc import Mapping, Sequence

import numpy as np

from agent.field import BALL_RADIUS_M
from agent.robot_types import joint_by_perceptor, joints_for_type
from server_stub.physics.model import robot_parts


class FakeWorld:
    def __init__(self, substep_s: float = 0.005, cycle_s: float = 0.02) -> None:
        self.cycle_s = cycle_s
        self._robots: dict[int, dict] = {}
        self._next = 0
        self.cycle = 0
        self._ball = np.array([0.0, 0.0, BALL_RADIUS_M])
        self._ball_vel = np.zeros(3)
        self.calls: list[tuple] = []

    @property
    def sim_time_s(self) -> float:
        return self.cycle * self.cycle_s

    def add_robot(self, robot_type: int, pos_m: Sequence[float] = (0, 0, 0.4), yaw_deg: float = 0.0) -> int:
        rid = self._next
        self._next += 1
        names = [j.perceptor for j in joints_for_type(robot_type)]
        self._robots[rid] = {"type": robot_type, "pos": np.array(pos_m, float), "yaw": yaw_deg,
                             "q": dict.fromkeys(names, 0.0), "cmd": dict.fromkeys(names, 0.0), "pending": {}}
        self.calls.append(("add_robot", robot_type, tuple(pos_m), yaw_deg))
        return rid

    def remove_robot(self, rid: int) -> None:
        del self._robots[rid]
        self.calls.append(("remove_robot", rid))

    @property
    def robot_ids(self) -> tuple[int, ...]:
        return tuple(self._robots)

    def joint_names(self, rid: int) -> tuple[str, ...]:
        return tuple(self._robots[rid]["q"])

    def body_part_names(self, rid: int) -> tuple[str, ...]:
        return tuple(part.name for part in robot_parts(self._robots[rid]["type"]))

    def set_joint_velocity(self, rid: int, perceptor_name: str, speed_rad_s: float) -> None:
        r = self._robots[rid]
        spec = joint_by_perceptor(r["type"])[perceptor_name]
        v = max(-spec.max_speed_rad_s, min(spec.max_speed_rad_s, float(speed_rad_s)))
        r["pending"][perceptor_name] = v

    def set_joint_velocities(self, rid: int, speeds_rad_s: Mapping[str, float]) -> None:
        for name, speed in speeds_rad_s.items():
            self.set_joint_velocity(rid, name, speed)

    def step_cycle(self) -> None:
        for r in self._robots.values():
            specs = joint_by_perceptor(r["type"])
            r["cmd"].update(r["pending"])
            r["pending"] = {}
            for name, v in r["cmd"].items():
                s = specs[name]
                q = r["q"][name] + math.degrees(v) * self.cycle_s
                r["q"][name] = min(max(q, s.min_deg), s.max_deg)
        self.cycle += 1

    def joint_angles_deg(self, rid: int) -> dict[str, float]:
        return dict(self._robots[rid]["q"])

    def joint_angles_rad(self, rid: int) -> np.ndarray:
        return np.radians(np.array(list(self._robots[rid]["q"].values()), dtype=float))

    def gyro_deg_s(self, rid: int) -> np.ndarray:
        return np.zeros(3)

    def accel_m_s2(self, rid: int) -> np.ndarray:
        return np.array([0.0, 0.0, 9.81])

    def foot_forces(self, rid: int) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        r = self._robots[rid]
        if r["pos"][2] > 0.5:
            return {}
        keys = ("rf", "lf", "rf1", "lf1") if r["type"] == 4 else ("rf", "lf")
        return {k: (np.array([0.0, -0.01, -0.01]), np.array([0.0, 0.0, 22.6])) for k in keys}

    def torso_pos_m(self, rid: int) -> np.ndarray:
        return self._robots[rid]["pos"].copy()

    def body_poses(self, rid: int) -> dict[str, np.ndarray]:
        """Every part rigidly at its zero-pose offset from the torso (joint angles ignored)."""
        r = self._robots[rid]
        yaw = math.radians(r["yaw"])
        rot = np.array([[math.cos(yaw), -math.sin(yaw), 0.0], [math.sin(yaw), math.cos(yaw), 0.0], [0, 0, 1.0]])
        out = {}
        for part in robot_parts(r["type"]):
            m = np.eye(4)
            m[:3, :3] = rot
            m[:3, 3] = r["pos"] + rot @ np.array(part.centre_m)
            out[part.name] = m
        return out

    def body_pose_array(self, rid: int) -> np.ndarray:
        poses = self.body_poses(rid)
        return np.array([poses[name] for name in self.body_part_names(rid)])

    def torso_yaw_deg(self, rid: int) -> float:
        return float(self._robots[rid]["yaw"])

    def place_robot(self, rid: int, pos_m: Sequence[float], yaw_deg: float | None = None) -> None:
        r = self._robots[rid]
        r["pos"] = np.array(pos_m, float)
        if yaw_deg is not None:
            r["yaw"] = float(yaw_deg)
        self.calls.append(("place_robot", rid, tuple(float(x) for x in pos_m), yaw_deg))

    def stand_reset(self, rid: int, joint_angles_deg: Mapping[str, float], pos_xy_m: Sequence[float],
                    yaw_deg: float, settle_cycles: int = 50,
                    ball_pos_m: Sequence[float] | None = None) -> None:
        r = self._robots[rid]
        r["q"] = {name: float(joint_angles_deg.get(name, 0.0)) for name in r["q"]}
        r["cmd"] = dict.fromkeys(r["q"], 0.0)
        r["pending"] = {}
        self.place_robot(rid, (float(pos_xy_m[0]), float(pos_xy_m[1]), 0.385), yaw_deg)
        if ball_pos_m is not None:
            self.set_ball(pos_m=ball_pos_m, vel_m_s=(0.0, 0.0, 0.0))
        for _ in range(max(0, int(settle_cycles))):
            self.step_cycle()

    def save_state(self) -> bytes:
        return pickle.dumps((self.cycle, self._robots, self._ball, self._ball_vel))

    def restore_state(self, state: bytes) -> None:
        cycle, robots, ball, ball_vel = pickle.loads(state)
        if set(robots) != set(self._robots):
            raise ValueError("state belongs to a world with different robots")
        self.cycle, self._robots = cycle, copy.deepcopy(robots)
        self._ball, self._ball_vel = ball.copy(), ball_vel.copy()

    @property
    def ball_pos_m(self) -> np.ndarray:
        return self._ball.copy()

    def ball_pose(self) -> np.ndarray:
        pose = np.eye(4)
        pose[:3, 3] = self._ball
        return pose

    def set_ball(self, pos_m: Sequence[float] | None = None, vel_m_s: Sequence[float] | None = None) -> None:
        if pos_m is not None:
            self._ball = np.array(pos_m, float)
        if vel_m_s is not None:
            self._ball_vel = np.array(vel_m_s, float)
