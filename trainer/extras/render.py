"""Render a trial of a gait: the trainer's in-process trial loop, a follow camera, a video file.

The trial is :class:`trainer.engines.inprocess.InProcessTrial` (a NaoWorld and the agent's
WalkBehaviour with the server's one-cycle delay, started like the stub's stand reset): the
last :data:`PREROLL_S` of the stand before PlayOn are filmed, then ``duration_s`` of the walk.

Overlay: trial time since PlayOn, distance along the start heading and sideways deviation
(``trainer.trials.fitness.to_trial_frame``) from the trial's start point, and a fall marker (the
league's rule, latched).

Output by file extension: ``.gif`` (imageio + Pillow, extra ``render``), ``.mp4`` (imageio +
imageio-ffmpeg), ``.png`` (the last frame only; no extra needed).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agent.gait.gait_file import Gait
from agent.protocol.timing import CYCLE_S
from trainer.engines.inprocess import CycleState, InProcessTrial
from trainer.trials.trial_spec import TrialSpec

__all__ = [
    "FORMAT_DEFAULTS",
    "RenderDependencyError",
    "RenderSummary",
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


def _overlay(gait_name: str, st: CycleState | None, to_play_on_s: float = 0.0) -> tuple[str, str]:
    """Overlay text (left labels, right values); ``st`` None while standing, ``to_play_on_s`` before PlayOn."""
    if st is None:
        return ("gait\nstanding", f"{gait_name}\n{-to_play_on_s:5.2f} s")
    status = "  FALLEN" if st.fallen else ""
    return ("gait\ntime\ndistance\ndeviation",
            f"{gait_name}{status}\n{st.game_time_s:5.2f} s\n{st.distance_m:+.2f} m\n{st.deviation_m:+.2f} m")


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


def render_trial(gait: Gait, out_path: str | Path, trial: TrialSpec, duration_s: float = 10.0,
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
    sim = InProcessTrial(gait, trial, robot_type=robot_type)
    writer = _Writer(path, fmt, real_fps, frame_ms=round(every * CYCLE_S * 1000))
    renderer = WorldRenderer(sim.world, width, height)
    camera = FollowCamera()
    settle = max(0, round(trial.settle_s / CYCLE_S))
    preroll = min(settle, round(PREROLL_S / CYCLE_S))
    walk = max(1, round(duration_s / CYCLE_S))
    total = settle + walk
    frames = 0
    k = 0
    last: CycleState | None = None

    def film(st: CycleState | None) -> None:
        """Cycle ``k`` (0-based over the stand and the walk) is done: follow, maybe take a frame."""
        nonlocal frames, k
        renderer.follow(sim.robot_id, camera)  # every cycle, so the smoothing is frame-rate independent
        take = k == total - 1 if fmt == "png" else (k % every == 0 and k >= settle - preroll)
        if take:
            left, right = _overlay(gait.name, st, (settle - 1 - k) * CYCLE_S)
            writer.add(renderer.render(left, right))
            frames += 1
            if progress is not None:
                progress(k + 1, total)
        k += 1

    try:
        sim.start(on_settle_cycle=lambda: film(None))
        for st in sim.cycles(walk * CYCLE_S):
            last = st
            film(st)
        writer.close()
    finally:
        renderer.close()
    assert last is not None
    return RenderSummary(path=path, frames=frames, fps=real_fps, width=width, height=height,
                         distance_m=last.distance_m, deviation_m=last.deviation_m, fell=last.fallen,
                         backend=renderer.backend, bytes_written=path.stat().st_size if path.exists() else 0)
