"""Robot tables for the rcssserver3d NAO, hetero types 0-4 (upstream 0.7.3).

One place for every number the agent, the stub and the trainer need about the robot:
joint names (perceptor ``HJ`` names and ``he*`` effector names), limits, maximum motor
speeds, axes and anchors, and the left/right mirror signs.

Frames: the NAO body (torso) frame is **x = robot's right, y = robot's front, z = up**
(the model is built facing +y). Angles in degrees unless the name says ``_rad``; motor
speeds in rad/s. Source: ``docs/server-facts.md`` §5 and §6 (``naoleg.rsg``,
``naoarm.rsg``, ``naoneckhead.rsg``, ``naorobottypes.rb``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

#: Default motor speed clamp, rad/s (351.77 deg/s; ``MaxAbsSpeed`` in ``hingejoint.rsg``).
DEFAULT_MAX_SPEED_RAD_S = math.pi * 351.77 / 180.0
#: Maximum motor torque of every hinge, N*m: the ODE angular motor's ``FMax`` that
#: ``hingejoint.rsg`` sets (the stub's motor rows are capped at this).
MOTOR_MAX_TORQUE_NM = 10.0
#: Torso height the server places a robot at on beam/init (``AgentRadius``), m.
AGENT_RADIUS_M = 0.4
#: Robot types served by ``rsg/agent/nao/nao_hetero.rsg``.
ROBOT_TYPES = (0, 1, 2, 3, 4)
#: Total robot mass, kg (all types).
TOTAL_MASS_KG = 4.6071


@dataclass(frozen=True, slots=True)
class JointSpec:
    """One hinge joint of the NAO.

    ``perceptor``: the ``HJ`` name (``rlj3``); ``effector``: the ``he*`` name (``rle3``).
    ``axis``: unit axis in the torso frame at the zero pose (x right, y forward, z up).
    ``anchor_m``: anchor position relative to the torso centre at the zero pose, m.
    ``mirror_sign``: +1 if the mirror-symmetric motion of the other side uses the same
    sign, -1 if it uses the opposite sign (roll and elbow joints).
    ``group``: a coarse joint group used for PD gains and postures
    (``head``, ``arm``, ``hip_yawpitch``, ``hip_roll``, ``hip_pitch``, ``knee``,
    ``ankle_pitch``, ``ankle_roll``, ``toe``).
    """

    perceptor: str
    effector: str
    child: str
    parent: str
    axis: tuple[float, float, float]
    anchor_m: tuple[float, float, float]
    min_deg: float
    max_deg: float
    max_speed_rad_s: float
    mirror_sign: int
    group: str
    side: str  # "left", "right" or "center"

    @property
    def min_rad(self) -> float:
        return math.radians(self.min_deg)

    @property
    def max_rad(self) -> float:
        return math.radians(self.max_deg)


@dataclass(frozen=True, slots=True)
class TypeGeometry:
    """Per-type offsets from ``naorobottypes.rb`` (m) and ankle speeds (rad/s)."""

    robot_type: int
    hip1_x_m: float
    thigh_z_m: float  # hip -> thigh centre
    ankle_z_m: float  # shank -> ankle
    elbow_y_m: float
    ankle_pitch_speed_rad_s: float
    ankle_roll_speed_rad_s: float
    has_toes: bool
    toe_length_m: float = 0.0

    @property
    def thigh_length_m(self) -> float:
        """Hip to knee distance (type 0: 0.12 m)."""
        return 0.12 + (-self.thigh_z_m - 0.04)

    @property
    def shank_length_m(self) -> float:
        """Knee to ankle distance (type 0: 0.10 m)."""
        return 0.10 + (-self.ankle_z_m - 0.055)

    @property
    def standing_torso_height_m(self) -> float:
        """Torso centre above the sole with straight legs (type 0: 0.385 m)."""
        return 0.385 + (self.thigh_length_m - 0.12) + (self.shank_length_m - 0.10)


TYPE_GEOMETRY: dict[int, TypeGeometry] = {
    0: TypeGeometry(0, 0.055, -0.04, -0.055, 0.07, DEFAULT_MAX_SPEED_RAD_S, DEFAULT_MAX_SPEED_RAD_S, False),
    1: TypeGeometry(1, 0.055, -0.05832, -0.07332, 0.10664, DEFAULT_MAX_SPEED_RAD_S, DEFAULT_MAX_SPEED_RAD_S, False),
    2: TypeGeometry(2, 0.055, -0.04, -0.055, 0.07, 8.80667, 3.47234, False),
    3: TypeGeometry(
        3, 0.072954143, -0.067868424, -0.082868424, 0.125736848, DEFAULT_MAX_SPEED_RAD_S, DEFAULT_MAX_SPEED_RAD_S, False
    ),
    4: TypeGeometry(
        4, 0.055, -0.04, -0.055, 0.07, DEFAULT_MAX_SPEED_RAD_S, DEFAULT_MAX_SPEED_RAD_S, True, 0.035517656
    ),
}

_S2 = math.sqrt(0.5)


def _joint_rows(t: TypeGeometry) -> list[JointSpec]:
    v = DEFAULT_MAX_SPEED_RAD_S
    hx = t.hip1_x_m
    # Knee and ankle anchors move down with the longer legs of types 1 and 3.
    knee_z = -0.235 - (t.thigh_length_m - 0.12)
    ankle_z = -0.335 - (t.thigh_length_m - 0.12) - (t.shank_length_m - 0.10)
    foot_z = ankle_z - 0.005
    elbow_y = 0.02 + t.elbow_y_m
    rows = [
        JointSpec("hj1", "he1", "neck", "torso", (0, 0, 1), (0, 0, 0.09), -120, 120, v, 1, "head", "center"),
        JointSpec("hj2", "he2", "head", "neck", (1, 0, 0), (0, 0, 0.15), -45, 45, v, 1, "head", "center"),
    ]
    for side, sx, pre in (("right", 1.0, "r"), ("left", -1.0, "l")):
        ax = 0.098 * sx
        rows += [
            JointSpec(f"{pre}aj1", f"{pre}ae1", f"{pre}shoulder", "torso", (1, 0, 0), (ax, 0, 0.075),
                      -120, 120, v, 1, "arm", side),
            JointSpec(f"{pre}aj2", f"{pre}ae2", f"{pre}upperarm", f"{pre}shoulder", (0, 0, 1), (ax, 0, 0.075),
                      *((-95, 1) if side == "right" else (-1, 95)), v, -1, "arm", side),
            JointSpec(f"{pre}aj3", f"{pre}ae3", f"{pre}elbow", f"{pre}upperarm", (0, 1, 0), (ax, elbow_y, 0.084),
                      -120, 120, v, -1, "arm", side),
            JointSpec(f"{pre}aj4", f"{pre}ae4", f"{pre}lowerarm", f"{pre}elbow", (0, 0, 1), (ax, elbow_y, 0.084),
                      *((-1, 90) if side == "right" else (-90, 1)), v, -1, "arm", side),
        ]
    for side, sx, pre in (("right", 1.0, "r"), ("left", -1.0, "l")):
        lx = hx * sx
        rows += [
            JointSpec(f"{pre}lj1", f"{pre}le1", f"{pre}hip1", "torso", (-_S2, 0, _S2 * sx), (lx, -0.01, -0.115),
                      -90, 1, v, 1, "hip_yawpitch", side),
            JointSpec(f"{pre}lj2", f"{pre}le2", f"{pre}hip2", f"{pre}hip1", (0, 1, 0), (lx, -0.01, -0.115),
                      *((-45, 25) if side == "right" else (-25, 45)), v, -1, "hip_roll", side),
            JointSpec(f"{pre}lj3", f"{pre}le3", f"{pre}thigh", f"{pre}hip2", (1, 0, 0), (lx, -0.01, -0.115),
                      -25, 100, v, 1, "hip_pitch", side),
            JointSpec(f"{pre}lj4", f"{pre}le4", f"{pre}shank", f"{pre}thigh", (1, 0, 0), (lx, -0.005, knee_z),
                      -130, 1, v, 1, "knee", side),
            JointSpec(f"{pre}lj5", f"{pre}le5", f"{pre}ankle", f"{pre}shank", (1, 0, 0), (lx, -0.005, ankle_z),
                      -45, 75, t.ankle_pitch_speed_rad_s, 1, "ankle_pitch", side),
            JointSpec(f"{pre}lj6", f"{pre}le6", f"{pre}foot", f"{pre}ankle", (0, 1, 0), (lx, -0.005, foot_z),
                      *((-25, 45) if side == "right" else (-45, 25)), t.ankle_roll_speed_rad_s, -1, "ankle_roll",
                      side),
        ]
        if t.has_toes:
            rows.append(
                JointSpec(f"{pre}lj7", f"{pre}le7", f"{pre}toe", f"{pre}foot", (1, 0, 0),
                          (lx, 0.0695, foot_z - 0.045), -1, 70, v, 1, "toe", side)
            )
    return rows


@cache
def joints_for_type(robot_type: int) -> tuple[JointSpec, ...]:
    """All hinge joints of ``robot_type`` in the server's perceptor order.

    Order: hj1, hj2, raj1-4, laj1-4, rlj1-6 (rlj7), llj1-6 (llj7).
    Raises ``ValueError`` for a type outside 0-4.
    """
    if robot_type not in TYPE_GEOMETRY:
        raise ValueError(f"robot type must be one of {ROBOT_TYPES}, got {robot_type!r}")
    return tuple(_joint_rows(TYPE_GEOMETRY[robot_type]))


@cache
def joint_by_perceptor(robot_type: int) -> dict[str, JointSpec]:
    """Map ``HJ`` name -> joint for ``robot_type``."""
    return {j.perceptor: j for j in joints_for_type(robot_type)}


@cache
def joint_by_effector(robot_type: int) -> dict[str, JointSpec]:
    """Map ``he*`` effector name -> joint for ``robot_type``."""
    return {j.effector: j for j in joints_for_type(robot_type)}


def place_height_m(robot_type: int) -> float:
    """Torso height (m) a trainer ``move``s a standing robot of ``robot_type`` to: ``AGENT_RADIUS_M``
    (0.4, the type-0 robot's) raised by the type's longer legs, so every type's soles start the
    same few centimetres above the ground (types 1 and 3 would start in it at 0.4 m).
    ``ValueError`` for a type outside 0-4."""
    if robot_type not in TYPE_GEOMETRY:
        raise ValueError(f"robot type must be one of {ROBOT_TYPES}, got {robot_type!r}")
    t, t0 = TYPE_GEOMETRY[robot_type], TYPE_GEOMETRY[0]
    return AGENT_RADIUS_M + (t.standing_torso_height_m - t0.standing_torso_height_m)


def scene_path(robot_type: int) -> str:
    """The RSG file and argument the ``scene`` effector takes for ``robot_type``."""
    if robot_type not in TYPE_GEOMETRY:
        raise ValueError(f"robot type must be one of {ROBOT_TYPES}, got {robot_type!r}")
    return f"rsg/agent/nao/nao_hetero.rsg {robot_type}"
