"""Gymnasium environment ``tfswalk/NaoWalk-v0``: the NAO on the stub's physics, in-process.

Needs the optional extra ``tfswalk[gym]`` (``gymnasium>=0.29``). Importing this module registers
the id :data:`ENV_ID` with Gymnasium, so ``gymnasium.make("tfswalk/NaoWalk-v0", ...)`` works after
``import trainer.extras.gym_env``. Full description (spaces, reward, termination, determinism): docs/gym.md.

What it simulates: the trainer's one in-process trial loop, :class:`trainer.engines.inprocess.InProcessTrial`
(one NAO in the stub's MuJoCo physics, no sockets, no server process), with the real server's timing:

* **the trainer's start** — every reset is the stub's stand reset (``tfswalkStandReset``) at the
  (jittered) trial start in the walk behaviour's stand pose, settled for ``trial.settle_s``, then
  PlayOn: the start every trial of ``tfswalk train`` walks from.
* **one-cycle pipeline delay** — the command chosen after observing the state at cycle ``k`` is
  applied in the physics step of cycle ``k + 2``; the step in between still runs the previous
  command. Motor commands stay in force until replaced; they reach the physics as the server
  reads the agent's ``he`` effectors (clamped, 4 decimals).
* **protocol-equivalent observations** — every cycle's perception holds the numbers of the stub's
  perception text (2 decimals), fed to the agent's :class:`agent.world_model.WorldModel`, which
  gives the joint rates. So an observation holds exactly the numbers an agent reads on the stub.

Action modes: ``joint_velocity`` sends the action as hinge speeds; ``tfs`` walks the agent's one
:class:`agent.behaviours.walk.WalkBehaviour` with the action as its genes (a change of genes while
walking keeps the gait phase: :meth:`WalkBehaviour.retune`; the gait's gyro heading hold is turned
off in this mode: the policy steers).

Frames/units: world x towards the right goal, y to the top touch line, z up (m); NAO torso frame
x right, y forward, z up. Joint angles deg, joint rates deg/s, motor commands rad/s, gyro deg/s,
accelerometer m/s^2, foot-force centre m and force N (foot frame).

The start and the scoring come from the trial definitions (:data:`trainer.trials.trial_spec.PAPER_TRIAL`,
:mod:`trainer.trials.fitness`): the reward telescopes the paper's fitness ``x - 0.5·|y|`` (trial frame,
from the jittered start) per step; the league's fall rule terminates; the trial duration and the
wall margin truncate.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from agent.gait.gait_file import Gait, load_gait, starter_gait_path
from agent.gait.tfs import TfsParams
from agent.protocol.timing import CYCLE_S
from agent.robot_types import joints_for_type
from server_stub.physics.model import DEFAULT_TIMESTEP_S
from trainer.engines.inprocess import InProcessTrial
from trainer.optimisers.ga import TABLE_I_LOWER, TABLE_I_UPPER
from trainer.trials.fitness import DEVIATION_WEIGHT, STANDARD_ARENA, clearance_m, is_fallen, to_trial_frame
from trainer.trials.trial_spec import PAPER_TRIAL, TrialSpec

__all__ = [
    "ACTION_MODES",
    "CYCLE_S",
    "ENV_ID",
    "TFS_HIGH",
    "TFS_LOW",
    "NaoWalkEnv",
    "observation_layout",
]

#: Gymnasium id registered on import.
ENV_ID = "tfswalk/NaoWalk-v0"
ACTION_MODES = ("joint_velocity", "tfs")
#: The paper's Table I bounds of (ch, ck, A, B, C) in deg and omega in rad per 0.02 s cycle (one table:
#: ``agent.gait.gait_file.PAPER_BOUNDS``).
TFS_LOW = TABLE_I_LOWER
TFS_HIGH = TABLE_I_UPPER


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


def without_heading_hold(gait: Gait) -> Gait:
    """``gait`` with the gyro heading hold off (``extras.heading_*`` gains 0): in the tfs mode the policy steers."""
    extras = dataclasses.replace(gait.extras, heading_gain_per_deg=0.0, heading_integral_gain_per_deg_s=0.0)
    return dataclasses.replace(gait, extras=extras)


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
        gait: Gait | None = None,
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
        self.template = without_heading_hold(gait if gait is not None else load_gait(starter_gait_path()))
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
        #: the trial loop (public for benchmarks and tests: ``world``, ``world_model``, ``behaviour``)
        self.loop = InProcessTrial(self.template, trial, robot_type=robot_type, substep_s=substep_s)
        self._progress = 0.0
        self._needs_reset = True

    # ------------------------------------------------------------------ observation and trial frame
    def _observation(self) -> np.ndarray:
        wm = self.loop.world_model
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

    @property
    def elapsed_s(self) -> float:
        """Sim time since the reset's observation, s."""
        return (self.loop.walk_cycles - 1) * CYCLE_S

    def _fitness(self, pos_m: Sequence[float]) -> tuple[float, float, float]:
        x, y = to_trial_frame(pos_m[:2], self.loop.start_xy, self.loop.start_heading_deg)
        return x - DEVIATION_WEIGHT * abs(y), x, y

    def _info(self, x_m: float, y_m: float, pos_m: Sequence[float], up_z: float) -> dict[str, Any]:
        return {
            "sim_time_s": self.elapsed_s,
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
        rng = self.np_random
        dx, dy = rng.uniform(-self.start_jitter_m, self.start_jitter_m, size=2) if self.start_jitter_m else (0.0, 0.0)
        dh = float(rng.uniform(-self.start_jitter_deg, self.start_jitter_deg)) if self.start_jitter_deg else 0.0
        self.loop.start(self.template, (float(dx), float(dy), dh))
        pos, up_z = self.loop.torso()
        _, x, y = self._fitness(pos)
        self._progress = 0.0  # the rewards sum to the fitness the trainer's judge gives (from the start point)
        self._needs_reset = False
        return self._observation(), self._info(x, y, pos, up_z)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._needs_reset:
            raise RuntimeError("call reset() before step() (and after an episode ended)")
        a = np.asarray(action, dtype=np.float64).reshape(self.action_space.shape)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a!r}")
        a = np.clip(a, self.action_space.low, self.action_space.high)
        loop = self.loop
        if self.action_mode == "joint_velocity":
            cycles = 1
            command: dict[str, float] | None = dict(zip(self.joint_names, a.tolist(), strict=True))
        else:
            cycles = self._tfs_cycles
            command = None
            loop.behaviour.retune(self.template.with_params(_tfs_params(a, self.template)),
                                  loop.world_model)
        fallen = truncated = False
        for _ in range(cycles):
            loop.step(command if command is not None else loop.act())
            pos, up_z = loop.torso()
            fallen = is_fallen(up_z, float(pos[2]))
            truncated = self.elapsed_s >= self.max_episode_s - 1e-9 or clearance_m(pos[:2], STANDARD_ARENA) < (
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


def _tfs_params(genes: np.ndarray, template: Gait) -> TfsParams:
    """Genes (ch, ck, A, B, C deg; omega rad per cycle) -> params in ``template``'s omega unit."""
    ch, ck, a, b, c, omega_per_cycle = (float(v) for v in genes)
    omega = omega_per_cycle if template.omega_unit == "rad_per_cycle" else omega_per_cycle / template.cycle_s
    return TfsParams(ch, ck, a, b, c, omega)


def _register() -> None:
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="trainer.extras.gym_env:NaoWalkEnv")


_register()

