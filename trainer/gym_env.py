"""Gymnasium environment ``tfswalk/NaoWalk-v0``: the NAO on the stub's physics, in-process.

Needs the optional extra ``tfswalk[gym]`` (``gymnasium>=0.29``). Importing this module registers
the id :data:`ENV_ID` with Gymnasium, so ``gymnasium.make("tfswalk/NaoWalk-v0", ...)`` works after
``import trainer.gym_env``. Full description (spaces, reward, termination, determinism): docs/gym.md.

What it simulates: one NAO in :class:`server_stub.physics.world.NaoWorld` (the stub's MuJoCo
physics, no sockets, no server process) with the real server's timing reproduced:

* **one-cycle pipeline delay** — the command chosen after observing the state at cycle ``k`` is
  applied in the physics step of cycle ``k + 2`` (rcssserver3d-protocol.md §7.2); the step in
  between still runs the previous command. Motor commands stay in force until replaced.
* **protocol-equivalent observations** — every cycle the perception text is built by the stub's
  own :mod:`agent.protocol.perception_text` (``%.2f`` numbers) and parsed back with
  :func:`agent.protocol.perceptors.parse_perception`; the agent's :class:`agent.world_model.WorldModel`
  gives the joint rates. So an observation holds exactly the numbers an agent reads on the stub.

Frames/units: world x towards the right goal, y to the top touch line, z up (m); NAO torso frame
x right, y forward, z up. Joint angles deg, joint rates deg/s, motor commands rad/s, gyro deg/s,
accelerometer m/s^2, foot-force centre m and force N (foot frame).

The start and the scoring come from the trial definitions (:data:`trainer.trial_spec.PAPER_TRIAL`,
:mod:`trainer.fitness`): the robot stands at the trial start facing the trial heading, settled for
``trial.settle_s`` by the walk behaviour's stand (as the trainer does before PlayOn); the
reward telescopes the paper's fitness ``x - 0.5·|y|`` (trial frame) per step; the league's fall
rule terminates; the trial duration and the wall margin truncate.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from agent.behaviours.walk import (
    SAGITTAL_JOINTS,
    WalkBehaviour,
    pd_for_gait,
    stand_targets_deg,
    walk_clock_s,
    walk_targets,
)
from agent.field import heading_to_yaw_deg
from agent.gait.gait_file import GaitFile, load_gait, starter_gait_path
from agent.gait.tfs import TfsParams
from agent.protocol.perception_text import format_gs, template_for_type
from agent.protocol.perceptors import Perception, parse_perception
from agent.protocol.timing import CYCLE_S
from agent.robot_types import AGENT_RADIUS_M, joints_for_type
from agent.world_model import WorldModel
from server_stub.physics.model import DEFAULT_TIMESTEP_S
from server_stub.physics.world import NaoWorld
from trainer.fitness import DEVIATION_WEIGHT, STANDARD_ARENA, clearance_m, is_fallen, to_trial_frame
from trainer.ga import TABLE_I_LOWER, TABLE_I_UPPER
from trainer.trial_spec import PAPER_TRIAL, TrialSpec

__all__ = [
    "ACTION_MODES",
    "CYCLE_S",
    "ENV_ID",
    "TFS_HIGH",
    "TFS_LOW",
    "NaoWalkEnv",
    "TfsWalker",
    "observation_layout",
]

#: Gymnasium id registered on import.
ENV_ID = "tfswalk/NaoWalk-v0"
ACTION_MODES = ("joint_velocity", "tfs")
#: The paper's Table I bounds of (ch, ck, A, B, C) in deg and omega in rad per 0.02 s cycle (one table:
#: ``agent.gait.gait_file.PAPER_BOUNDS``).
TFS_LOW = TABLE_I_LOWER
TFS_HIGH = TABLE_I_UPPER
_PLAY_ON = "PlayOn"
_BEFORE_KICK_OFF = "BeforeKickOff"


def _feet(robot_type: int) -> tuple[str, ...]:
    return ("lf", "rf", "lf1", "rf1") if robot_type == 4 else ("lf", "rf")


def observation_layout(robot_type: int = 0) -> dict[str, slice]:
    """Slices of the flat observation vector (see docs/gym.md), in order.

    ``joint_angles_deg`` and ``joint_rates_deg_s`` follow ``joints_for_type(robot_type)`` (the
    server's HJ order); ``gyro_deg_s``/``accel_m_s2`` are (x, y, z) in the torso frame; each foot
    ``<foot>_centre_m``/``<foot>_force_n`` is (x, y, z) in the foot frame, zeros without contact.
    """
    n = len(joints_for_type(robot_type))
    sizes = [("joint_angles_deg", n), ("joint_rates_deg_s", n), ("gyro_deg_s", 3), ("accel_m_s2", 3)]
    for foot in _feet(robot_type):
        sizes += [(f"{foot}_centre_m", 3), (f"{foot}_force_n", 3)]
    out: dict[str, slice] = {}
    start = 0
    for name, size in sizes:
        out[name] = slice(start, start + size)
        start += size
    return out


class TfsWalker:
    """The walk behaviour's WALK state with genes that may change while walking, phase kept.

    Same targets, ramp, extras and PD as :class:`agent.behaviours.walk.WalkBehaviour`: the phase is
    ``phase_base + omega·(t - t_switch)`` with ``phase_base = omega·lead`` at the start, which is
    WalkBehaviour's ``omega·(t - t0 + lead)`` while the genes stay the same. A change of genes
    (:meth:`set_params`) keeps the current phase, so only the shape changes, not the step timing.
    No fall freeze: the environment ends the episode at a fall. The optional gyro heading hold
    (``extras.heading_*``) is not applied: the policy steers.
    """

    def __init__(self, template: GaitFile, robot_type: int = 0) -> None:
        self.robot_type = robot_type
        self._names = tuple(j.perceptor for j in joints_for_type(robot_type))
        self._gait = template
        self._pd = pd_for_gait(template, robot_type)
        self._t0_s = 0.0
        self._t_switch_s = 0.0
        self._phase_base = 0.0
        self._in_flight: dict[str, float] = {}
        self._fresh = True
        self.walking = False

    @property
    def gait(self) -> GaitFile:
        return self._gait

    def _phase(self, t_s: float) -> float:
        return self._phase_base + self._gait.omega_rad_s * (t_s - self._t_switch_s)

    def start(self, gait: GaitFile, sim_time_s: float, world: WorldModel) -> None:
        """PlayOn begins at the perception stamped ``sim_time_s``: ramp in ``gait`` from the stand."""
        self._gait = gait
        self._pd = pd_for_gait(gait, self.robot_type)
        self._t0_s = self._t_switch_s = float(sim_time_s)
        self._phase_base = gait.omega_rad_s * gait.pd.lead_cycles * gait.cycle_s
        self._in_flight = {}
        self._fresh = True
        self.walking = True
        world.reset_history()

    def set_params(self, params: TfsParams, sim_time_s: float) -> None:
        """Walk ``params`` from the perception stamped ``sim_time_s`` on, continuing the phase."""
        if params == self._gait.params:
            return
        phase = self._phase(float(sim_time_s))
        self._gait = self._gait.with_params(params)
        self._t_switch_s = float(sim_time_s)
        self._phase_base = phase

    def act(self, world: WorldModel) -> dict[str, float]:
        """Joint speeds (rad/s, perceptor names) answering the perception in ``world``."""
        angles = world.joint_angles_deg
        rates = dict.fromkeys(angles, 0.0) if self._fresh else world.joint_rates_deg_s
        self._fresh = False
        targets, trates = self._targets(float(world.sim_time_s or 0.0))
        speeds = self._pd.speeds(targets, trates, angles, rates, self._in_flight)
        self._in_flight = dict(speeds)
        return speeds

    def _stand(self) -> dict[str, float]:
        return stand_targets_deg(self._gait, self._names)

    def _targets(self, sim_time_s: float) -> tuple[dict[str, float], dict[str, float]]:
        gait = self._gait
        t = walk_clock_s(gait, sim_time_s - self._t0_s)
        s_t = self._stand()
        posture = {n: v for n, v in s_t.items() if n not in SAGITTAL_JOINTS}
        targets, rates, _ = walk_targets(gait, t, self._phase(sim_time_s), s_t, posture)
        return targets, rates


@dataclass(frozen=True, slots=True)
class _Start:
    """The settled canonical start (saved once per env)."""

    state: bytes
    queued: dict[str, float]  # command computed from the last settle perception, not yet applied
    prev_perception: Perception
    last_perception: Perception
    pos_m: tuple[float, float, float]
    heading_deg: float


class NaoWalkEnv(gym.Env[np.ndarray, np.ndarray]):
    """One NAO walking on the stub's physics (see the module docstring and docs/gym.md).

    ``action_mode``: ``"joint_velocity"`` (one 0.02 s cycle per step; action = hinge speeds in
    rad/s in the server's joint order) or ``"tfs"`` (action = the six genes; a step walks
    ``tfs_step_s`` of the TFS gait). ``trial``: start, heading, duration (default the paper
    trial). ``max_episode_s``: truncation time (default ``trial.duration_s``). ``gait``: template
    for the tfs mode and the stand pose of the start (default the starter gait).
    ``start_jitter_m``/``start_jitter_deg``: half-widths of the uniform start jitter drawn
    from ``np_random`` at each reset.
    """

    metadata: dict[str, Any] = {"render_modes": [], "render_fps": 50}

    def __init__(
        self,
        action_mode: str = "joint_velocity",
        robot_type: int = 0,
        trial: TrialSpec = PAPER_TRIAL,
        max_episode_s: float | None = None,
        tfs_step_s: float = 1.0,
        gait: GaitFile | None = None,
        start_jitter_m: float = 0.005,
        start_jitter_deg: float = 0.5,
        substep_s: float = DEFAULT_TIMESTEP_S,
        render_mode: str | None = None,
    ) -> None:
        if action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {ACTION_MODES}, got {action_mode!r}")
        if render_mode is not None:
            raise ValueError(f"NaoWalkEnv renders nothing; render_mode must be None, got {render_mode!r}")
        self._tfs_cycles = max(1, round(tfs_step_s / CYCLE_S))
        if not (start_jitter_m >= 0.0 and start_jitter_deg >= 0.0):
            raise ValueError("start jitter must be >= 0")
        self.action_mode = action_mode
        self.robot_type = robot_type
        self.trial = trial
        self.max_episode_s = float(trial.duration_s if max_episode_s is None else max_episode_s)
        self.tfs_step_s = self._tfs_cycles * CYCLE_S
        self.start_jitter_m = float(start_jitter_m)
        self.start_jitter_deg = float(start_jitter_deg)
        self.render_mode = render_mode
        self.template = gait if gait is not None else load_gait(starter_gait_path())
        self.joint_names: tuple[str, ...] = tuple(j.perceptor for j in joints_for_type(robot_type))
        self.layout = observation_layout(robot_type)
        self._feet = _feet(robot_type)
        n_obs = max(s.stop for s in self.layout.values())
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(n_obs,), dtype=np.float32)
        if action_mode == "joint_velocity":
            vmax = np.array([j.max_speed_rad_s for j in joints_for_type(robot_type)], dtype=np.float32)
            self.action_space = spaces.Box(-vmax, vmax, dtype=np.float32)
        else:
            self.action_space = spaces.Box(np.array(TFS_LOW, dtype=np.float32),
                                           np.array(TFS_HIGH, dtype=np.float32), dtype=np.float32)
        self._template_text = template_for_type(robot_type)
        self._gs = format_gs(0, 0, 0.0, _PLAY_ON)
        self._world = NaoWorld(substep_s=substep_s, cycle_s=CYCLE_S)
        heading = float(trial.heading_deg)
        sx, sy = trial.start_xy_m
        self._rid = self._world.add_robot(robot_type, (sx, sy, AGENT_RADIUS_M), yaw_deg=heading_to_yaw_deg(heading))
        self._start = self._settle(trial.settle_s)
        self._wm = WorldModel(robot_type)
        self._walker = TfsWalker(self.template, robot_type)
        self._queued: dict[str, float] = {}
        self._origin_xy = (sx, sy)
        self._heading_deg = heading
        self._progress = 0.0
        self._t0_s = 0.0
        self._needs_reset = True

    # ------------------------------------------------------------------ perception
    def _perceive(self) -> Perception:
        """The perception of the current state, through the stub's text and the agent's parser."""
        w, rid = self._world, self._rid
        angles = w.joint_angles_deg(rid)
        text = self._template_text.frame(w.sim_time_s, self._gs, (), w.gyro_deg_s(rid), w.accel_m_s2(rid),
                                         [angles[n] for n in self.joint_names], "", w.foot_forces(rid))
        return parse_perception(text)

    def _settle(self, settle_s: float) -> _Start:
        """Stand for ``settle_s`` with the walk behaviour's stand (BeforeKickOff), then save the state."""
        stand = WalkBehaviour(self.template, self.robot_type)
        wm = WorldModel(self.robot_type)
        gs = format_gs(0, 0, 0.0, _BEFORE_KICK_OFF)
        queued: dict[str, float] = {}
        prev = last = None
        for _ in range(max(2, round(settle_s / CYCLE_S))):
            self._world.set_joint_velocities(self._rid, queued)
            self._world.step_cycle()
            w, rid = self._world, self._rid
            angles = w.joint_angles_deg(rid)
            text = self._template_text.frame(w.sim_time_s, gs, (), w.gyro_deg_s(rid), w.accel_m_s2(rid),
                                             [angles[n] for n in self.joint_names], "", w.foot_forces(rid))
            prev, last = last, parse_perception(text)
            wm.update(last)
            queued = stand.act(wm).joint_speeds_rad_s
        assert prev is not None and last is not None
        pos = self._world.torso_pos_m(self._rid)
        return _Start(self._world.save_state(), dict(queued), prev, last,
                      (float(pos[0]), float(pos[1]), float(pos[2])), float(self.trial.heading_deg))

    def _observation(self) -> np.ndarray:
        wm = self._wm
        lay = self.layout
        obs = np.zeros(self.observation_space.shape, dtype=np.float32)
        obs[lay["joint_angles_deg"]] = [wm.joint_angles_deg.get(n, 0.0) for n in self.joint_names]
        obs[lay["joint_rates_deg_s"]] = [wm.joint_rates_deg_s.get(n, 0.0) for n in self.joint_names]
        obs[lay["gyro_deg_s"]] = wm.gyro_deg_s
        obs[lay["accel_m_s2"]] = wm.accel_m_s2
        for foot in self._feet:
            fr = wm.foot_forces.get(foot)
            if fr is not None:
                obs[lay[f"{foot}_centre_m"]] = fr.centre_m
                obs[lay[f"{foot}_force_n"]] = fr.force_n
        return obs

    # ------------------------------------------------------------------ trial frame
    def _torso(self) -> tuple[np.ndarray, float]:
        pos = self._world.torso_pos_m(self._rid)
        q = self._world.torso_quat_wxyz(self._rid)
        up_z = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2])
        return pos, float(up_z)

    def _fitness(self, pos_m: Sequence[float]) -> tuple[float, float, float]:
        x, y = to_trial_frame(pos_m[:2], self._origin_xy, self._heading_deg)
        return x - DEVIATION_WEIGHT * abs(y), x, y

    def _info(self, x_m: float, y_m: float, pos_m: Sequence[float], up_z: float) -> dict[str, Any]:
        return {
            "sim_time_s": self._world.sim_time_s - self._t0_s,
            "distance_m": x_m,
            "deviation_m": y_m,
            "fitness": x_m - DEVIATION_WEIGHT * abs(y_m),
            "torso_pos_m": np.asarray(pos_m, dtype=float).copy(),
            "up_z": up_z,
        }

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        st = self._start
        self._world.restore_state(st.state)
        rng = self.np_random
        dx, dy = rng.uniform(-self.start_jitter_m, self.start_jitter_m, size=2) if self.start_jitter_m else (0.0, 0.0)
        dh = float(rng.uniform(-self.start_jitter_deg, self.start_jitter_deg)) if self.start_jitter_deg else 0.0
        if dx or dy or dh:
            self._world.place_robot(self._rid, (st.pos_m[0] + dx, st.pos_m[1] + dy, st.pos_m[2]),
                                    yaw_deg=heading_to_yaw_deg(st.heading_deg + dh))
        self._origin_xy = (st.pos_m[0] + float(dx), st.pos_m[1] + float(dy))
        self._heading_deg = st.heading_deg + dh
        self._wm = WorldModel(self.robot_type)
        self._wm.update(st.prev_perception)
        self._wm.update(st.last_perception)
        self._queued = dict(st.queued)
        self._t0_s = self._world.sim_time_s
        self._walker = TfsWalker(self.template, self.robot_type)
        pos, up_z = self._torso()
        self._progress, x, y = self._fitness(pos)
        self._needs_reset = False
        return self._observation(), self._info(x, y, pos, up_z)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._needs_reset:
            raise RuntimeError("call reset() before step() (and after an episode ended)")
        a = np.asarray(action, dtype=np.float64).reshape(self.action_space.shape)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a!r}")
        a = np.clip(a, self.action_space.low, self.action_space.high)
        fallen = False
        if self.action_mode == "joint_velocity":
            cycles = 1
        else:
            cycles = self._tfs_cycles
            gait = self.template.with_params(_tfs_params(a, self.template))
            if not self._walker.walking:
                self._walker.start(gait, float(self._wm.sim_time_s or 0.0), self._wm)
            else:
                self._walker.set_params(gait.params, float(self._wm.sim_time_s or 0.0))
        truncated = False
        for _ in range(cycles):
            if self.action_mode == "joint_velocity":
                command = dict(zip(self.joint_names, a.tolist(), strict=True))
            else:
                command = self._walker.act(self._wm)
            # the reply to the observation of cycle k reaches the physics at cycle k + 2
            applied, self._queued = self._queued, command
            self._world.set_joint_velocities(self._rid, applied)
            self._world.step_cycle()
            self._wm.update(self._perceive())
            pos, up_z = self._torso()
            fallen = is_fallen(up_z, float(pos[2]))
            elapsed = self._world.sim_time_s - self._t0_s
            truncated = elapsed >= self.max_episode_s - 1e-9 or clearance_m(pos[:2], STANDARD_ARENA) < (
                self.trial.wall_margin_m)
            if fallen or truncated:
                break
        progress, x, y = self._fitness(pos)
        reward = progress - self._progress
        self._progress = progress
        terminated = fallen
        truncated = truncated and not terminated
        self._needs_reset = terminated or truncated
        return self._observation(), float(reward), terminated, truncated, self._info(x, y, pos, up_z)

    def close(self) -> None:
        """Nothing to release (no sockets, no processes); the MuJoCo world is freed with the env."""


def _tfs_params(genes: np.ndarray, template: GaitFile) -> TfsParams:
    """Genes (ch, ck, A, B, C deg; omega rad per cycle) -> params in ``template``'s omega unit."""
    ch, ck, a, b, c, omega_per_cycle = (float(v) for v in genes)
    omega = omega_per_cycle if template.omega_unit == "rad_per_cycle" else omega_per_cycle / template.cycle_s
    return TfsParams(ch, ck, a, b, c, omega)


def _register() -> None:
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="trainer.gym_env:NaoWalkEnv")


_register()

