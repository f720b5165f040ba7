"""Fall detection from the accelerometer (ACC) and gyroscope (GYR), per cycle.

ACC is the proper acceleration in the torso frame (x right, y forward, z up): about
(0, 0, 9.81) m/s^2 upright at rest, so its direction is the torso's "up" as seen from gravity.
The torso tilt is the angle between ACC and the torso z axis.

Rule (defaults, chosen for a walking NAO):

* a reading is *valid* when ``0.5 g <= |ACC| <= 1.5 g``: free fall (|ACC| ~ 0, e.g. dropped
  after a beam) and impacts (foot strikes, hitting the ground: several g) say nothing about
  the gravity direction, so they are skipped -- they neither count towards a fall nor reset it;
* a valid reading also needs ``|GYR| <= 400 deg/s`` (the torso is not spinning fast, so the
  specific force is dominated by gravity);
* ``tilt > 60 deg`` on ``5`` consecutive valid readings (0.1 s) means fallen. 60 deg is past
  any recoverable lean of a walking NAO (magmaChallenge calls a fall at up-vector z < 0.6, i.e.
  53 deg from the *true* torso pose; ACC adds the walk's accelerations, so a little more margin)
  and 5 cycles filters single noisy readings while a real fall lasts far longer;
* a valid reading with ``tilt <= 60 deg`` resets the count. ``fallen`` latches until
  :meth:`FallDetector.reset`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

G_M_S2 = 9.81


def tilt_deg(accel_m_s2: Sequence[float]) -> float | None:
    """Angle (deg) between the measured specific force and the torso z axis; None for a zero vector."""
    ax, ay, az = float(accel_m_s2[0]), float(accel_m_s2[1]), float(accel_m_s2[2])
    n = math.sqrt(ax * ax + ay * ay + az * az)
    if n == 0.0 or not math.isfinite(n):
        return None
    c = max(-1.0, min(1.0, az / n))
    return math.degrees(math.acos(c))


@dataclass(slots=True)
class FallDetector:
    """Stateful per-cycle detector; see the module docstring for the rule."""

    tilt_threshold_deg: float = 60.0
    min_cycles: int = 5
    min_accel_g: float = 0.5
    max_accel_g: float = 1.5
    max_gyro_deg_s: float = 400.0
    fallen: bool = False
    count: int = 0

    def reset(self) -> None:
        self.fallen = False
        self.count = 0

    def update(self, accel_m_s2: Sequence[float] | None, gyro_deg_s: Sequence[float] | None = None) -> bool:
        """Feed one cycle's readings; returns ``fallen`` (latched)."""
        if self.fallen or accel_m_s2 is None:
            return self.fallen
        ax, ay, az = float(accel_m_s2[0]), float(accel_m_s2[1]), float(accel_m_s2[2])
        n = math.sqrt(ax * ax + ay * ay + az * az)
        if not (self.min_accel_g * G_M_S2 <= n <= self.max_accel_g * G_M_S2):
            return self.fallen
        if gyro_deg_s is not None:
            gx, gy, gz = float(gyro_deg_s[0]), float(gyro_deg_s[1]), float(gyro_deg_s[2])
            if math.sqrt(gx * gx + gy * gy + gz * gz) > self.max_gyro_deg_s:
                return self.fallen
        # tilt_deg((ax, ay, az)) with the norm already at hand (the same n: the same sums and root)
        if n == 0.0 or not math.isfinite(n):
            t = None
        else:
            t = math.degrees(math.acos(max(-1.0, min(1.0, az / n))))
        if t is not None and t > self.tilt_threshold_deg:
            self.count += 1
            if self.count >= self.min_cycles:
                self.fallen = True
        else:
            self.count = 0
        return self.fallen
