"""Book-keeping of one NAO in a :class:`server_stub.physics.world.NaoWorld`, and the yaw quaternion.

A :class:`RobotRecord` holds what a robot keeps across model compiles (type, slot, name prefix,
its joint and body part names, its accelerometer and auto-disable state) and the index arrays
into the current MuJoCo model, refreshed by :func:`server_stub.physics.compile.compile_world`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["RobotRecord", "index_view", "yaw_quat_wxyz"]


def index_view(idx: np.ndarray) -> slice | np.ndarray:
    """``idx`` as a slice where it is an evenly spaced increasing run (the same elements, read as a
    view and written in place without numpy's fancy indexing: cheaper per cycle), else ``idx``."""
    n = len(idx)
    if n == 0:
        return idx
    start = int(idx[0])
    step = int(idx[1]) - start if n > 1 else 1
    if step <= 0 or not np.array_equal(idx, np.arange(start, start + step * n, step)):
        return idx
    return slice(start, start + step * (n - 1) + 1, step)


def yaw_quat_wxyz(yaw_deg: float) -> np.ndarray:
    """Quaternion (w, x, y, z) of the pure yaw rotation Rz(yaw_deg)."""
    h = math.radians(yaw_deg) * 0.5
    return np.array([math.cos(h), 0.0, 0.0, math.sin(h)])


@dataclass
class RobotRecord:
    """Book-keeping of one robot; index arrays are refreshed at every model compile.

    ``sl``: the robot's hinges in the world's motor arrays; ``qadr``: their ``qpos`` addresses;
    ``root_qadr``/``root_dadr``: the free joint's; ``dof_adrs``: every dof of the robot (free
    joint first); ``body_ids``: its body parts in ``part_names`` order (torso first);
    ``foot_geoms``: foot geom -> (FRP key, body id); ``tendon_ids``: the motor tendons in
    ``names`` order. ``v_prev``/``acc``: the accelerometer's previous torso velocity and its
    last sample. ``asleep``/``idle_cycles``/``sleep_feet``: the auto-disable emulation.
    """

    rid: int
    robot_type: int
    slot: int
    prefix: str
    names: tuple[str, ...]
    part_names: tuple[str, ...]
    init_pos_m: tuple[float, float, float]
    init_quat: tuple[float, float, float, float]
    sl: slice = field(default_factory=lambda: slice(0, 0))
    qadr: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.intp))
    root_qadr: int = 0
    root_dadr: int = 0
    dof_adrs: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.intp))
    body_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.intp))
    torso_body: int = 0
    foot_geoms: dict[int, tuple[str, int]] = field(default_factory=dict)
    name_index: dict[str, int] = field(default_factory=dict)
    foot_keys: list[tuple[str, int]] = field(default_factory=list)
    tendon_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.intp))
    v_prev: np.ndarray = field(default_factory=lambda: np.zeros(3))
    acc: np.ndarray = field(default_factory=lambda: np.zeros(3))
    #: ODE auto-disable emulation: frozen until a hinge gets a non-zero command
    asleep: bool = False
    idle_cycles: int = 0
    #: the foot forces when it fell asleep (a frozen robot keeps reporting them, as it rests)
    sleep_feet: dict[str, tuple[np.ndarray, np.ndarray]] | None = None
    qpos_adrs: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.intp))

    def wake(self) -> None:
        """ODE's ``dBodyEnable`` (the hinge effector calls it for any non-zero command): the idle count restarts."""
        self.asleep = False
        self.idle_cycles = 0
