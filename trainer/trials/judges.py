"""Judges: the referee of one trial type, fed the walk sample by sample (pure).

A :class:`Judge` sees two streams of one walk, both stamped with the game time since PlayOn
(s; the trainer sets it to 0 with PlayOn):

* :meth:`Judge.update` — the torso pose of every monitor frame (every second cycle):
  world position (x, y, z, m; x towards the right goal, y to the top touch line, z up) and
  the torso up-vector's z; returns True once the trial is over;
* :meth:`Judge.perceive` — the foot pressure (``FRP``) of every agent perception, for
  judges that score the feet; then :meth:`Judge.wants_perceptions` tells the driver whether
  the perceptions up to the last judged frame have all arrived (they lag the monitor frames
  by a cycle or two);

and :meth:`Judge.result` gives the :class:`~trainer.trials.fitness.TrialResult`. Each trial type
names its judge (``TrialSpec.judge``) in :data:`JUDGES`; :func:`make_judge` builds it. Both
trial drivers use them: the socket :class:`trainer.engines.session.TrialSession` and the in-process
:class:`trainer.engines.inprocess.InProcessTrial`.

A new trial type: a ``TrialSpec`` in ``trainer/trials/trial_spec.py`` and, if it scores differently,
a judge class here registered in :data:`JUDGES` under the spec's ``judge`` name.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import ClassVar, Protocol

from agent.protocol.perceptors import ForceResistance
from trainer.trials.fitness import (
    PaperTrialJudge,
    TrackSample,
    TrialResult,
    feet_off_ground_fraction,
    is_fallen,
    run_challenge_score,
)
from trainer.trials.trial_spec import TrialSpec

__all__ = ["JUDGES", "Judge", "JudgeFactory", "RunChallengeJudge", "make_judge", "paper_judge"]

#: Perceptions the driver may run past the last judged monitor frame to collect its feet.
MAX_EXTRA_PERCEPTIONS = 4


class Judge(Protocol):
    """The referee of one trial (see the module docstring for the two input streams)."""

    #: :meth:`perceive` reads the FRP (a driver may leave the feet out of the perceptions otherwise)
    reads_foot_forces: ClassVar[bool]

    def update(self, t_s: float, pos_m: Sequence[float], up_z: float) -> bool:
        """One monitor sample: game time since PlayOn, torso world position (x, y, z), up-vector z.
        Returns True once the trial is over (later samples are ignored)."""
        ...

    def perceive(self, game_time_s: float, foot_forces: Mapping[str, ForceResistance]) -> None:
        """One agent perception in PlayOn: its game time and its FRP readings (foot frame, N)."""
        ...

    def wants_perceptions(self) -> bool:
        """True while the perceptions up to the last judged frame have not all been seen."""
        ...

    def result(self) -> TrialResult:
        """The judged result of the trial so far."""
        ...


#: Builds the judge of one trial from the trial and the start the walk is measured from
#: (world x, y in m, heading in deg, 0 = world +x).
JudgeFactory = Callable[[TrialSpec, tuple[float, float], float], Judge]


def paper_judge(trial: TrialSpec, start_xy: tuple[float, float], start_heading_deg: float) -> PaperTrialJudge:
    """The paper's judge: fitness ``x - 0.5·|y|`` in the trial frame, fall, time and wall margin."""
    return PaperTrialJudge(start_xy=start_xy, start_heading_deg=start_heading_deg, duration_s=trial.duration_s,
                           wall_margin_m=trial.wall_margin_m)


@dataclass(slots=True)
class RunChallengeJudge:
    """The league's run challenge (magmaChallenge): speed along world +x plus the share of
    perceptions with both feet off the ground (:func:`trainer.trials.fitness.run_challenge_score`).

    The track ends at a fall, at ``duration_s`` or at ``finish_x_m``. ``distance_m`` /
    ``deviation_m`` of the result are world x / y of the last sample from the start.
    """

    #: the score counts the perceptions with both feet off the ground
    reads_foot_forces: ClassVar[bool] = True

    start_xy: tuple[float, float]
    duration_s: float
    finish_x_m: float | None = None
    track: list[TrackSample] = field(default_factory=list)
    fell: bool = False
    done: bool = False
    #: FRP force norms (lf, rf) of every perception, keyed by its game time (rounded to 1 ms)
    feet_by_time: dict[float, tuple[float | None, float | None]] = field(default_factory=dict)

    #: the trial's nominal start x (its start line is 0.5 m beyond), m; the walk's own start is ``start_xy``
    start_line_x_m: float | None = None

    @classmethod
    def for_trial(cls, trial: TrialSpec, start_xy: tuple[float, float], start_heading_deg: float
                  ) -> RunChallengeJudge:
        del start_heading_deg  # the run is scored along world +x
        return cls(start_xy=start_xy, duration_s=trial.duration_s, finish_x_m=trial.finish_x_m,
                   start_line_x_m=trial.start_xy_m[0])

    def update(self, t_s: float, pos_m: Sequence[float], up_z: float) -> bool:
        if self.done:
            return True
        self.track.append(TrackSample(t_s, float(pos_m[0]), float(pos_m[1]), float(pos_m[2]), float(up_z)))
        if is_fallen(up_z, pos_m[2]):
            self.fell = True
            self.done = True
        elif t_s >= self.duration_s or (self.finish_x_m is not None and pos_m[0] >= self.finish_x_m):
            self.done = True
        return self.done

    def perceive(self, game_time_s: float, foot_forces: Mapping[str, ForceResistance]) -> None:
        lf, rf = (math.hypot(*foot_forces[k].force_n) if k in foot_forces else None for k in ("lf", "rf"))
        self.feet_by_time[round(game_time_s, 3)] = (lf, rf)

    def _end_s(self) -> float:
        return self.track[-1].t_s if self.track else 0.0

    def wants_perceptions(self) -> bool:
        end_s = self._end_s()
        return max(self.feet_by_time, default=end_s) < end_s - 1e-6

    def result(self) -> TrialResult:
        end_s = self._end_s()
        feet = [f for gt, f in sorted(self.feet_by_time.items()) if 0.0 < gt <= end_s + 1e-6]
        lines: dict[str, float] = {"run_s": self.duration_s}  # the trial's own numbers, one home: TrialSpec
        if self.finish_x_m is not None:
            lines["finish_x_m"] = self.finish_x_m
        if self.start_line_x_m is not None:
            lines["start_x_m"] = self.start_line_x_m
        score = run_challenge_score(self.track, feet_off_ground_fraction(feet), **lines)
        last = self.track[-1] if self.track else TrackSample(0.0, *self.start_xy, 0.0, 1.0)
        distance = last.x_m - self.start_xy[0]
        fell = self.fell
        return TrialResult(
            fitness=float(score.score), distance_m=distance, deviation_m=last.y_m - self.start_xy[1], fell=fell,
            fall_time_s=last.t_s if fell else None, sim_time_s=last.t_s, wall_time_s=0.0, extrapolated=False,
            mean_speed_m_s=distance / last.t_s if last.t_s > 0 else 0.0, end_reason="fell" if fell else "time",
        )


#: Judge factories by the name a ``TrialSpec`` gives in its ``judge`` field.
JUDGES: dict[str, JudgeFactory] = {"paper": paper_judge, "run": RunChallengeJudge.for_trial}


def make_judge(trial: TrialSpec, start_xy: tuple[float, float], start_heading_deg: float) -> Judge:
    """The judge ``trial.judge`` names, for a walk measured from ``start_xy`` / ``start_heading_deg``;
    ``ValueError`` naming the choices for an unknown name."""
    try:
        factory = JUDGES[trial.judge]
    except KeyError:
        raise ValueError(f"trial {trial.name!r} names an unknown judge {trial.judge!r}; "
                         f"choose one of {sorted(JUDGES)}") from None
    return factory(trial, start_xy, start_heading_deg)

