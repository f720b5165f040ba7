"""Truncated Fourier Series (TFS) gait generator (Shafii et al., eq. (4) with n = 1).

Pure functions of the gait phase; no state, no I/O. The exact equations, the choice made
for the lower hip portion ("the sign trap of B") and the mapping onto the NAO's joints are
in ``docs/tfs-gait.md``. Summary, with the phase ``phi = omega * t`` (wrapped to [0, 2*pi)):

* hip (paper's theta_h, NAO ``lj3``, + = thigh forward)::

      phi in [0, pi):     ch + A * sin(phi)             upper portion, reaches ch + A at pi/2
      phi in [pi, 2*pi):  ch + B * sin(phi - pi)        lower portion, reaches ch + B at 3*pi/2
                          (= ch + B*|sin(phi)|: with B <= 0 the thigh goes BEHIND ch)

* knee (paper's theta_k, NAO ``lj4``, flexion negative; ck <= 0, C <= 0)::

      phi in [pi/2, 3*pi/2]: ck                           lock: hip maximum -> hip minimum
      otherwise:             ck + C * sin(phi - 3*pi/2)   = ck + C * cos(phi), active half-sine
                                                          (ck at both lock ends, ck + C at phi = 0)

* ankle (NAO ``lj5``, + = toes up): ``-(lj3 + lj4)`` keeps the sole parallel to the torso.

The right leg uses ``phi + pi`` (half a period later). Same signs on both legs for
lj3/lj4/lj5 (mirror rules, docs/server-facts.md §5).

Units: angles in degrees, ``omega`` in radians per unit of ``t`` (the caller chooses: the gait
file's default is radians per 20 ms cycle, so ``t`` is in cycles). Rates returned by the
``*_rates`` functions are in degrees per unit of ``t``; multiply by ``1 / cycle_s`` for deg/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

TWO_PI = 2.0 * math.pi
HALF_PI = 0.5 * math.pi
THREE_HALF_PI = 1.5 * math.pi

#: Sagittal joints the generator drives, per leg (perceptor names without the side letter).
SAGITTAL_SUFFIXES = ("lj3", "lj4", "lj5")
LEFT_SAGITTAL = ("llj3", "llj4", "llj5")
RIGHT_SAGITTAL = ("rlj3", "rlj4", "rlj5")


@dataclass(frozen=True, slots=True)
class TfsParams:
    """The six TFS genes in the paper's order (ch, ck, A, B, C, omega).

    ``ch_deg``: hip offset; ``ck_deg``: knee offset (<= 0 on the NAO, flexion negative);
    ``a_deg`` (>= 0): hip amplitude of the upper (forward) portion; ``b_deg`` (<= 0): hip
    amplitude of the lower (backward) portion; ``c_deg`` (<= 0): knee flexion amplitude of
    the active (swing) half; ``omega``: phase rate in radians per unit of time (see the
    module docstring).
    """

    ch_deg: float
    ck_deg: float
    a_deg: float
    b_deg: float
    c_deg: float
    omega: float

    @property
    def period(self) -> float:
        """Gait period (two steps) in the time unit of ``omega``."""
        return TWO_PI / self.omega


def wrap_phase(phase_rad: float) -> float:
    """``phase_rad`` wrapped into [0, 2*pi)."""
    p = math.fmod(phase_rad, TWO_PI)
    if p < 0.0:
        p += TWO_PI
    if p >= TWO_PI:  # fmod of a tiny negative number plus 2*pi can round to 2*pi
        p = 0.0
    return p


def hip_deg(p: TfsParams, phase_rad: float) -> float:
    """Hip pitch target (deg, + = thigh forward) at ``phase_rad``."""
    phi = wrap_phase(phase_rad)
    if phi < math.pi:
        return p.ch_deg + p.a_deg * math.sin(phi)
    return p.ch_deg + p.b_deg * math.sin(phi - math.pi)


def knee_deg(p: TfsParams, phase_rad: float) -> float:
    """Knee target (deg, flexion negative) at ``phase_rad``: locked at ck on [pi/2, 3*pi/2]."""
    phi = wrap_phase(phase_rad)
    if HALF_PI <= phi <= THREE_HALF_PI:
        return p.ck_deg
    return p.ck_deg + p.c_deg * math.cos(phi)


def leg_targets(p: TfsParams, phase_rad: float) -> tuple[float, float, float]:
    """(lj3, lj4, lj5) targets in degrees for one leg at ``phase_rad``.

    The ankle keeps the foot parallel to the torso: lj3 + lj4 + lj5 = 0.
    """
    phi = wrap_phase(phase_rad)
    if phi < math.pi:
        hip = p.ch_deg + p.a_deg * math.sin(phi)
    else:
        hip = p.ch_deg + p.b_deg * math.sin(phi - math.pi)
    if HALF_PI <= phi <= THREE_HALF_PI:
        knee = p.ck_deg
    else:
        knee = p.ck_deg + p.c_deg * math.cos(phi)
    return hip, knee, -(hip + knee)


def leg_rates(p: TfsParams, phase_rad: float) -> tuple[float, float, float]:
    """d/dt of (lj3, lj4, lj5) in degrees per unit of time of ``omega``, analytically.

    At the portion boundaries the one-sided derivative of the portion that starts there is used.
    """
    phi = wrap_phase(phase_rad)
    w = p.omega
    if phi < math.pi:
        hip_r = p.a_deg * w * math.cos(phi)
    else:
        hip_r = p.b_deg * w * math.cos(phi - math.pi)
    if HALF_PI <= phi < THREE_HALF_PI:
        knee_r = 0.0
    else:
        knee_r = -p.c_deg * w * math.sin(phi)
    return hip_r, knee_r, -(hip_r + knee_r)


def _leg_targets_and_rates(p: TfsParams, phase_rad: float) -> tuple[float, float, float, float, float, float]:
    """:func:`leg_targets` and :func:`leg_rates` at ``phase_rad`` in one call (the phase wrapped
    once; the same arithmetic as those two)."""
    phi = wrap_phase(phase_rad)
    w = p.omega
    if phi < math.pi:
        hip = p.ch_deg + p.a_deg * math.sin(phi)
        hip_r = p.a_deg * w * math.cos(phi)
    else:
        hip = p.ch_deg + p.b_deg * math.sin(phi - math.pi)
        hip_r = p.b_deg * w * math.cos(phi - math.pi)
    if HALF_PI <= phi <= THREE_HALF_PI:
        knee = p.ck_deg
    else:
        knee = p.ck_deg + p.c_deg * math.cos(phi)
    if HALF_PI <= phi < THREE_HALF_PI:
        knee_r = 0.0
    else:
        knee_r = -p.c_deg * w * math.sin(phi)
    return hip, knee, -(hip + knee), hip_r, knee_r, -(hip_r + knee_r)


def gait_targets(p: TfsParams, t: float) -> dict[str, float]:
    """Sagittal targets (deg) of both legs at time ``t`` (unit of ``omega``, e.g. cycles).

    Left leg at phase ``omega * t``, right leg half a period later. Keys: perceptor names.
    """
    phase = p.omega * t
    lh, lk, la = leg_targets(p, phase)
    rh, rk, ra = leg_targets(p, phase + math.pi)
    return {"llj3": lh, "llj4": lk, "llj5": la, "rlj3": rh, "rlj4": rk, "rlj5": ra}


def gait_rates(p: TfsParams, t: float) -> dict[str, float]:
    """d/dt of :func:`gait_targets` in degrees per unit of time of ``omega``."""
    phase = p.omega * t
    lh, lk, la = leg_rates(p, phase)
    rh, rk, ra = leg_rates(p, phase + math.pi)
    return {"llj3": lh, "llj4": lk, "llj5": la, "rlj3": rh, "rlj4": rk, "rlj5": ra}


def gait_targets_and_rates_deg(
    p: TfsParams, phase_rad: float, omega_rad_s: float
) -> tuple[dict[str, float], dict[str, float]]:
    """Targets (deg) and rates (deg/s) of both legs at a given left-leg phase.

    ``omega_rad_s`` converts phase rates to time rates (``p.omega`` is not used for that, so
    ``p`` may be in any time base). This is the per-cycle entry point of the walk behaviour.
    """
    lh, lk, la, lhr, lkr, lar = _leg_targets_and_rates(p, phase_rad)
    rh, rk, ra, rhr, rkr, rar = _leg_targets_and_rates(p, phase_rad + math.pi)
    scale = omega_rad_s / p.omega if p.omega != 0.0 else 0.0
    targets = {"llj3": lh, "llj4": lk, "llj5": la, "rlj3": rh, "rlj4": rk, "rlj5": ra}
    rates = {
        "llj3": lhr * scale, "llj4": lkr * scale, "llj5": lar * scale,
        "rlj3": rhr * scale, "rlj4": rkr * scale, "rlj5": rar * scale,
    }
    return targets, rates
