"""Render a trial of a gait: an in-process NaoWorld + the agent's WalkBehaviour, a follow camera, a video file.

The trial runs without sockets but with the server's timing (rcssserver3d-protocol.md §7.2):
the perception of state ``s(j)`` (joint angles rounded to 2 decimals like the server's
``HJ``, gyro and accelerometer rounded the same way) is answered by a command that is applied
in step ``j + 2``, i.e. one cycle of pipeline delay. The robot is put at the trial's start
(``trainer.trial_spec``: heading 0 = world +x; NaoWorld yaw = heading - 90), stands for the
trial's settle time in ``BeforeKickOff``, then walks in ``PlayOn`` for ``duration_s``.

Overlay: trial time since PlayOn, distance along the start heading and sideways deviation
(``trainer.fitness.to_trial_frame``) from the torso position at PlayOn, and a fall marker.

Output by file extension: ``.gif`` (imageio + Pillow, extra ``render``), ``.mp4`` (imageio +
imageio-ffmpeg), ``.png`` (the last frame only; no extra needed).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agent.behaviours.walk import WalkBehaviour
from agent.field import heading_to_yaw_deg
from agent.gait.gait_file import GaitFile
from agent.protocol.timing import CYCLE_S
from agent.robot_types import TYPE_GEOMETRY
from server_stub.physics.model import DEFAULT_TIMESTEP_S
from trainer.fitness import FALL_TORSO_Z_MIN_M, FALL_UP_Z_MIN, to_trial_frame
from trainer.trial_spec import TrialSpec

__all__ = [
    "FORMAT_DEFAULTS",
    "RenderDependencyError",
    "RenderSummary",
    "TrialSimulation",
    "output_format",
    "render_trial",
]

log = logging.getLogger(__name__)

#: Standing time before PlayOn shown in a video (the rest of the trial's settle time is not filmed), s.
PREROLL_S = 0.5
#: (fps, width, height) used when the caller gives none, per output format.
FORMAT_DEFAULTS: dict[str, tuple[int, int, int]] = {"gif": (17, 320, 240), "mp4": (25, 640, 480),
                                                     "png": (25, 640, 480)}


class RenderDependencyError(RuntimeError):
    """A Python package needed for this output format is missing (the message says which)."""


def output_format(path: str | Path) -> str:
    """'gif', 'mp4' or 'png' from the file name; ``ValueError`` otherwise."""
    ext = Path(path).suffix.lower().lstrip(".")
    if ext not in FORMAT_DEFAULTS:
        raise ValueError(f"output must end in .gif, .mp4 or .png, got {str(path)!r}")
    return ext


class _PerceivedWorld:
    """What the agent's WorldModel would hold, built from the NaoWorld's sensors (server rounding)."""

    def __init__(self) -> None:
        self.sim_time_s = 0.0
        self.cycle = 0
        self.play_mode = "BeforeKickOff"
        self.game_time_s = 0.0
        self.joint_angles_deg: dict[str, float] = {}
        self.joint_rates_deg_s: dict[str, float] = {}
        self.gyro_deg_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self.accel_m_s2: tuple[float, float, float] = (0.0, 0.0, 9.81)
        self.foot_forces: dict[str, Any] = {}
        self._prev_t: float | None = None

    def reset_history(self) -> None:
        self._prev_t = None

    def perceive(self, t_s: float, angles_deg: dict[str, float], gyro: np.ndarray, acc: np.ndarray) -> None:
        angles = {n: round(a, 2) for n, a in angles_deg.items()}
        if self._prev_t is not None and t_s > self._prev_t:
            inv = 1.0 / (t_s - self._prev_t)
            old = self.joint_angles_deg
            self.joint_rates_deg_s = {n: (a - old.get(n, a)) * inv for n, a in angles.items()}
        else:
            self.joint_rates_deg_s = dict.fromkeys(angles, 0.0)
        self.joint_angles_deg = angles
        self.sim_time_s = t_s
        self._prev_t = t_s
        self.gyro_deg_s = (round(float(gyro[0]), 2), round(float(gyro[1]), 2), round(float(gyro[2]), 2))
        self.accel_m_s2 = (round(float(acc[0]), 2), round(float(acc[1]), 2), round(float(acc[2]), 2))
        self.cycle += 1


@dataclass(frozen=True, slots=True)
class TrialState:
    """One cycle of a rendered trial (world frame positions, m; times s)."""

    sim_time_s: float
    walk_time_s: float | None  # None while standing before PlayOn
    torso_pos_m: tuple[float, float, float]
    distance_m: float
    deviation_m: float
    fallen: bool


class TrialSimulation:
    """A gait trial in one process: NaoWorld + WalkBehaviour with the server's one-cycle delay.

    ``trial``: start position/heading and settle time (its ``duration_s`` is ignored; the caller
    says how long to walk). Iterate :meth:`cycles` to advance; ``world`` and ``robot_id`` are
    public for the renderer.
    """

    def __init__(self, gait: GaitFile, trial: TrialSpec, robot_type: int = 0,
                 substep_s: float = DEFAULT_TIMESTEP_S) -> None:
        from server_stub.physics.world import NaoWorld

        self.gait = gait
        self.trial = trial
        self.world = NaoWorld(substep_s=substep_s, cycle_s=CYCLE_S)
        x, y = trial.start_xy_m
        z = TYPE_GEOMETRY[robot_type].standing_torso_height_m
        self.robot_id = self.world.add_robot(robot_type, (x, y, z), yaw_deg=heading_to_yaw_deg(trial.heading_deg))
        self.behaviour = WalkBehaviour(gait, robot_type)
        self.perceived = _PerceivedWorld()
        self._in_flight: dict[str, float] = {}
        self._start_xy: tuple[float, float] = (x, y)
        self._fell = False

    def _fallen_now(self) -> bool:
        w, rid = self.world, self.robot_id
        q = w.torso_quat_wxyz(rid)
        up_z = 1.0 - 2.0 * (float(q[1]) ** 2 + float(q[2]) ** 2)
        return up_z < FALL_UP_Z_MIN or float(w.torso_pos_m(rid)[2]) < FALL_TORSO_Z_MIN_M

    def _step(self) -> None:
        w, rid, pw = self.world, self.robot_id, self.perceived
        pw.perceive(w.sim_time_s, w.joint_angles_deg(rid), w.gyro_deg_s(rid), w.accel_m_s2(rid))
        action = self.behaviour.act(pw)
        applied, self._in_flight = self._in_flight, dict(action.joint_speeds_rad_s)
        w.set_joint_velocities(rid, applied)
        w.step_cycle()

    def cycles(self, walk_s: float) -> Iterator[TrialState]:
        """Stand for the trial's settle time, then walk ``walk_s``; yields the state after every cycle."""
        settle = max(1, round(self.trial.settle_s / CYCLE_S))
        walk = max(0, round(walk_s / CYCLE_S))
        w, rid = self.world, self.robot_id
        t0: float | None = None
        for k in range(settle + walk):
            if k == settle:
                self.perceived.play_mode = "PlayOn"
                p = w.torso_pos_m(rid)
                self._start_xy = (float(p[0]), float(p[1]))
                t0 = w.sim_time_s
            self._step()
            p = w.torso_pos_m(rid)
            dist, dev = to_trial_frame(p[:2], self._start_xy, self.trial.heading_deg)
            if t0 is not None and not self._fell and self._fallen_now():
                self._fell = True
            yield TrialState(
                sim_time_s=w.sim_time_s, walk_time_s=None if t0 is None else round(w.sim_time_s - t0, 6),
                torso_pos_m=(float(p[0]), float(p[1]), float(p[2])), distance_m=dist, deviation_m=dev,
                fallen=self._fell,
            )


@dataclass(frozen=True, slots=True)
class RenderSummary:
    """What :func:`render_trial` wrote."""

    path: Path
    frames: int
    #: frames per second of sim time (and of playback): 50 / the cycles between frames
    fps: float
    width: int
    height: int
    distance_m: float
    deviation_m: float
    fell: bool
    backend: str
    bytes_written: int


def _overlay(gait_name: str, st: TrialState) -> tuple[str, str]:
    if st.walk_time_s is None:
        return ("gait\nstanding", f"{gait_name}\n{st.sim_time_s:5.2f} s")
    status = "  FALLEN" if st.fallen else ""
    return ("gait\ntime\ndistance\ndeviation",
            f"{gait_name}{status}\n{st.walk_time_s:5.2f} s\n{st.distance_m:+.2f} m\n{st.deviation_m:+.2f} m")


class _Writer:
    """Frames -> file, by format: gif/mp4 through imageio, png = last frame through write_png."""

    def __init__(self, path: Path, fmt: str, fps: float, frame_ms: int | None = None) -> None:
        self.path, self.fmt, self.fps = path, fmt, fps
        #: how long each frame is shown, ms (a GIF stores it in whole 1/100 s: every cycle step is 20 ms)
        self.frame_ms = frame_ms if frame_ms is not None else round(1000.0 / fps)
        self._frames: list[np.ndarray] = []
        self._last: np.ndarray | None = None
        self._mp4: Any = None
        if fmt in ("gif", "mp4"):
            try:
                import imageio.v2 as imageio
                import imageio.v3  # noqa: F401
            except ImportError as exc:
                raise RenderDependencyError(f"writing .{fmt} needs imageio: pip install 'tfswalk[render]' "
                                            f"({exc})") from exc
            if fmt == "gif":
                try:
                    import PIL  # noqa: F401
                except ImportError as exc:
                    raise RenderDependencyError(f"writing .gif needs Pillow: pip install 'tfswalk[render]' "
                                                f"({exc})") from exc
            else:
                try:
                    import imageio_ffmpeg  # noqa: F401
                except ImportError as exc:
                    raise RenderDependencyError("writing .mp4 needs imageio-ffmpeg: pip install imageio-ffmpeg "
                                                "(or write a .gif)") from exc
                self._mp4 = imageio.get_writer(str(path), fps=fps, codec="libx264", quality=7,
                                               macro_block_size=2, pixelformat="yuv420p")

    def add(self, frame: np.ndarray) -> None:
        if self._mp4 is not None:
            self._mp4.append_data(frame)
        elif self.fmt == "gif":
            self._frames.append(frame)
        self._last = frame

    def close(self) -> None:
        if self._mp4 is not None:
            self._mp4.close()
            self._mp4 = None
        elif self.fmt == "gif" and self._frames:
            import imageio.v3 as iio

            iio.imwrite(self.path, np.stack(self._frames), extension=".gif", plugin="pillow",
                        duration=self.frame_ms, loop=0)
        elif self.fmt == "png" and self._last is not None:
            from server_stub.render import write_png

            write_png(self.path, self._last)


def render_trial(gait: GaitFile, out_path: str | Path, trial: TrialSpec, duration_s: float = 10.0,
                 fps: int | None = None, width: int | None = None, height: int | None = None,
                 robot_type: int = 0, progress: Callable[[int, int], None] | None = None) -> RenderSummary:
    """Walk ``gait`` for ``duration_s`` after the trial's stand and write the video (or last frame) to ``out_path``.

    Frames are taken every ``round(50 / fps)`` cycles (at least every cycle) and each is stored
    for exactly that much sim time (3 cycles = 60 ms: 16.67 fps when 17 were asked), so playback
    runs at sim speed; the summary's ``fps`` is that real rate. From :data:`PREROLL_S` before
    PlayOn on (the rest of the stand is simulated but not filmed). Raises
    :class:`~server_stub.render.RenderUnavailable` (no GL backend), :class:`RenderDependencyError`
    (missing imageio/Pillow/imageio-ffmpeg) or ``ValueError`` (bad format or sizes).
    """
    from server_stub.render import FollowCamera, WorldRenderer

    path = Path(out_path)
    fmt = output_format(path)
    d_fps, d_w, d_h = FORMAT_DEFAULTS[fmt]
    fps = int(fps or d_fps)
    width, height = int(width or d_w), int(height or d_h)
    if not 1 <= fps <= 50:
        raise ValueError(f"fps must be 1..50 (the sim runs 50 cycles/s), got {fps}")
    if duration_s < 0 or not math.isfinite(duration_s):
        raise ValueError(f"duration must be >= 0 s, got {duration_s}")
    if fmt == "mp4" and (width % 2 or height % 2):
        raise ValueError(f"mp4 needs an even width and height, got {width}x{height}")
    every = max(1, round(50 / fps))
    real_fps = round(1.0 / CYCLE_S) / every  # the frames' real spacing (17 asked: every 3rd cycle = 16.67 fps)
    sim = TrialSimulation(gait, trial, robot_type=robot_type)
    writer = _Writer(path, fmt, real_fps, frame_ms=round(every * CYCLE_S * 1000))
    renderer = WorldRenderer(sim.world, width, height)
    camera = FollowCamera()
    frames = 0
    last: TrialState | None = None
    settle = max(1, round(trial.settle_s / CYCLE_S))
    preroll = round(PREROLL_S / CYCLE_S)
    total = settle + max(0, round(duration_s / CYCLE_S))
    try:
        for k, st in enumerate(sim.cycles(duration_s)):
            last = st
            renderer.follow(sim.robot_id, camera)  # every cycle, so the smoothing is frame-rate independent
            if fmt == "png" and k != total - 1:
                continue
            if fmt != "png" and (k % every or (st.walk_time_s is None and k < settle - preroll)):
                continue
            left, right = _overlay(gait.name, st)
            writer.add(renderer.render(left, right))
            frames += 1
            if progress is not None:
                progress(k + 1, total)
        writer.close()
    finally:
        renderer.close()
    assert last is not None
    return RenderSummary(path=path, frames=frames, fps=real_fps, width=width, height=height,
                         distance_m=last.distance_m, deviation_m=last.deviation_m, fell=last.fallen,
                         backend=renderer.backend, bytes_written=path.stat().st_size if path.exists() else 0)
