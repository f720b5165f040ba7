"""TFS walk behaviour: stand before PlayOn, ramp in, walk the gait, stand again, freeze on a fall.

State machine (one transition check per ``act``)::

    STAND   play mode != PlayOn: PD-hold the stand pose (posture joints + sagittal crouch)
      | PlayOn begins: phase := 0, gait := the one given by set_gait, fall detector reset,
      v                world.reset_history() once
    WALK    ramp amplitudes and offsets from the stand pose in over ramp_s (smoothstep), then the gait
      | fall detected (agent.fall_detection)          | play mode leaves PlayOn
      v                                               v
    FALLEN  freeze: every joint commanded to 0 rad/s  STAND
      | play mode leaves PlayOn -> STAND (``fallen`` stays True until the next PlayOn)

Freezing rather than standing after a fall: a fallen NAO cannot stand up with a PD pose, and
driving the legs on the ground only throws it around (moving the trainer's measured position);
zero speeds keep the body still and deterministic until the trainer resets the trial.

Timing: the perception stamped ``T`` is answered by a command that acts over ``[T + dt, T + 2dt]``
(docs/server-facts.md §7.2), so targets are evaluated at ``T + lead_cycles * dt`` (default 2)
and the PD predicts the angle one cycle ahead from the command in flight (agent/control/pd.py).
The gait time counts the server's cycles since the first PlayOn perception (the world model's
``server_cycle``, from the steps of the server clock), so a missed perception does not shift the
phase and the real server's uneven 32-bit clock does not shake it (:func:`walk_clock_s`).
The same sequence of world states gives the same actions (no randomness).
"""

from __future__ import annotations

import logging
from typing import Any

from agent.behaviours.base import Action
from agent.control.pd import PdController
from agent.fall_detection import FallDetector
from agent.gait.gait_file import Gait
from agent.gait.tfs import gait_targets_and_rates_deg, wrap_phase
from agent.robot_types import joints_for_type

_log = logging.getLogger(__name__)

PLAY_ON = "PlayOn"
#: The joints the TFS drives (hip, knee and ankle pitch of both legs); the gait's posture holds the rest.
SAGITTAL_JOINTS = ("llj3", "llj4", "llj5", "rlj3", "rlj4", "rlj5")


def posture_targets_deg(gait: Gait, joint_names: tuple[str, ...]) -> dict[str, float]:
    """Targets (deg) of the joints in ``joint_names`` the gait does not drive: its posture, else 0."""
    posture = gait.posture_deg
    return {n: float(posture.get(n, 0.0)) for n in joint_names if n not in SAGITTAL_JOINTS}


def stand_targets_deg(gait: Gait, joint_names: tuple[str, ...]) -> dict[str, float]:
    """The stand pose (deg): the posture plus the gait's stand crouch, soles parallel to the torso."""
    return add_stand_crouch_deg(gait, posture_targets_deg(gait, joint_names))


def add_stand_crouch_deg(gait: Gait, targets_deg: dict[str, float]) -> dict[str, float]:
    """``targets_deg`` (filled in place and returned) with the gait's stand crouch on the sagittal joints."""
    h, k = gait.stand_hip_knee_deg
    a = -(h + k)
    targets_deg.update({"llj3": h, "llj4": k, "llj5": a, "rlj3": h, "rlj4": k, "rlj5": a})
    return targets_deg


def smoothstep(u: float) -> tuple[float, float]:
    """(s, ds/du) of the cubic smoothstep on [0, 1] (0 below, 1 above)."""
    if u <= 0.0:
        return 0.0, 0.0
    if u >= 1.0:
        return 1.0, 0.0
    return u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u)


def pd_for_gait(gait: Gait, robot_type: int) -> PdController:
    """The PD controller a gait file asks for (gains per group, target margin, the delay it predicts)."""
    return PdController(
        robot_type=robot_type,
        default_gains=(gait.pd.default.kp_per_s, gait.pd.default.kd),
        gains={g: (v.kp_per_s, v.kd) for g, v in gait.pd.groups.items()},
        margin_deg=gait.pd.target_margin_deg,
        cycle_s=gait.cycle_s,
        delay_s=gait.pd.predict_cycles * gait.cycle_s,
    )


class WalkBehaviour:
    """TFS walk as an agent behaviour (``act(world) -> Action``). See the module docstring."""

    #: it never reads See: the agent loop may parse vision lazily
    uses_vision = False

    def __init__(self, gait: Gait, robot_type: int = 0) -> None:
        self.robot_type = robot_type
        self._joint_names = tuple(j.perceptor for j in joints_for_type(robot_type))
        self._gait = gait
        self._pending = gait
        self._pd = pd_for_gait(gait, robot_type)
        self._fall = FallDetector()
        self._in_play = False
        self._t0_cycle = 0
        self._in_flight: dict[str, float] = {}
        self.walking = False
        self.fallen = False
        self.phase_rad = 0.0
        self.ramp = 0.0
        #: (gait time of the last retune, s; phase then, rad): None while the walk keeps its first gait
        self._retuned: tuple[float, float] | None = None
        #: heading change since PlayOn integrated from GYR z, deg (counter-clockwise +)
        self.heading_deg = 0.0
        #: time integral of heading_deg since PlayOn, deg*s
        self.heading_integral_deg_s = 0.0
        self._last_gyro_cycle: int | None = None
        self._last_targets_deg: dict[str, float] = {}
        #: (PD, targets) of the last act, clamped into last_targets_deg when that is read
        self._last_unclamped: tuple[PdController, dict[str, float]] | None = None
        self.last_target_rates_deg_s: dict[str, float] = {}
        self._stand_cache: tuple[Gait, dict[str, float]] | None = None
        self._posture_cache: tuple[Gait, dict[str, float]] | None = None
        #: the play mode last reported at INFO while standing (the log names each change once)
        self._reported_mode: str | None = None

    # ------------------------------------------------------------------ public API

    @property
    def last_targets_deg(self) -> dict[str, float]:
        """The joint targets (deg) the last :meth:`act` aimed at, clamped as the PD clamps them."""
        if self._last_unclamped is not None:
            pd, targets = self._last_unclamped
            self._last_targets_deg = pd.clamp_targets(targets)
            self._last_unclamped = None
        return self._last_targets_deg

    @last_targets_deg.setter
    def last_targets_deg(self, targets_deg: dict[str, float]) -> None:
        self._last_targets_deg, self._last_unclamped = targets_deg, None

    @property
    def gait(self) -> Gait:
        """The gait of the current (or last) walk."""
        return self._gait

    def set_gait(self, gait: Gait) -> None:
        """Use ``gait`` from the next PlayOn on (the stand pose follows it at once when not walking)."""
        self._pending = gait
        if not self._in_play:
            self._pd = pd_for_gait(gait, self.robot_type)

    def retune(self, gait: Gait, world: Any) -> None:
        """While walking, walk ``gait`` from the perception ``world`` (the world model) last took in
        on, keeping the gait phase (the shape changes, not the step timing) and the PD settings;
        otherwise :meth:`set_gait`. For a trainer that changes the genes during a walk (the
        Gymnasium env)."""
        if not self.walking or gait == self._gait:
            if not self.walking:
                self.set_gait(gait)
            return
        t = walk_clock_s(self._gait, self._elapsed_cycles(world))
        self._retuned = (t, self._phase(self._gait, t))
        self._gait = self._pending = gait

    def stand_pose_deg(self, gait: Gait | None = None) -> dict[str, float]:
        """Joint targets (deg, perceptor names) of the stand this behaviour holds outside PlayOn."""
        return self._stand_targets(gait or self._pending)[0]

    def act(self, world: Any) -> Action:
        play_on = world.play_mode == PLAY_ON
        started = False
        if play_on and not self._in_play:
            self._start(world)
            started = True
        elif not play_on and self._in_play:
            self._in_play = False
            self.walking = False
            self._pd = pd_for_gait(self._pending, self.robot_type)
        if not play_on and world.play_mode != self._reported_mode:
            self._reported_mode = world.play_mode
            _log.info("waiting for PlayOn (play mode %s): standing", world.play_mode)

        angles = world.joint_angles_deg
        # at the start the rates still compare with the frame before (perhaps another pose)
        rates = dict.fromkeys(angles, 0.0) if started else world.joint_rates_deg_s
        if self._in_play and not self.fallen:
            if self._fall.update(world.accel_m_s2, world.gyro_deg_s):
                self.fallen = True
                self.walking = False
                _log.info("fell %.2f s after PlayOn: holding still until the next PlayOn",
                          self._elapsed_cycles(world) * self._gait.cycle_s)
        if self._in_play and self.fallen:
            self.last_targets_deg = {n: float(a) for n, a in angles.items()}
            self.last_target_rates_deg_s = {n: 0.0 for n in angles}
            speeds = {n: 0.0 for n in self._joint_names if n in angles}
            self._in_flight = dict(speeds)
            return Action(joint_speeds_rad_s=speeds)

        if self._in_play:
            self._integrate_heading(world)
            targets, trates = self._walk_targets(self._elapsed_cycles(world))
        else:
            targets, trates = self._stand_targets(self._pending)
        speeds = self._pd.speeds(targets, trates, angles, rates, self._in_flight)
        self._last_unclamped = (self._pd, targets)
        self.last_target_rates_deg_s = trates
        self._in_flight = dict(speeds)
        return Action(joint_speeds_rad_s=speeds)

    # ------------------------------------------------------------------ internals

    def _start(self, world: Any) -> None:
        _log.info("PlayOn: walking (gait %s)", self._pending.name)
        self._reported_mode = PLAY_ON
        self._in_play = True
        self._gait = self._pending
        self._pd = pd_for_gait(self._gait, self.robot_type)
        self._t0_cycle = int(world.server_cycle)
        self._fall.reset()
        self.fallen = False
        self.walking = True
        self.phase_rad = 0.0
        self.ramp = 0.0
        self._retuned = None
        self.heading_deg = 0.0
        self.heading_integral_deg_s = 0.0
        self._last_gyro_cycle = None
        # forget the previous trial entirely: a trainer may have replaced the robot's state
        # (move, or the stub's state restore), so neither the last rates nor the command
        # believed in flight describe the robot any more
        self._in_flight = {}
        world.reset_history()

    def _integrate_heading(self, world: Any) -> None:
        """Add GYR z (deg/s, torso frame: z up while walking) times the time since the last perception
        (whole server cycles)."""
        cycle = int(world.server_cycle)
        if self._last_gyro_cycle is not None and cycle > self._last_gyro_cycle:
            dt = (cycle - self._last_gyro_cycle) * self._gait.cycle_s
            self.heading_deg += float(world.gyro_deg_s[2]) * dt
            self.heading_integral_deg_s += self.heading_deg * dt
        self._last_gyro_cycle = cycle

    def _phase(self, gait: Gait, t_s: float) -> float:
        """Gait phase (rad, unwrapped) at gait time ``t_s``: omega·t, continued from the last retune."""
        if self._retuned is None:
            return gait.omega_rad_s * t_s
        t_switch, phase_switch = self._retuned
        return phase_switch + gait.omega_rad_s * (t_s - t_switch)

    def _posture(self, gait: Gait) -> dict[str, float]:
        """Targets of the joints the gait does not drive (a fresh dict)."""
        if self._posture_cache is None or self._posture_cache[0] is not gait:
            self._posture_cache = (gait, posture_targets_deg(gait, self._joint_names))
        return dict(self._posture_cache[1])

    def _stand_targets(self, gait: Gait) -> tuple[dict[str, float], dict[str, float]]:
        targets = add_stand_crouch_deg(gait, self._posture(gait))
        return targets, dict.fromkeys(targets, 0.0)

    def _elapsed_cycles(self, world: Any) -> int:
        """Server cycles since the walk's first PlayOn perception (the world model's ``server_cycle``)."""
        return int(world.server_cycle) - self._t0_cycle

    def _walk_targets(self, elapsed_cycles: int) -> tuple[dict[str, float], dict[str, float]]:
        gait = self._gait
        t = walk_clock_s(gait, elapsed_cycles)
        phase = self._phase(gait, t)
        self.phase_rad = wrap_phase(phase)
        if self._stand_cache is None or self._stand_cache[0] is not gait:
            self._stand_cache = (gait, self._stand_targets(gait)[0])
        s_t = self._stand_cache[1]  # read only
        targets, rates, self.ramp = walk_targets(gait, t, phase, s_t, self._posture(gait),
                                                 heading_correction(gait, self.heading_deg,
                                                                    self.heading_integral_deg_s))
        return targets, rates


def walk_clock_s(gait: Gait, elapsed_cycles: int) -> float:
    """Gait time (s) of the targets answering a perception ``elapsed_cycles`` server cycles after
    the walk began (:attr:`agent.world_model.WorldModel.server_cycle`), plus the ``pd.lead_cycles``
    lead.

    Counted in cycles, not as a difference of the server's printed clock: that clock is a 32-bit
    float, and from about 100 s of server time on its printed steps are uneven (a trial started
    at 80.00 s reads 101.39 s where 101.40 s is due); rounding ``(t - t0) / 0.02`` then lands on
    halves and the gait clock stalls and skips a cycle in turn, which shakes the robot until it
    falls (rcssserver3d 0.7.3: 20-40 s into the first trial on a new server). The difference of
    the printed times would also leave float residues that depend on when the trial started.
    """
    return (int(elapsed_cycles) + gait.pd.lead_cycles) * gait.cycle_s


def heading_correction(gait: Gait, heading_deg: float, heading_integral_deg_s: float = 0.0) -> float:
    """Stride asymmetry u for a heading change ``heading_deg`` since the start and its time integral
    (0 when the extra is off; see ``Extras.heading_gain_per_deg``)."""
    ex = gait.extras
    lim = ex.heading_max_fraction
    u = ex.heading_gain_per_deg * heading_deg + ex.heading_integral_gain_per_deg_s * heading_integral_deg_s
    return max(-lim, min(lim, u))


def walk_targets(gait: Gait, t_s: float, phase_rad: float, stand_deg: dict[str, float],
                 posture_deg: dict[str, float], stride_asymmetry: float = 0.0,
                 ) -> tuple[dict[str, float], dict[str, float], float]:
    """Joint targets (deg) and target rates (deg/s) of the walk, ``t_s`` into it (pure).

    The TFS targets at ``phase_rad`` blended in from the stand pose ``stand_deg`` by the start
    ramp (smoothstep over ``gait.ramp_s``), the other joints at ``posture_deg`` (a fresh dict
    this function fills), plus the optional extras. ``stride_asymmetry`` u scales the left hip
    pitch's swing about ``ch`` by 1 + u and the right one's by 1 - u (ankles follow, soles stay
    parallel; see ``Extras.heading_gain_per_deg``). Returns (targets, rates, ramp in [0, 1]).
    """
    if gait.ramp_s > 0.0:
        r, dr_du = smoothstep(t_s / gait.ramp_s)
        dr = dr_du / gait.ramp_s
    else:
        r, dr = 1.0, 0.0
    g_t, g_r = gait_targets_and_rates_deg(gait.params, phase_rad, gait.omega_rad_s)
    if stride_asymmetry != 0.0:
        ch = gait.params.ch_deg
        # the left leg with u, the right one with -u (unrolled: this runs every cycle)
        u = stride_asymmetry
        dh, dhr = u * (g_t["llj3"] - ch), u * g_r["llj3"]
        g_t["llj3"] += dh
        g_r["llj3"] += dhr
        g_t["llj5"] -= dh
        g_r["llj5"] -= dhr
        u = -stride_asymmetry
        dh, dhr = u * (g_t["rlj3"] - ch), u * g_r["rlj3"]
        g_t["rlj3"] += dh
        g_r["rlj3"] += dhr
        g_t["rlj5"] -= dh
        g_r["rlj5"] -= dhr
    s_t = stand_deg
    targets = posture_deg
    rates = dict.fromkeys(targets, 0.0)
    for n in SAGITTAL_JOINTS:
        s = s_t[n]
        targets[n] = s + r * (g_t[n] - s)
        rates[n] = r * g_r[n] + dr * (g_t[n] - s)
    ex = gait.extras
    if ex.torso_lean_deg != 0.0:
        for n in ("llj3", "rlj3"):
            targets[n] += r * ex.torso_lean_deg
            rates[n] += dr * ex.torso_lean_deg
    if ex.arm_swing_gain != 0.0:
        sh = s_t["llj3"]
        off = sh + r * (gait.params.ch_deg - sh)
        doff = dr * (gait.params.ch_deg - sh)
        lean = r * ex.torso_lean_deg
        dlean = dr * ex.torso_lean_deg
        for arm, leg in (("laj1", "llj3"), ("raj1", "rlj3")):
            if arm in targets:
                targets[arm] -= ex.arm_swing_gain * (targets[leg] - lean - off)
                rates[arm] -= ex.arm_swing_gain * (rates[leg] - dlean - doff)
    return targets, rates, r
