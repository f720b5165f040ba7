"""The agent's belief state, updated from each :class:`~agent.protocol.perceptors.Perception`.

Units/frames: angles deg, joint rates deg/s (finite differences of successive ``HJ`` over the
server cycles between them, :func:`agent.protocol.timing.cycles_between`), gyro deg/s and
accelerations m/s^2 in the torso frame (x right, y forward, z up), foot forces in the foot
frame (N), vision in the head frame.
"""

from __future__ import annotations

from agent.protocol.perceptors import ForceResistance, Heard, Perception
from agent.protocol.see_perceptor import Vision, build_vision_text
from agent.protocol.timing import CYCLE_S, cycles_between

__all__ = ["WorldModel"]


class WorldModel:
    """Cheap per-cycle state: a handful of attribute copies and one dict comprehension per update.

    ``unum``/``team_side`` are remembered from the one ``GS`` that carries them (after init).
    ``joint_rates_deg_s`` is 0 for every joint on the first frame, after :meth:`reset_history`,
    and when the sim time did not advance. ``server_cycle`` counts the server's cycles since the
    first perception (0 then), from the steps of its clock (:func:`cycles_between`: the real
    server's 32-bit clock prints uneven steps after about 100 s); clocks built on it (the walk's)
    stay whole cycles apart. ``vision`` keeps the last ``See`` (with
    ``vision_time_s``); ``heard`` holds this cycle's messages only.
    """

    __slots__ = (
        "robot_type", "sim_time_s", "cycle", "joint_angles_deg", "joint_rates_deg_s", "gyro_deg_s",
        "accel_m_s2", "foot_forces", "play_mode", "game_time_s", "score_left", "score_right", "unum",
        "team_side", "_vision", "_vision_text", "vision_time_s", "heard", "last", "_have_previous",
        "server_cycle", "_clock_time_s",
    )

    def __init__(self, robot_type: int = 0) -> None:
        self.robot_type = robot_type
        self.sim_time_s: float | None = None
        self.cycle = 0
        self.joint_angles_deg: dict[str, float] = {}
        self.joint_rates_deg_s: dict[str, float] = {}
        self.gyro_deg_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self.accel_m_s2: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self.foot_forces: dict[str, ForceResistance] = {}
        self.play_mode: str | None = None
        self.game_time_s: float | None = None
        self.score_left: int | None = None
        self.score_right: int | None = None
        self.unum: int | None = None
        self.team_side: str | None = None
        self._vision: Vision | None = None
        self._vision_text: str | None = None
        self.vision_time_s: float | None = None
        self.heard: list[Heard] = []
        self.last: Perception | None = None
        #: a frame came since the start or the last reset_history (its angles give the next rates)
        self._have_previous = False
        self.server_cycle = 0
        self._clock_time_s: float | None = None

    @property
    def vision(self) -> Vision | None:
        """The last ``See`` (head frame); a lazily parsed one is built on first read."""
        if self._vision_text is not None:
            self._vision = build_vision_text(self._vision_text)
            self._vision_text = None
        return self._vision

    @vision.setter
    def vision(self, value: Vision | None) -> None:
        self._vision, self._vision_text = value, None

    def reset_history(self) -> None:
        """Forget the previous frame: the next update reports zero joint rates (use after a beam/move)."""
        self._have_previous = False

    def update(self, perception: Perception) -> None:
        """Take in one perception (call once per received frame, in order)."""
        t = perception.sim_time_s
        angles = perception.joint_angles_deg
        cycles = 0  # server cycles since the previous frame (0: the clock did not advance, or none yet)
        if t is not None:
            clock_t = self._clock_time_s
            if clock_t is not None and t > clock_t:
                cycles = cycles_between(clock_t, t)
                self.server_cycle += cycles
            self._clock_time_s = t
        if cycles and self._have_previous:
            inv_dt = 1.0 / (cycles * CYCLE_S)
            old = self.joint_angles_deg
            self.joint_rates_deg_s = {n: (a - old.get(n, a)) * inv_dt for n, a in angles.items()}
        else:
            self.joint_rates_deg_s = dict.fromkeys(angles, 0.0)
        if angles:
            self.joint_angles_deg = angles
        if t is not None:
            self.sim_time_s = t
            self._have_previous = True
        gs = perception.game_state
        if gs is not None:
            if gs.play_mode is not None:
                self.play_mode = gs.play_mode
            if gs.game_time_s is not None:
                self.game_time_s = gs.game_time_s
            if gs.score_left is not None:
                self.score_left = gs.score_left
            if gs.score_right is not None:
                self.score_right = gs.score_right
            if gs.unum is not None:
                self.unum = gs.unum
            if gs.team is not None:
                self.team_side = gs.team
        if perception.gyro is not None:
            self.gyro_deg_s = perception.gyro.rate_deg_s
        if perception.accel is not None:
            self.accel_m_s2 = perception.accel.accel_m_s2
        self.foot_forces = perception.foot_forces
        if perception.vision is not None:
            self._vision, self._vision_text = perception.vision, None
            self.vision_time_s = t
        elif perception.vision_text is not None:
            self._vision_text = perception.vision_text  # built on first read of .vision
            self.vision_time_s = t
        self.heard = perception.heard
        self.last = perception
        self.cycle += 1
