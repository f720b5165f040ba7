"""PD joint control for rcssserver3d's velocity motors (pure functions + a thin per-robot wrapper).

The server's hinge effector takes a motor **velocity** in rad/s; the perceptor reports the angle
in degrees. The control law per joint is::

    v [rad/s] = kp_per_s * (target - angle_pred) [rad] + kd * (target_rate - angle_rate) [rad/s]

then the target is first clamped into ``[min + margin, max - margin]`` and ``v`` to the joint's
maximum speed and away from its stops.

Pipeline delay (docs/server-facts.md §7.2): the perception stamped ``T`` shows the state at
``T``; the reply to it is applied during the physics step ``[T + dt, T + 2 dt]``, while the step
``[T, T + dt]`` still runs the *previous* command (the one "in flight"). So the controller

* predicts the angle at the start of its own step, ``angle_pred = angle + rate * delay_s`` with
  ``delay_s = dt`` and ``rate`` = the in-flight command when known (exact while the motor is not
  torque-saturated), else the measured rate;
* aims at the target of the moment the command ends, ``target(T + lead_cycles * dt)`` with
  ``lead_cycles = 2`` by default (the caller evaluates the target there; see
  :class:`agent.behaviours.walk.WalkBehaviour`).

Stops: U0.7.3 ignores a new command while the joint is at or over a stop, so the previous speed
keeps driving it into the stop and the joint locks. Hence: targets are clamped inside the range,
the speed is limited so that ``angle_pred + v * dt`` stays ``stop_guard_deg`` inside the range,
and a command that would push a joint already at/over a stop further is replaced by 0.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from agent.protocol.timing import CYCLE_S
from agent.robot_types import JointSpec, joint_by_perceptor

DEG = math.pi / 180.0
RAD = 180.0 / math.pi
DEFAULT_CYCLE_S = CYCLE_S
DEFAULT_STOP_GUARD_DEG = 0.5


def clamp_target_deg(target_deg: float, min_deg: float, max_deg: float, margin_deg: float) -> float:
    """``target_deg`` clamped into ``[min + margin, max - margin]`` (the midpoint if that is empty)."""
    lo, hi = min_deg + margin_deg, max_deg - margin_deg
    if lo > hi:
        return 0.5 * (min_deg + max_deg)
    return lo if target_deg < lo else hi if target_deg > hi else target_deg


def predict_angle_deg(angle_deg: float, rate_deg_s: float, delay_s: float) -> float:
    """Angle expected ``delay_s`` later if the joint keeps moving at ``rate_deg_s`` (works on arrays)."""
    return angle_deg + rate_deg_s * delay_s


def pd_speed_rad_s(
    target_deg: float, target_rate_deg_s: float, angle_deg: float, angle_rate_deg_s: float,
    kp_per_s: float, kd: float,
) -> float:
    """Unclamped PD velocity in rad/s from degree inputs (elementwise on numpy arrays too)."""
    return (kp_per_s * (target_deg - angle_deg) + kd * (target_rate_deg_s - angle_rate_deg_s)) * DEG


def limit_speed_rad_s(
    speed_rad_s: float, angle_deg: float, angle_pred_deg: float, min_deg: float, max_deg: float,
    max_speed_rad_s: float, dt_s: float = DEFAULT_CYCLE_S, stop_guard_deg: float | None = DEFAULT_STOP_GUARD_DEG,
) -> float:
    """Clamp to ``max_speed_rad_s``, keep the predicted end angle inside the stops, never push into a stop.

    ``angle_deg`` is the measured angle, ``angle_pred_deg`` the angle when the command starts to act.
    With ``stop_guard_deg`` None only the "at/over a stop and pushing further -> 0" rule applies.
    """
    v = speed_rad_s
    if stop_guard_deg is not None and dt_s > 0.0:
        v_hi = (max_deg - stop_guard_deg - angle_pred_deg) * DEG / dt_s
        v_lo = (min_deg + stop_guard_deg - angle_pred_deg) * DEG / dt_s
        if v_lo <= v_hi:
            v = v_hi if v > v_hi else v_lo if v < v_lo else v
    if v > max_speed_rad_s:
        v = max_speed_rad_s
    elif v < -max_speed_rad_s:
        v = -max_speed_rad_s
    if (angle_deg >= max_deg and v > 0.0) or (angle_deg <= min_deg and v < 0.0):
        v = 0.0
    return v


@dataclass(slots=True)
class PdController:
    """Per-robot PD over named joints (perceptor names), gains per joint group.

    ``gains``: group -> (kp_per_s, kd); joints of groups not listed use ``default_gains``.
    """

    robot_type: int = 0
    default_gains: tuple[float, float] = (20.0, 0.0)
    gains: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    margin_deg: float = 1.0
    cycle_s: float = DEFAULT_CYCLE_S
    delay_s: float = DEFAULT_CYCLE_S
    stop_guard_deg: float | None = DEFAULT_STOP_GUARD_DEG
    _joints: dict[str, JointSpec] = field(init=False, repr=False)
    _rows: dict[str, tuple[float, float, float, float, float]] = field(init=False, repr=False)
    #: per joint, for :meth:`speeds`: the row plus the clamp bounds of the target (or the midpoint
    #: of an empty range) and the stop guard's bounds; built for the settings in ``_fast_key``
    _fast_rows: dict[str, tuple[float, ...]] = field(init=False, repr=False, default_factory=dict)
    _fast_key: tuple[float, float | None] | None = field(init=False, repr=False, default=None)

    def __post_init__(self) -> None:
        self._joints = joint_by_perceptor(self.robot_type)
        # per joint: (min_deg, max_deg, max_speed_rad_s, kp_per_s, kd), precomputed for the per-cycle loop
        self._rows = {
            n: (j.min_deg, j.max_deg, j.max_speed_rad_s, *self.gains.get(j.group, self.default_gains))
            for n, j in self._joints.items()
        }

    def joint(self, name: str) -> JointSpec:
        return self._joints[name]

    def clamp_target(self, name: str, target_deg: float) -> float:
        j = self._joints[name]
        return clamp_target_deg(target_deg, j.min_deg, j.max_deg, self.margin_deg)

    def speed(
        self, name: str, target_deg: float, target_rate_deg_s: float, angle_deg: float, rate_deg_s: float,
        in_flight_rad_s: float | None = None,
    ) -> float:
        """Command (rad/s) for one joint; ``in_flight_rad_s`` (the previous command) refines the prediction."""
        lo, hi, vmax, kp, kd = self._rows[name]
        tgt = clamp_target_deg(target_deg, lo, hi, self.margin_deg)
        pred_rate = rate_deg_s if in_flight_rad_s is None else in_flight_rad_s * RAD
        pred = angle_deg + pred_rate * self.delay_s
        v = (kp * (tgt - pred) + kd * (target_rate_deg_s - rate_deg_s)) * DEG
        return limit_speed_rad_s(v, angle_deg, pred, lo, hi, vmax, self.cycle_s, self.stop_guard_deg)

    def speeds(
        self, targets_deg: Mapping[str, float], target_rates_deg_s: Mapping[str, float],
        angles_deg: Mapping[str, float], rates_deg_s: Mapping[str, float],
        in_flight_rad_s: Mapping[str, float] | None = None,
    ) -> dict[str, float]:
        """Commands for every joint in ``targets_deg`` that the perception reports (others skipped).

        Same arithmetic as :meth:`speed` per joint (inlined: this runs for ~22 joints every cycle).
        """
        out: dict[str, float] = {}
        key = (self.margin_deg, self.stop_guard_deg)
        if key != self._fast_key:
            self._fast_rows = self._build_fast_rows()
            self._fast_key = key
        rows = self._fast_rows
        fl_map = in_flight_rad_s or {}
        delay = self.delay_s
        dt = self.cycle_s
        use_guard = self.stop_guard_deg is not None and dt > 0.0
        rate_get = rates_deg_s.get
        trate_get = target_rates_deg_s.get
        fl_get = fl_map.get
        angle_get = angles_deg.get
        for name, target in targets_deg.items():
            row = rows.get(name)
            if row is None:
                continue
            angle = angle_get(name)
            if angle is None:
                continue
            lo, hi, vmax, kp, kd, t_lo, t_hi, mid, g_hi, g_lo = row
            # clamp_target_deg
            if mid is not None:
                tgt = mid
            else:
                tgt = t_lo if target < t_lo else t_hi if target > t_hi else target
            rate = rate_get(name, 0.0)
            fl = fl_get(name)
            pred = angle + (rate if fl is None else fl * RAD) * delay
            v = (kp * (tgt - pred) + kd * (trate_get(name, 0.0) - rate)) * DEG
            # limit_speed_rad_s
            if use_guard:
                v_hi = (g_hi - pred) * DEG / dt
                v_lo = (g_lo - pred) * DEG / dt
                if v_lo <= v_hi:
                    v = v_hi if v > v_hi else v_lo if v < v_lo else v
            if v > vmax:
                v = vmax
            elif v < -vmax:
                v = -vmax
            if (angle >= hi and v > 0.0) or (angle <= lo and v < 0.0):
                v = 0.0
            out[name] = v
        return out

    def _build_fast_rows(self) -> dict[str, tuple[float, ...]]:
        """Per joint: (min, max, max speed, kp, kd, target low, target high, midpoint or None,
        max - guard, min + guard), the same sums :meth:`speed` forms per call."""
        margin = self.margin_deg
        guard = 0.0 if self.stop_guard_deg is None else self.stop_guard_deg
        out: dict[str, tuple[float, ...]] = {}
        for name, (lo, hi, vmax, kp, kd) in self._rows.items():
            t_lo, t_hi = lo + margin, hi - margin
            mid = 0.5 * (lo + hi) if t_lo > t_hi else None
            out[name] = (lo, hi, vmax, kp, kd, t_lo, t_hi, mid, hi - guard, lo + guard)  # type: ignore[assignment]
        return out

    def clamp_targets(self, targets_deg: Mapping[str, float]) -> dict[str, float]:
        """:meth:`clamp_target` for every entry (KeyError for an unknown joint, like it)."""
        margin = self.margin_deg
        joints = self._joints
        out: dict[str, float] = {}
        for name, target in targets_deg.items():
            j = joints[name]
            out[name] = clamp_target_deg(target, j.min_deg, j.max_deg, margin)
        return out
