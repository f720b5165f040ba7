"""The stub's physics settings in one value (``PhysicsParams``): contact, motor row, joint stops,
solver and the emulation of ODE's auto-disable.

The defaults are the calibrated model (``docs/calibration.md`` says how each was
chosen against the real rcssserver3d 0.7.3). Other values exist for the calibration itself: the
stub takes ``--physics KEY=VALUE`` (repeatable), e.g. ``--physics impratio=0.5``, and the
sim-vs-real instrument walks gait sets on such variants.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

__all__ = ["CONTACT_LAWS", "DEFAULT_PHYSICS", "RESTING_BALL_SOLREF", "PhysicsParams", "parse_physics_overrides",
           "physics_variant_items"]


@dataclass(frozen=True, slots=True)
class PhysicsParams:
    """MuJoCo settings that stand in for SimSpark's ODE world (units in the names).

    Contacts robot <-> field (ODE: mu = inf with force-dependent slip 5e-3 m/s per N, soft ERP
    0.4, CFM 1e-4): ``contact_friction`` (mu), ``contact_cone`` (``elliptic``/``pyramidal``),
    ``contact_solref`` (time constant s, damping ratio), ``contact_solimp``; ``impratio`` scales
    the frictional rows' stiffness against the normal one (MuJoCo's soft friction creeps in
    proportion to ``1 / impratio``; ODE's FDS creeps in proportion to the force).
    Motor row (ODE angular motor, FMax 10 N*m): ``motor_timeconst_substeps`` (time constant in
    substeps), ``motor_solimp``. Joint stops: ``limit_timeconst_s``, ``limit_dampratio``, ``limit_solimp``;
    ``stop_rule_allowance_deg``:
    the 0.7.3 rule (a command is ignored while the joint is at or past a stop) counts a joint as
    past its stop only beyond this many degrees (a soft stop holds a driven joint a little past
    the limit, where ODE's hard stop holds it at the limit and keeps taking commands).
    Solver: ``tolerance``, ``noslip_iterations`` (MuJoCo's post-solve that removes friction creep).
    ``auto_disable``: emulate ODE's auto-disable (a robot whose every body moved slower than
    ``auto_disable_speed`` m/s and rad/s for ``auto_disable_cycles`` cycles freezes until one of
    its hinges is commanded a non-zero speed; a trainer ``move`` does not wake it).
    Ball (``ball.rsg``: a DragController with linear drag 0.01 and angular drag 0.00005, a contact
    with bounce 0.8, soft ERP 0.35 and CFM 0.05): ``ball_linear_drag_n_s_m`` (force per m/s) and
    ``ball_angular_drag_n_m_s`` (torque per rad/s) as the ball's dof damping, and
    ``ball_contact_solref`` in MuJoCo's direct form (-stiffness 1/s^2, -damping 1/s) for the ball's
    contacts with the field and the robots (the ball geom has the higher priority).
    """

    contact_friction: float = 100.0
    contact_cone: str = "elliptic"
    contact_solref: tuple[float, float] = (0.04, 1.1)
    contact_solimp: tuple[float, float, float] = (0.95, 0.99, 0.001)
    impratio: float = 0.12
    motor_timeconst_substeps: float = 2.0
    motor_solimp: tuple[float, float, float] = (0.9999, 0.9999, 0.001)
    limit_timeconst_s: float = 0.006
    limit_dampratio: float = 0.3
    limit_solimp: tuple[float, float, float] = (0.95, 0.99, 0.001)
    stop_rule_allowance_deg: float = 3.0
    tolerance: float = 1e-8
    noslip_iterations: int = 0
    auto_disable: bool = True
    auto_disable_speed: float = 0.01
    auto_disable_cycles: int = 10
    ball_linear_drag_n_s_m: float = 0.01
    ball_angular_drag_n_m_s: float = 0.00006
    ball_contact_solref: tuple[float, float] = (-1900.0, -14.0)
    contact_law: str = "mujoco"
    ode_field_erp: float = 0.4
    ode_field_cfm: float = 1e-4
    ode_slip: float = 5e-3
    ode_surface_layer_m: float = 0.001
    ode_robot_erp: float = 0.6

    def __post_init__(self) -> None:
        if self.contact_cone not in ("elliptic", "pyramidal"):
            raise ValueError(f"contact_cone must be 'elliptic' or 'pyramidal', got {self.contact_cone!r}")
        if self.contact_law not in CONTACT_LAWS:
            raise ValueError(f"contact_law must be one of {', '.join(CONTACT_LAWS)}, got {self.contact_law!r}")
        if self.contact_law != "mujoco" and self.contact_cone != "elliptic":
            raise ValueError(f"contact_law={self.contact_law} needs contact_cone=elliptic")
        if not (0 <= self.ode_field_erp <= 1 and 0 <= self.ode_robot_erp <= 1):
            raise ValueError("ode_field_erp and ode_robot_erp must lie in [0, 1]")
        if not (self.ode_field_cfm > 0 and self.ode_slip > 0 and self.ode_surface_layer_m >= 0):
            raise ValueError("ode_field_cfm and ode_slip must be positive, ode_surface_layer_m >= 0")
        for name in ("contact_friction", "impratio", "motor_timeconst_substeps", "limit_timeconst_s",
                     "limit_dampratio", "tolerance"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)!r}")
        if self.noslip_iterations < 0 or self.auto_disable_cycles < 1:
            raise ValueError("noslip_iterations must be >= 0 and auto_disable_cycles >= 1")

    def replace(self, **changes: Any) -> PhysicsParams:
        return dataclasses.replace(self, **changes)

    def differences(self) -> dict[str, Any]:
        """The settings that differ from the defaults (for logs and result files)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                if getattr(self, f.name) != getattr(DEFAULT_PHYSICS, f.name)}


CONTACT_LAWS = ("mujoco", "fds", "ode")

DEFAULT_PHYSICS = PhysicsParams()

#: The contact of a ball that is not in play (time constant s, damping ratio): the model's
#: resting ball, which every committed walking trial was run with (``server_stub/physics/ball.py``).
RESTING_BALL_SOLREF = (0.02, 0.3)


def _convert(name: str, text: str, default: Any) -> Any:
    if isinstance(default, bool):
        low = text.strip().lower()
        if low in ("1", "true", "yes", "on"):
            return True
        if low in ("0", "false", "no", "off"):
            return False
        raise ValueError(f"physics setting {name} takes true or false, got {text!r}")
    if isinstance(default, tuple):
        parts = [p for p in text.replace(",", " ").split() if p]
        if len(parts) != len(default):
            raise ValueError(f"physics setting {name} takes {len(default)} numbers, got {text!r}")
        try:
            return tuple(float(p) for p in parts)
        except ValueError:
            raise ValueError(f"physics setting {name} takes numbers, got {text!r}") from None
    if isinstance(default, int):
        try:
            return int(text)
        except ValueError:
            raise ValueError(f"physics setting {name} takes an integer, got {text!r}") from None
    if isinstance(default, float):
        try:
            return float(text)
        except ValueError:
            raise ValueError(f"physics setting {name} takes a number, got {text!r}") from None
    return text.strip()


def parse_physics_overrides(items: Iterable[str], base: PhysicsParams = DEFAULT_PHYSICS) -> PhysicsParams:
    """``["impratio=0.5", "contact_solref=0.02 1"]`` -> ``base`` with those settings; ``ValueError``
    naming the setting (and the known ones) on a typo or a bad value."""
    known = {f.name for f in dataclasses.fields(PhysicsParams)}
    changes: dict[str, Any] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep:
            raise ValueError(f"physics setting {item!r} is not KEY=VALUE")
        if name not in known:
            raise ValueError(f"unknown physics setting {name!r}; known: {', '.join(sorted(known))}")
        changes[name] = _convert(name, value, getattr(base, name))
    return base.replace(**changes)


def physics_variant_items(variant: str) -> tuple[str, ...]:
    """``"contact_friction=1; contact_solref=0.04 3"`` -> ``("contact_friction=1", "contact_solref=0.04 3")``:
    one physics variant (``;``-separated ``KEY=VALUE`` settings, "" = the calibrated model) as the
    items of ``tfswalk stub --physics``; ``ValueError`` naming the bad setting."""
    items = tuple(part.strip() for part in variant.split(";") if part.strip())
    parse_physics_overrides(items)
    return items
