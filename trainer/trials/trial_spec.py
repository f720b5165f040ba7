"""Trial definitions: where a trial starts, how long it runs, when it ends (pure data).

World frame: x towards the right goal, y to the top touch line, z up (m). A trial has its
own frame: origin at the start position, +x along the start heading. Headings in degrees,
0 = world +x, counter-clockwise positive.

Two trials:

* ``paper`` — the paper's 77 s walk from the trial's own origin, fitness ``x − 0.5·|y|``
  (trial frame). The paper starts at the field centre; the real field's walls at ±25 m leave
  too little room for a fast 77 s walk along x, so the trial runs along the field's diagonal:
  from (−21, −21) heading 45°, which leaves about 63 m of free floor before the margin at the
  far walls (the goals, x from ±15 to ±15.6 and |y| <= 1.09 (:mod:`agent.field`), are off that
  line). A gait that reaches the margin before 77 s ends early and is scored by its progress
  rate × 77 s (``extrapolated``).
* ``run`` — the league's run challenge (magmaChallenge): start (−13.5, 0) heading 0, 20 s,
  stop at x ≥ 14.5, fall costs 2 m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from agent.field import BALL_RADIUS_M
from trainer.trials.fitness import PAPER_TRIAL_DURATION_S, WALL_MARGIN_M


@dataclass(frozen=True, slots=True)
class TrialSpec:
    """One kind of trial.

    ``duration_s``: walking time after PlayOn. ``settle_s``: standing time after the robot is
    placed, before PlayOn. ``wall_margin_m``: the trial ends when the torso comes this close
    to a wall (or, for ``run``, passes ``finish_x_m``). ``judge``: the name of the trial's
    referee in ``trainer.trials.judges.JUDGES`` (``paper`` or ``run``).
    """

    name: str
    start_xy_m: tuple[float, float]
    heading_deg: float
    duration_s: float
    settle_s: float = 1.0
    wall_margin_m: float = WALL_MARGIN_M
    finish_x_m: float | None = None
    ball_park_m: tuple[float, float, float] = (14.0, -9.0, BALL_RADIUS_M)
    judge: str = "paper"

    @property
    def heading_rad(self) -> float:
        return math.radians(self.heading_deg)

    def with_duration(self, duration_s: float) -> TrialSpec:
        return replace(self, duration_s=duration_s)


PAPER_TRIAL = TrialSpec(name="paper", start_xy_m=(-21.0, -21.0), heading_deg=45.0, duration_s=PAPER_TRIAL_DURATION_S)
RUN_TRIAL = TrialSpec(
    name="run", start_xy_m=(-13.5, 0.0), heading_deg=0.0, duration_s=20.0, settle_s=4.0, finish_x_m=14.5,
    ball_park_m=(0.0, -9.0, BALL_RADIUS_M), judge="run",
)
TRIALS: dict[str, TrialSpec] = {"paper": PAPER_TRIAL, "run": RUN_TRIAL}


def trial_by_name(name: str) -> TrialSpec:
    """The trial called ``name``; ``ValueError`` naming the choices otherwise."""
    try:
        return TRIALS[name]
    except KeyError:
        raise ValueError(f"unknown trial {name!r}; choose one of {sorted(TRIALS)}") from None

