"""Trial scoring rules (pure): the paper's fitness, the fall rule, early stops, the run challenge.

Frames: positions are world/field coordinates (x towards the right goal, y to the top
touch line, metres). A **trial frame** has its origin at the trial's start position and its
+x axis along the start heading (heading 0 = world +x, counter-clockwise degrees), so
``distance`` = progress along the start heading and ``deviation`` = sideways offset (left +).

The paper's fitness (eq. 5) is written ``x - 0.5y`` with the robot starting at x = y = 0.
Read literally a drift to -y would *raise* the fitness; the text says "the amount of
deviation from straight walking is subtracted ... as a punishment", so tfswalk uses the
magnitude: ``fitness = x - 0.5 * |y|`` in the trial frame.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import ClassVar

from agent.field import (
    FIELD_HALF_LENGTH_M,
    GOAL_OUTER_HALF_WIDTH_M,
    GOAL_OUTER_X_M,
    WALL_INNER_X_M,
    WALL_INNER_Y_M,
)

__all__ = [
    "DEVIATION_WEIGHT",
    "FALL_TORSO_Z_MIN_M",
    "FALL_UP_Z_MIN",
    "PAPER_TRIAL_DURATION_S",
    "STANDARD_ARENA",
    "WALL_MARGIN_M",
    "Arena",
    "PaperTrialJudge",
    "RunChallengeResult",
    "TrackSample",
    "TrialResult",
    "clearance_m",
    "extrapolated_fitness",
    "feet_off_ground_fraction",
    "is_fallen",
    "paper_fitness",
    "run_challenge_score",
    "to_trial_frame",
]

#: The paper's walking time per trial, s.
PAPER_TRIAL_DURATION_S = 77.0
#: Weight of the sideways deviation in the paper's fitness.
DEVIATION_WEIGHT = 0.5
#: Fall rule of the league's benchmark (magmaChallenge ``BenchmarkRefereeBase``):
#: torso up-vector z below this ...
FALL_UP_Z_MIN = 0.6
#: ... or torso height below this, m.
FALL_TORSO_Z_MIN_M = 0.25
#: Default distance from a wall/obstacle at which a trial is stopped early, m.
WALL_MARGIN_M = 1.5


def to_trial_frame(pos_xy: Sequence[float], start_xy: Sequence[float], start_heading_deg: float) -> tuple[float, float]:
    """World position -> (distance along the start heading, sideways deviation, left +), m."""
    dx = float(pos_xy[0]) - float(start_xy[0])
    dy = float(pos_xy[1]) - float(start_xy[1])
    h = math.radians(start_heading_deg)
    c, s = math.cos(h), math.sin(h)
    return (c * dx + s * dy, -s * dx + c * dy)


def paper_fitness(distance_m: float, deviation_m: float, deviation_weight: float = DEVIATION_WEIGHT) -> float:
    """The paper's fitness ``x - 0.5·|y|`` (trial frame; see the module docstring for the |y|)."""
    return float(distance_m) - deviation_weight * abs(float(deviation_m))


def extrapolated_fitness(distance_m: float, deviation_m: float, walked_s: float,
                         duration_s: float = PAPER_TRIAL_DURATION_S,
                         deviation_weight: float = DEVIATION_WEIGHT) -> float:
    """Score of a trial stopped early at a wall: progress *rates* over the time walked, times the
    full duration: ``x_rate·T - 0.5·|y_rate·T|``. Honest only for a gait that did not fall
    (a fall before the stop is scored by :func:`paper_fitness` at the fall)."""
    if walked_s <= 0:
        return paper_fitness(distance_m, deviation_m, deviation_weight)
    scale = duration_s / walked_s
    return paper_fitness(distance_m * scale, deviation_m * scale, deviation_weight)


def is_fallen(up_z: float, torso_z_m: float, up_z_min: float = FALL_UP_Z_MIN,
              torso_z_min_m: float = FALL_TORSO_Z_MIN_M) -> bool:
    """The league's fall rule: torso up-vector z < 0.6 or torso height < 0.25 m.

    A non-finite input counts as fallen (a robot flung out of the world is not walking)."""
    if not (math.isfinite(up_z) and math.isfinite(torso_z_m)):
        return True
    return up_z < up_z_min or torso_z_m < torso_z_min_m


@dataclass(frozen=True, slots=True)
class Arena:
    """Where a walking robot is stopped: inside the rectangle, outside every obstacle rectangle.

    Rectangles are ``(x_min, x_max, y_min, y_max)`` in world metres. The default is the
    standard 0.7.3 scene (:mod:`agent.field`): the inner faces of the 1 m border walls (boxes
    centred at x = ±24.99, y = ±25) and the two goals' collision boxes (x from ±15.0 to ±15.6,
    |y| <= 1.09: the posts' outer faces; back wall, posts and top plate).
    """

    x_min: float = -WALL_INNER_X_M
    x_max: float = WALL_INNER_X_M
    y_min: float = -WALL_INNER_Y_M
    y_max: float = WALL_INNER_Y_M
    obstacles: tuple[tuple[float, float, float, float], ...] = (
        (FIELD_HALF_LENGTH_M, GOAL_OUTER_X_M, -GOAL_OUTER_HALF_WIDTH_M, GOAL_OUTER_HALF_WIDTH_M),
        (-GOAL_OUTER_X_M, -FIELD_HALF_LENGTH_M, -GOAL_OUTER_HALF_WIDTH_M, GOAL_OUTER_HALF_WIDTH_M),
    )


STANDARD_ARENA = Arena()


def clearance_m(pos_xy: Sequence[float], arena: Arena = STANDARD_ARENA) -> float:
    """Distance from the point to the nearest wall or obstacle (<= 0 when outside/inside one), m."""
    x, y = float(pos_xy[0]), float(pos_xy[1])
    best = min(x - arena.x_min, arena.x_max - x, y - arena.y_min, arena.y_max - y)
    for x0, x1, y0, y1 in arena.obstacles:
        dx = max(x0 - x, 0.0, x - x1)
        dy = max(y0 - y, 0.0, y - y1)
        if dx == 0.0 and dy == 0.0:
            d = -min(x - x0, x1 - x, y - y0, y1 - y)
        else:
            d = math.hypot(dx, dy)
        best = min(best, d)
    return best


@dataclass(frozen=True, slots=True)
class TrialResult:
    """Outcome of one walking trial (paper rules unless ``extrapolated``).

    ``distance_m``/``deviation_m``: x / y of the end position in the trial frame.
    ``sim_time_s``: simulated time walked (until the end, the fall or the early stop).
    ``fall_time_s``: time of the fall since the trial start, None if it did not fall.
    ``wall_time_s``: wall-clock time the trial took. ``end_reason``: ``time``, ``fell``,
    ``limit`` (stopped near a wall), or what the caller set (``error``, ...).
    """

    fitness: float
    distance_m: float
    deviation_m: float
    fell: bool
    fall_time_s: float | None
    sim_time_s: float
    wall_time_s: float = 0.0
    extrapolated: bool = False
    mean_speed_m_s: float = 0.0
    end_reason: str = "time"

    def as_dict(self) -> dict[str, object]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, object]) -> TrialResult:
        known = {f for f in cls.__dataclass_fields__}
        return cls(**{k: v for k, v in data.items() if k in known})  # type: ignore[arg-type]


def _speed(distance_m: float, walked_s: float) -> float:
    return distance_m / walked_s if walked_s > 0 else 0.0


@dataclass(slots=True)
class PaperTrialJudge:
    """Per-frame referee of one paper trial (pure state machine; feed it monitor samples).

    Call :meth:`update` with the time since the walk started and the torso state; it
    returns True once the trial is over: the duration reached (``time``), a fall (``fell``,
    scored at the fall), or the torso within ``wall_margin_m`` of a wall/obstacle
    (``limit``, scored by :func:`extrapolated_fitness`). Then read :meth:`result`.
    """

    #: the paper's fitness does not score the feet (``trainer.trials.judges.Judge``)
    reads_foot_forces: ClassVar[bool] = False

    start_xy: tuple[float, float]
    start_heading_deg: float
    duration_s: float = PAPER_TRIAL_DURATION_S
    arena: Arena | None = STANDARD_ARENA
    wall_margin_m: float = WALL_MARGIN_M
    deviation_weight: float = DEVIATION_WEIGHT
    up_z_min: float = FALL_UP_Z_MIN
    torso_z_min_m: float = FALL_TORSO_Z_MIN_M
    done: bool = False
    end_reason: str | None = None
    last_t_s: float = 0.0
    last_xy: tuple[float, float] = field(default=(0.0, 0.0))
    fall_time_s: float | None = None
    samples: int = 0

    def __post_init__(self) -> None:
        self.last_xy = (float(self.start_xy[0]), float(self.start_xy[1]))

    def update(self, t_s: float, pos_m: Sequence[float], up_z: float) -> bool:
        """One sample: ``t_s`` since the start, torso world position (x, y, z), up-vector z."""
        if self.done:
            return True
        self.samples += 1
        x, y, z = float(pos_m[0]), float(pos_m[1]), float(pos_m[2])
        if math.isfinite(x) and math.isfinite(y):
            self.last_xy = (x, y)
        self.last_t_s = float(t_s)
        if is_fallen(up_z, z, self.up_z_min, self.torso_z_min_m):
            self.fall_time_s = self.last_t_s
            self._end("fell")
        elif self.last_t_s >= self.duration_s:
            self._end("time")
        elif self.arena is not None and clearance_m(self.last_xy, self.arena) < self.wall_margin_m:
            self._end("limit")
        return self.done

    def perceive(self, game_time_s: float, foot_forces: Mapping[str, object]) -> None:
        """The paper's fitness does not score the feet (part of the ``trainer.trials.judges.Judge`` protocol)."""

    def wants_perceptions(self) -> bool:
        """Never: the monitor samples alone decide (part of the ``trainer.trials.judges.Judge`` protocol)."""
        return False

    def _end(self, reason: str) -> None:
        self.done = True
        self.end_reason = reason

    def result(self, wall_time_s: float = 0.0, end_reason: str | None = None) -> TrialResult:
        """Score of the trial so far (``end_reason`` overrides, e.g. ``error`` for an aborted one)."""
        reason = end_reason or self.end_reason or "incomplete"
        distance, deviation = to_trial_frame(self.last_xy, self.start_xy, self.start_heading_deg)
        walked = min(self.last_t_s, self.duration_s) if reason == "time" else self.last_t_s
        extrapolated = reason == "limit" and walked < self.duration_s
        if extrapolated:
            fitness = extrapolated_fitness(distance, deviation, walked, self.duration_s, self.deviation_weight)
        else:
            fitness = paper_fitness(distance, deviation, self.deviation_weight)
        return TrialResult(
            fitness=fitness, distance_m=distance, deviation_m=deviation, fell=reason == "fell",
            fall_time_s=self.fall_time_s, sim_time_s=walked, wall_time_s=wall_time_s,
            extrapolated=extrapolated, mean_speed_m_s=_speed(distance, walked), end_reason=reason,
        )


# ------------------------------------------------------------------ run challenge
@dataclass(frozen=True, slots=True)
class TrackSample:
    """One monitor sample of a run: time since the robot was placed (s), torso x, y, z (m), up z."""

    t_s: float
    x_m: float
    y_m: float
    torso_z_m: float
    up_z: float


@dataclass(frozen=True, slots=True)
class RunChallengeResult:
    score: float
    speed_m_s: float
    off_ground_fraction: float
    fell: bool
    started: bool
    run_time_s: float
    end_x_m: float
    reached_finish: bool
    complete: bool

    def as_dict(self) -> dict[str, object]:
        return asdict(self)


def feet_off_ground_fraction(foot_force_norms_n: Iterable[tuple[float | None, float | None]],
                             threshold_n: float = 0.01) -> float:
    """Fraction of cycles with both feet off the ground: both FRP force norms < ``threshold_n``
    (a missing FRP, None, counts as 0 N, as in magmaChallenge)."""
    total = 0
    off = 0
    for left, right in foot_force_norms_n:
        total += 1
        if (left or 0.0) < threshold_n and (right or 0.0) < threshold_n:
            off += 1
    return off / total if total else 0.0


def run_challenge_score(track: Sequence[TrackSample], off_ground_fraction: float, *,
                        start_x_m: float = -13.5, start_line_offset_m: float = 0.5,
                        max_wait_s: float = 4.0, run_s: float = 20.0, finish_x_m: float = 14.5,
                        fall_penalty_m: float = 2.0, up_z_min: float = FALL_UP_Z_MIN,
                        torso_z_min_m: float = FALL_TORSO_Z_MIN_M) -> RunChallengeResult:
    """magmaChallenge run-challenge score from a recorded track (rules of its ``RunBenchmarkReferee``).

    Placed at (``start_x_m``, 0); the clock starts when x passes ``start_x_m + 0.5`` (= -13.0)
    or ``max_wait_s`` after placing; the run ends ``run_s`` later or at x >= ``finish_x_m``
    (run time = the time actually run). A fall (before or after the start) ends it at once,
    costs ``fall_penalty_m`` and keeps the nominal ``run_s`` as run time. End x is clamped to
    the start line; speed = (end x − start line) / run time; score = speed + the fraction of
    cycles with both feet off the ground (computed by the caller over the run, see
    :func:`feet_off_ground_fraction`). ``complete`` is False if the track ended first (then the
    run time is the time recorded).
    """
    start_line = start_x_m + start_line_offset_m
    started = False
    t_start = 0.0
    fell = False
    reached = False
    complete = False
    run_time = run_s
    end_x = start_line
    t_place = track[0].t_s if track else 0.0
    for sample in track:
        end_x = sample.x_m
        if not started and (sample.x_m > start_line or sample.t_s - t_place > max_wait_s):
            started = True
            t_start = sample.t_s
        if started:
            elapsed = sample.t_s - t_start
            if elapsed > run_s or sample.x_m >= finish_x_m:
                reached = sample.x_m >= finish_x_m
                run_time = elapsed
                complete = True
                break
        if is_fallen(sample.up_z, sample.torso_z_m, up_z_min, torso_z_min_m):
            fell = True
            complete = True
            break
    if not complete and track and started:
        run_time = max(track[-1].t_s - t_start, 0.0) or run_s
    scored_x = end_x - fall_penalty_m if fell else end_x
    scored_x = max(scored_x, start_line)
    speed = (scored_x - start_line) / run_time if run_time > 0 else 0.0
    return RunChallengeResult(
        score=speed + off_ground_fraction, speed_m_s=speed, off_ground_fraction=off_ground_fraction,
        fell=fell, started=started, run_time_s=run_time, end_x_m=end_x, reached_finish=reached,
        complete=complete,
    )
