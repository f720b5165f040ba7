"""MJCF generation for the rcssserver3d NAO (hetero types 0-4) and the soccer field.

Every number comes from the upstream 0.7.3 RSG files as summarised in
``docs/server-facts.md`` §5, §6 and §10 (``nao_hetero.rsg``, ``naoneckhead.rsg``,
``naoarm.rsg``, ``naoleg.rsg``, ``naolegtoe.rsg``, ``naorobottypes.rb``, ``soccer.rsg``,
``goal.rsg``); ``server_stub/models/nao/README.md`` (the model card) and ``docs/nao-model.md``
derive them one by one.

Frames: SimSpark's. World x towards the right goal, y to the top touch line, z up. NAO body
(torso) frame x = robot's right, y = forward, z = up; at the zero pose every part frame is
parallel to the torso frame and sits at the part's centre, so a part's MuJoCo body frame is
its SimSpark transform.

Motor emulation (see ``motor.py``): every hinge gets a fixed tendon ``<prefix><joint>_motor``
coupling the hinge with its robot's ``<prefix>motor_clock`` hinge. The clock turns at 1 rad/s;
the tendon coefficient on the clock is ``-v`` (set at run time), so the tendon velocity is
``qdot - v`` and the tendon's ``frictionloss = 10`` holds it at zero with at most 10 N*m, like
ODE's angular motor row with ``FMax = 10``. One clock per robot: robots that do not touch are
separate constraint islands, which MuJoCo solves one by one (a shared clock would join them all).

Run ``python -m server_stub.physics.model --write`` to regenerate the committed files in
``server_stub/models/nao/``.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from agent import field
from agent.robot_types import MOTOR_MAX_TORQUE_NM, TYPE_GEOMETRY, JointSpec, joints_for_type
from server_stub.physics.params import DEFAULT_PHYSICS, RESTING_BALL_SOLREF, PhysicsParams

#: Directory of the committed MJCF files.
MODEL_DIR = Path(__file__).resolve().parent.parent / "models" / "nao"

#: Name of a robot's clock joint/body (after the robot's prefix) that drives its motor tendons.
CLOCK_NAME = "motor_clock"
#: Armature of the clock hinge (kg*m^2): large, so motor reaction torques do not slow it.
CLOCK_ARMATURE = 1e6

#: Motor friction-row solver settings: a stiff, nearly hard velocity constraint (impedance 0.999
#: was measured too: 2x less solver work but 7 deg creep in 5 s of standing, so it stays 0.9999).
#: Time constant two substeps (MuJoCo's minimum: the row is met within the step, as ODE's is);
#: a fixed 10 ms made the motor lag by 0.3 % at 2 ms substeps. Critically damped.
MOTOR_TIMECONST_SUBSTEPS = DEFAULT_PHYSICS.motor_timeconst_substeps
MOTOR_DAMPRATIO = 1.0
MOTOR_SOLIMP = DEFAULT_PHYSICS.motor_solimp
#: Joint stops: time constant 6 ms (at least two substeps, MuJoCo's own minimum), damping ratio
#: 0.3, standing in for ODE's stop ERP 0.8 with bounce 1 (the joint bounces back inside its range).
#: Natural frequency 1/(0.006*0.3) = 556 rad/s: 1.1 rad per 2 ms substep. Measured at 2 ms with the
#: two-substep motor: 4 ms let a stop fight a saturated motor into "Nan, Inf or huge value in QACC"
#: (as did a damping ratio of 0.2 at 5 ms); 10 ms, or a damping ratio of 0.4, let the motor hold a
#: joint over its stop (no bounce back, so by the 0.7.3 rule it ignores every new command).
LIMIT_TIMECONST_S = DEFAULT_PHYSICS.limit_timeconst_s
LIMIT_DAMPRATIO = DEFAULT_PHYSICS.limit_dampratio
LIMIT_SOLIMP = DEFAULT_PHYSICS.limit_solimp

#: Contact settings robot <-> world (ODE: mu = inf with slip 5e-3, soft ERP 0.4, CFM 1e-4).
#: mu = 100 on an elliptic cone stands in for mu = inf: a foot that barely touches the floor still
#: grips, as in ODE (docs/calibration.md, Faithfulness: a pyramidal mu = 2 let the GA find only gaits half as fast
#: as on the real server; a pyramidal cone with a large mu softens the normal direction).
CONTACT_FRICTION = DEFAULT_PHYSICS.contact_friction
CONTACT_CONE = DEFAULT_PHYSICS.contact_cone
CONTACT_SOLREF = DEFAULT_PHYSICS.contact_solref
CONTACT_SOLIMP = DEFAULT_PHYSICS.contact_solimp

#: Collision bit of the world (field, walls, goals) and the ball.
WORLD_BIT = 1
ALL_BITS = (1 << 31) - 1
#: Robots use bits 1..30: at most 30 robots at once.
MAX_ROBOT_SLOTS = 30

#: Default physics step, s: one MuJoCo step per 0.02 s cycle, as rcssserver3d takes one ODE
#: ``dWorldStep(0.02)``. Chosen against the real server with the sim-vs-real instrument
#: (``bench/calibrate_stub.py``; ``docs/calibration.md``): 20 ms steps rank gaits like the real
#: server and walk them at its speed, where 2-10 ms steps walked them 0.02-0.09 m/s faster.
DEFAULT_TIMESTEP_S = 0.02

#: Newton iteration cap per substep, high enough that the solver converges: it needs up to 20
#: iterations at the substep after new motor commands, 1.3-3.4 on average over a walk. A cap of 8
#: stopped 21 % of a walking robot's substeps short (accelerations off by up to 26 %), no faster.
SOLVER_ITERATIONS = 50


@dataclass(frozen=True, slots=True)
class Part:
    """One SimSpark body part at the zero pose.

    ``centre_m``: part centre relative to the torso centre, torso frame (x right, y forward, z up).
    ``shape``: ``box`` (``size_m`` = full lengths x, y, z), ``sphere`` (``size_m[0]`` = radius) or
    ``capsule`` (``size_m`` = radius, cylinder length along z).
    ``collides``: the part has a collider; otherwise it is a point-like mass carrier.
    """

    name: str
    parent: str | None
    centre_m: tuple[float, float, float]
    shape: str
    size_m: tuple[float, ...]
    mass_kg: float
    collides: bool


def _add(a: tuple[float, float, float], b: tuple[float, float, float]) -> tuple[float, float, float]:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def robot_parts(robot_type: int) -> tuple[Part, ...]:
    """All body parts of ``robot_type`` in the server's scene-graph order (torso first)."""
    if robot_type not in TYPE_GEOMETRY:
        raise ValueError(f"robot type must be one of 0-4, got {robot_type!r}")
    t = TYPE_GEOMETRY[robot_type]
    parts = [
        Part("torso", None, (0.0, 0.0, 0.0), "box", (0.1, 0.1, 0.18), 1.2171, True),
        Part("neck", "torso", (0.0, 0.0, 0.09), "capsule", (0.015, 0.08), 0.05, True),
        Part("head", "neck", (0.0, 0.0, 0.155), "sphere", (0.065,), 0.35, True),
    ]
    for sx, p in ((1.0, "r"), (-1.0, "l")):
        shoulder = (sx * 0.098, 0.0, 0.075)
        upperarm = _add(shoulder, (sx * 0.01, 0.02, 0.0))
        elbow = _add(upperarm, (sx * -0.01, t.elbow_y_m, 0.009))
        lowerarm = _add(elbow, (0.0, 0.05, 0.0))
        parts += [
            Part(f"{p}shoulder", "torso", shoulder, "sphere", (0.01,), 0.07, False),
            Part(f"{p}upperarm", f"{p}shoulder", upperarm, "box", (0.07, 0.08, 0.06), 0.15, True),
            Part(f"{p}elbow", f"{p}upperarm", elbow, "sphere", (0.01,), 0.035, False),
            Part(f"{p}lowerarm", f"{p}elbow", lowerarm, "box", (0.05, 0.11, 0.05), 0.2, True),
        ]
    total_foot = 0.16
    toe_len = t.toe_length_m if t.has_toes else 0.0
    foot_len = total_foot - toe_len
    toe_ratio = toe_len / total_foot * 0.5
    for sx, p in ((1.0, "r"), (-1.0, "l")):
        hip = (sx * t.hip1_x_m, -0.01, -0.115)
        thigh = _add(hip, (0.0, 0.01, t.thigh_z_m))
        shank = _add(thigh, (0.0, 0.005, -0.125))
        ankle = _add(shank, (0.0, -0.01, t.ankle_z_m))
        foot = _add(ankle, (0.0, foot_len * 0.5 - 0.05, -0.04))
        parts += [
            Part(f"{p}hip1", "torso", hip, "sphere", (0.01,), 0.09, False),
            Part(f"{p}hip2", f"{p}hip1", hip, "sphere", (0.01,), 0.125, False),
            Part(f"{p}thigh", f"{p}hip2", thigh, "box", (0.07, 0.07, 0.14), 0.275, True),
            Part(f"{p}shank", f"{p}thigh", shank, "box", (0.08, 0.07, 0.11), 0.225, True),
            Part(f"{p}ankle", f"{p}shank", ankle, "sphere", (0.01,), 0.125, False),
            Part(f"{p}foot", f"{p}ankle", foot, "box", (0.08, foot_len, 0.02), (1.0 - toe_ratio) * 0.2, True),
        ]
        if t.has_toes:
            toe = _add(foot, (0.0, total_foot * 0.5, -0.005))
            parts.append(Part(f"{p}toe", f"{p}foot", toe, "box", (0.08, toe_len, 0.01), toe_ratio * 0.2, True))
    return tuple(parts)


def joint_anchor_m(robot_type: int, spec: JointSpec) -> tuple[float, float, float]:
    """Hinge anchor of ``spec`` in the torso frame at the zero pose, as the RSG files place it.

    Equals ``spec.anchor_m`` except for shifts along the hinge axis (lj6 of type 4) and the
    type-4 toe anchor, which the RSG puts at the toe's rear edge (y = 0.069482 instead of the
    table's rounded 0.0695).
    """
    parts = {p.name: p for p in robot_parts(robot_type)}
    child = parts[spec.child]
    c = child.centre_m
    name = spec.perceptor[1:] if spec.perceptor[0] in "rl" else spec.perceptor
    if name in ("lj6",):
        return _add(c, (0.0, -0.03, 0.035))
    if name in ("lj7",):
        return _add(c, (0.0, -0.5 * child.size_m[1], -0.005))
    return spec.anchor_m


def inertia_diag(part: Part) -> tuple[float, float, float]:
    """Principal inertia (kg*m^2) of a uniform-density solid of the part's shape and mass.

    Boxes and spheres use the textbook formulas (ODE ``dMassSetBoxTotal``/``SphereTotal``);
    capsules ODE's ``dMassSetCapsuleTotal`` (cylinder of length L plus two hemispherical caps,
    axis z).
    """
    m = part.mass_kg
    if part.shape == "box":
        x, y, z = part.size_m
        return (m / 12.0 * (y * y + z * z), m / 12.0 * (x * x + z * z), m / 12.0 * (x * x + y * y))
    if part.shape == "sphere":
        r = part.size_m[0]
        i = 0.4 * m * r * r
        return (i, i, i)
    if part.shape == "capsule":
        r, length = part.size_m
        m1 = math.pi * r * r * length  # cylinder, unit density
        m2 = 4.0 / 3.0 * math.pi * r**3  # both caps
        scale = m / (m1 + m2)
        ia = m1 * (0.25 * r * r + length * length / 12.0) + m2 * (0.4 * r * r + 0.375 * r * length + 0.25 * length**2)
        ib = (m1 * 0.5 + m2 * 0.4) * r * r
        return (ia * scale, ia * scale, ib * scale)
    raise ValueError(f"unknown shape {part.shape!r}")


def _f(x: float) -> str:
    """Compact exact-enough number formatting for MJCF (no ``-0``)."""
    s = format(float(x), ".12g")
    return "0" if s in ("-0", "0") else s


def _v(xs: Sequence[float]) -> str:
    return " ".join(_f(x) for x in xs)


def robot_collision_bits(slot: int) -> tuple[int, int]:
    """(contype, conaffinity) of a robot in collision slot ``slot`` (0-29).

    A robot's parts collide with the world, the ball and other robots but never with each other
    (SimSpark's ``disableInnerCollision``): contype has only the robot's own bit, conaffinity
    every bit except it.
    """
    if not 0 <= slot < MAX_ROBOT_SLOTS:
        raise ValueError(f"robot slot must be in 0..{MAX_ROBOT_SLOTS - 1}, got {slot}")
    bit = 1 << (slot + 1)
    return bit, ALL_BITS & ~bit


@dataclass(frozen=True, slots=True)
class RobotPlacement:
    """A robot instance in a scene: type, name prefix, collision slot and torso pose."""

    robot_type: int
    prefix: str
    slot: int = 0
    pos_m: tuple[float, float, float] = (0.0, 0.0, 0.385)
    quat_wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)


def _geom_xml(part: Part, prefix: str, contype: int, conaffinity: int,
              physics: PhysicsParams = DEFAULT_PHYSICS) -> str:
    if part.shape == "box":
        size = _v([s * 0.5 for s in part.size_m])
    elif part.shape == "sphere":
        size = _f(part.size_m[0])
    else:
        size = _v([part.size_m[0], part.size_m[1] * 0.5])
    if part.collides:
        return (
            f'<geom name="{prefix}{part.name}" class="contact" type="{part.shape}" size="{size}" '
            f'contype="{contype}" conaffinity="{conaffinity}" rgba="0.8 0.8 0.85 1"/>'
        )
    return (
        f'<geom name="{prefix}{part.name}" type="{part.shape}" size="{size}" contype="0" conaffinity="0" '
        f'group="1" rgba="0.9 0.8 0.2 1"/>'
    )


def motor_solref(timestep_s: float, physics: PhysicsParams = DEFAULT_PHYSICS) -> tuple[float, float]:
    """``solreffriction`` of every motor tendon for substep ``timestep_s`` (time constant, damping ratio)."""
    return (physics.motor_timeconst_substeps * timestep_s, MOTOR_DAMPRATIO)


def limit_solref(timestep_s: float, physics: PhysicsParams = DEFAULT_PHYSICS) -> tuple[float, float]:
    """``solreflimit`` of every hinge stop for substep ``timestep_s`` (time constant, damping ratio)."""
    return (max(physics.limit_timeconst_s, 2.0 * timestep_s), physics.limit_dampratio)


#: The stop settings at the default substep (kept for callers of the former constant).
LIMIT_SOLREF = limit_solref(DEFAULT_TIMESTEP_S)


def _joint_xml(
    robot_type: int,
    spec: JointSpec,
    prefix: str,
    child_centre: tuple[float, float, float],
    timestep_s: float = DEFAULT_TIMESTEP_S,
    physics: PhysicsParams = DEFAULT_PHYSICS,
) -> str:
    anchor = joint_anchor_m(robot_type, spec)
    pos = tuple(a - c for a, c in zip(anchor, child_centre, strict=True))
    return (
        f'<joint name="{prefix}{spec.perceptor}" class="hinge" pos="{_v(pos)}" axis="{_v(spec.axis)}" '
        f'range="{_f(spec.min_rad)} {_f(spec.max_rad)}"/>'
    )


def robot_body_xml(placement: RobotPlacement, indent: str = "    ", timestep_s: float = DEFAULT_TIMESTEP_S,
                   physics: PhysicsParams = DEFAULT_PHYSICS) -> str:
    """The ``<body>`` tree of one robot (torso with a free joint), for a ``<worldbody>``."""
    t = placement.robot_type
    prefix = placement.prefix
    contype, conaffinity = robot_collision_bits(placement.slot)
    parts = robot_parts(t)
    by_name = {p.name: p for p in parts}
    joint_of_child = {j.child: j for j in joints_for_type(t)}
    children: dict[str, list[Part]] = {}
    for p in parts:
        if p.parent is not None:
            children.setdefault(p.parent, []).append(p)

    lines: list[str] = []

    def emit(part: Part, depth: int) -> None:
        pad = indent * depth
        if part.parent is None:
            pos, extra = placement.pos_m, f' quat="{_v(placement.quat_wxyz)}"'
        else:
            pc = by_name[part.parent].centre_m
            pos, extra = tuple(a - b for a, b in zip(part.centre_m, pc, strict=True)), ""
        lines.append(f'{pad}<body name="{prefix}{part.name}" pos="{_v(pos)}"{extra}>')
        inner = pad + indent
        if part.parent is None:
            lines.append(f'{inner}<freejoint name="{prefix}root"/>')
        else:
            lines.append(inner + _joint_xml(t, joint_of_child[part.name], prefix, part.centre_m, timestep_s, physics))
        lines.append(f'{inner}<inertial pos="0 0 0" mass="{_f(part.mass_kg)}" diaginertia="{_v(inertia_diag(part))}"/>')
        lines.append(inner + _geom_xml(part, prefix, contype, conaffinity, physics))
        if part.parent is None:
            lines.append(f'{inner}<site name="{prefix}imu" pos="0 0 0" size="0.01"/>')
        for ch in children.get(part.name, []):
            emit(ch, depth + 1)
        lines.append(f"{pad}</body>")

    emit(parts[0], 1)
    return "\n".join(lines)


def robot_tendons_xml(placement: RobotPlacement, indent: str = "    ", timestep_s: float = DEFAULT_TIMESTEP_S,
                      physics: PhysicsParams = DEFAULT_PHYSICS) -> str:
    """One motor tendon per hinge (``<prefix><joint>_motor``), coupling it with the clock."""
    lines = []
    for j in joints_for_type(placement.robot_type):
        lines.append(
            f'{indent}<fixed name="{placement.prefix}{j.perceptor}_motor" class="motor">'
            f'<joint joint="{placement.prefix}{j.perceptor}" coef="1"/>'
            f'<joint joint="{clock_name(placement.prefix)}" coef="-1"/></fixed>'
        )
    return "\n".join(lines)


def _header(model_name: str, timestep_s: float, physics: PhysicsParams = DEFAULT_PHYSICS) -> str:
    # midphase off: the world body's bounding-volume tree (field plane, walls, goals) only adds work
    # here; without it collision finds the same contacts in the same order (bit-identical walk) in
    # 11.5 instead of 16.6 us per substep.
    return (
        f'<mujoco model="{model_name}">\n'
        '  <!-- Generated by `python -m server_stub.physics.model --write`; do not edit by hand. -->\n'
        '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>\n'
        f'  <option timestep="{_f(timestep_s)}" gravity="0 0 -9.81" integrator="Euler" solver="Newton" '
        f'iterations="{SOLVER_ITERATIONS}" ls_iterations="50" cone="{physics.contact_cone}" '
        f'impratio="{_f(physics.impratio)}" tolerance="{_f(physics.tolerance)}" '
        f'noslip_iterations="{physics.noslip_iterations}">\n'
        '    <flag energy="disable" midphase="disable"/>\n'
        '  </option>\n'
        '  <visual><global offwidth="1280" offheight="960"/></visual>\n'
        + _defaults_xml(timestep_s, physics)
    )


def _defaults_xml(timestep_s: float, physics: PhysicsParams) -> str:
    """The shared settings, once: robot/field contacts, hinges with their stops, motor tendons."""
    return (
        '  <default>\n'
        f'    <default class="contact"><geom condim="3" friction="{_f(physics.contact_friction)} 0 0" '
        f'solref="{_v(physics.contact_solref)}" solimp="{_v(physics.contact_solimp)}"/></default>\n'
        f'    <default class="hinge"><joint type="hinge" limited="true" '
        f'solreflimit="{_v(limit_solref(timestep_s, physics))}" solimplimit="{_v(physics.limit_solimp)}"/></default>\n'
        f'    <default class="motor"><tendon frictionloss="{_f(MOTOR_MAX_TORQUE_NM)}" '
        f'solreffriction="{_v(motor_solref(timestep_s, physics))}" solimpfriction="{_v(physics.motor_solimp)}"/>'
        '</default>\n'
        '  </default>\n'
    )


def clock_name(prefix: str) -> str:
    """Name of the motor clock body and hinge of the robot with ``prefix``."""
    return f"{prefix}{CLOCK_NAME}"


def _clock_xml(prefix: str, indent: str = "    ") -> str:
    name = clock_name(prefix)
    return (
        f'{indent}<body name="{name}" pos="0 0 -2">\n'
        f'{indent}  <joint name="{name}" type="hinge" axis="0 0 1" armature="{_f(CLOCK_ARMATURE)}"/>\n'
        f'{indent}  <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>\n'
        f"{indent}</body>"
    )


def build_robot_mjcf(robot_type: int, prefix: str = "", timestep_s: float = DEFAULT_TIMESTEP_S,
                     physics: PhysicsParams = DEFAULT_PHYSICS) -> str:
    """A complete MJCF document with one robot (torso at 0.385 m... per type) and its motor clock.

    The robot stands with its soles at z = 0 (no floor in this file; see ``build_scene``).
    """
    height = TYPE_GEOMETRY[robot_type].standing_torso_height_m
    pl = RobotPlacement(robot_type, prefix, 0, (0.0, 0.0, height))
    return (
        _header(f"nao_type{robot_type}", timestep_s, physics)
        + "  <worldbody>\n"
        + _clock_xml(prefix)
        + "\n"
        + robot_body_xml(pl, "  ", timestep_s, physics)
        + "\n  </worldbody>\n  <tendon>\n"
        + robot_tendons_xml(pl, timestep_s=timestep_s, physics=physics)
        + "\n  </tendon>\n</mujoco>\n"
    )


def _box(name: str, pos: Sequence[float], full_size: Sequence[float], rgba: str) -> str:
    return (
        f'    <geom name="{name}" type="box" pos="{_v(pos)}" size="{_v([s * 0.5 for s in full_size])}" '
        f'contype="{WORLD_BIT}" conaffinity="{ALL_BITS}" condim="3" friction="1 0 0" rgba="{rgba}"/>'
    )


def field_xml(physics: PhysicsParams = DEFAULT_PHYSICS) -> str:
    """World geoms: ground plane, four border walls, goal posts/back walls/top plates, lights.

    Every number is in :mod:`agent.field` (which cites the real server's scripts). Walls
    (``soccer.rsg``): 1 m boxes centred at z = 0, x = ±24.99 (51 m long) and y = ±25 (50.98 m
    long). Goals (``goal.rsg``, centre (±15.3, 0, 0.4)): side posts 0.6 x 0.04 x 0.8 centred at
    y = ±1.07 (inner faces at the mouth's ±1.05), back wall 0.04 x 2.1 x 0.8 at 0.28 m behind the
    centre (x = ∓15.58), top plate 0.6 x 2.18 x 0.04 at z = 0.82.
    """
    lines = [
        '    <light name="light0" pos="-10 10 10" dir="1 -1 -1" directional="true" diffuse="0.8 0.8 0.8"/>',
        '    <light name="light1" pos="10 -10 10" dir="-1 1 -1" directional="true" diffuse="0.4 0.4 0.4"/>',
        f'    <geom name="field" class="contact" type="plane" size="26 26 0.5" contype="{WORLD_BIT}" '
        f'conaffinity="{ALL_BITS}" rgba="0.2 0.5 0.2 1"/>',
    ]
    grey = "0.5 0.5 0.5 1"
    wx, wy, t = field.WALL_CENTRE_X_M, field.WALL_CENTRE_Y_M, field.WALL_THICKNESS_M
    lines += [
        _box("wall_left", (-wx, 0, 0), (t, field.WALL_LENGTH_Y_M, t), grey),
        _box("wall_right", (wx, 0, 0), (t, field.WALL_LENGTH_Y_M, t), grey),
        _box("wall_top", (0, wy, 0), (field.WALL_LENGTH_X_M, t, t), grey),
        _box("wall_bottom", (0, -wy, 0), (field.WALL_LENGTH_X_M, t, t), grey),
    ]
    gw, gd, gh, bar = field.GOAL_WIDTH_M, field.GOAL_DEPTH_M, field.GOAL_HEIGHT_M, field.GOAL_BAR_DIAMETER_M
    post_y, back_dx = field.GOAL_POST_CENTRE_Y_M, field.GOAL_BACK_WALL_OFFSET_M
    goals = (("goal_left", -field.GOAL_CENTRE_X_M, 1.0, "1 1 0 1"),
             ("goal_right", field.GOAL_CENTRE_X_M, -1.0, "0 0.6 1 1"))
    for name, gx, sign, rgba in goals:
        cz = gh / 2
        lines += [
            _box(f"{name}_post_m", (gx, -post_y, cz), (gd, bar, gh), rgba),
            _box(f"{name}_post_p", (gx, post_y, cz), (gd, bar, gh), rgba),
            _box(f"{name}_back", (gx - sign * back_dx, 0, cz), (bar, gw, gh), rgba),
            _box(f"{name}_top", (gx, 0, cz + gh / 2 + bar / 2), (gd, gw + 2 * bar, bar), rgba),
        ]
    return "\n".join(lines)


def ball_xml(pos_m: Sequence[float] = (0.0, 0.0, field.BALL_RADIUS_M)) -> str:
    """The ball: sphere r 0.042 m, 0.026 kg, free joint ``ball``, with its resting contact (its
    drag and in-play contact are switched on at run time: ``server_stub/physics/ball.py``)."""
    i = 0.4 * field.BALL_MASS_KG * field.BALL_RADIUS_M**2
    return (
        f'    <body name="ball" pos="{_v(pos_m)}">\n'
        '      <freejoint name="ball"/>\n'
        f'      <inertial pos="0 0 0" mass="{_f(field.BALL_MASS_KG)}" diaginertia="{_v((i, i, i))}"/>\n'
        f'      <geom name="ball" type="sphere" size="{_f(field.BALL_RADIUS_M)}" contype="{WORLD_BIT}" '
        f'conaffinity="{ALL_BITS}" condim="3" friction="1 0 0" solref="{_v(RESTING_BALL_SOLREF)}" '
        'rgba="1 1 1 1"/>\n'
        "    </body>"
    )


def build_scene(robots: Sequence[RobotPlacement] = (), timestep_s: float = DEFAULT_TIMESTEP_S,
                physics: PhysicsParams = DEFAULT_PHYSICS) -> str:
    """A complete MJCF world: the robots' motor clocks, field, walls, goals, ball and ``robots``."""
    body = [*(_clock_xml(r.prefix) for r in robots), field_xml(physics), ball_xml()]
    body += [robot_body_xml(r, "  ", timestep_s, physics) for r in robots]
    tendons = [robot_tendons_xml(r, timestep_s=timestep_s, physics=physics) for r in robots]
    out = _header("rcssserver3d_field", timestep_s, physics)
    out += "  <worldbody>\n" + "\n".join(body) + "\n  </worldbody>\n"
    if tendons:
        out += "  <tendon>\n" + "\n".join(tendons) + "\n  </tendon>\n"
    return out + "</mujoco>\n"


def default_scene_robots() -> tuple[RobotPlacement, ...]:
    """The robot of the committed ``scene.xml``: one type-0 NAO standing at (-2, 0) facing +x."""
    s = math.sqrt(0.5)
    return (RobotPlacement(0, "r0_", 0, (-2.0, 0.0, TYPE_GEOMETRY[0].standing_torso_height_m), (s, 0.0, 0.0, -s)),)


def generated_files() -> dict[str, str]:
    """File name -> content of every committed model file."""
    files = {f"nao_type{t}.xml": build_robot_mjcf(t) for t in sorted(TYPE_GEOMETRY)}
    files["scene.xml"] = build_scene(default_scene_robots())
    return files


def write_files(directory: Path = MODEL_DIR) -> list[Path]:
    """Write ``generated_files()`` into ``directory``; returns the paths written."""
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in generated_files().items():
        path = directory / name
        path.write_text(text, encoding="ascii")
        paths.append(path)
    return paths


def main(argv: Sequence[str] | None = None) -> int:
    """CLI: ``--write`` regenerates the committed files; ``--type T`` prints one robot's MJCF."""
    ap = argparse.ArgumentParser(prog="python -m server_stub.physics.model", description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help=f"write the MJCF files into {MODEL_DIR}")
    ap.add_argument("--type", type=int, choices=sorted(TYPE_GEOMETRY), help="print the MJCF of one robot type")
    args = ap.parse_args(argv)
    if args.write:
        for p in write_files():
            print(p)  # noqa: T201 - CLI output
    elif args.type is not None:
        print(build_robot_mjcf(args.type), end="")  # noqa: T201 - CLI output
    else:
        ap.print_help()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
