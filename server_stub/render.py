"""Offscreen pictures of a :class:`~server_stub.physics.world.NaoWorld` (MuJoCo's OpenGL renderer, headless).

Nothing here changes the physics: the robots are recoloured and the field lines, the floor
pattern and the chest plate are drawn as extra *scene* geoms after ``mjv_updateScene`` (visual
only, never part of the model), and the sky is painted into the pixels the scene left empty.

GL backend: ``MUJOCO_GL`` when set (``egl``, ``osmesa`` or ``glfw``); otherwise EGL, then
OSMesa, each tried once in a short child process (a failed backend cannot be swapped for
another inside one process, PyOpenGL binds its platform at import). The GL context is created
directly from ``mujoco.egl``/``mujoco.osmesa``, so it works even when ``mujoco`` was imported
before the choice was made. :class:`RenderUnavailable` says what to install when none works.

Frames: world x towards the right goal, y to the top touch line, z up (m). The follow camera
looks at the torso from ``azimuth_offset_deg`` around the robot's heading (heading 0 = world
+x, counter-clockwise), smoothed so the gait's sway does not shake the picture.

This module is imported only when rendering is asked for (``tfswalk stub --render-dir``,
``tfswalk render``): the server's cycle loop never imports it otherwise.
"""

from __future__ import annotations

import logging
import math
import os
import re
import struct
import subprocess
import sys
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from server_stub.physics.world import NaoWorld

__all__ = [
    "GL_BACKENDS",
    "INSTALL_HINT",
    "FollowCamera",
    "FrameDumper",
    "RenderUnavailable",
    "WorldRenderer",
    "choose_gl_backend",
    "robot_geom_colours",
    "write_png",
]

log = logging.getLogger(__name__)

#: Headless backends tried in this order when ``MUJOCO_GL`` is not set.
GL_BACKENDS = ("egl", "osmesa")
#: What a user needs for headless rendering (shown when no backend works).
INSTALL_HINT = (
    "install the EGL or OSMesa OpenGL libraries (Debian/Ubuntu: `apt-get install libegl1 libgl1` for EGL, "
    "`apt-get install libosmesa6` for OSMesa) and PyOpenGL (`pip install pyopengl`), or set MUJOCO_GL to a "
    "backend that works on this machine (egl, osmesa, glfw with a display)"
)
_VALID_ENV = ("egl", "osmesa", "glfw")
_PROBE_TIMEOUT_S = 120.0
_PROBE = (
    "import importlib, sys\n"
    "b = sys.argv[1]\n"
    "GLContext = importlib.import_module('mujoco.' + b).GLContext\n"
    "c = GLContext(16, 16)\n"
    "c.make_current()\n"
    "import mujoco\n"
    "m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=\"1\"/></worldbody></mujoco>')\n"
    "r = mujoco.MjrContext(m, mujoco.mjtFontScale.mjFONTSCALE_100)\n"
    "r.free()\n"
    "c.free()\n"
)

_chosen_backend: str | None = None
_probe_errors: dict[str, str] = {}


class RenderUnavailable(RuntimeError):
    """No OpenGL backend can render offscreen here (the message names what to install)."""


# ---------------------------------------------------------------------------------------- GL backend
def _probe_backend(backend: str) -> str | None:
    """None if ``backend`` can create a GL context and a MuJoCo render context (child process), else why not."""
    env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
    try:
        proc = subprocess.run([sys.executable, "-c", _PROBE, backend], env=env, capture_output=True, text=True,
                              timeout=_PROBE_TIMEOUT_S, check=False)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"probe failed: {exc}"
    if proc.returncode == 0:
        return None
    lines = [ln for ln in proc.stderr.strip().splitlines() if ln.strip()]
    return lines[-1] if lines else f"exit code {proc.returncode}"


def choose_gl_backend() -> str:
    """The GL backend to use (cached per process); sets ``MUJOCO_GL``/``PYOPENGL_PLATFORM`` if unset.

    Raises :class:`RenderUnavailable` naming each backend's error and :data:`INSTALL_HINT`.
    """
    global _chosen_backend
    if _chosen_backend is not None:
        return _chosen_backend
    env = os.environ.get("MUJOCO_GL", "").strip().lower()
    if env:
        if env not in _VALID_ENV:
            raise RenderUnavailable(f"MUJOCO_GL={env!r} is not one of {', '.join(_VALID_ENV)} for offscreen "
                                    f"rendering; {INSTALL_HINT}")
        candidates: Sequence[str] = (env,)
    else:
        candidates = GL_BACKENDS
    platform = os.environ.get("PYOPENGL_PLATFORM", "").strip().lower()
    for backend in candidates:
        if platform and platform != backend and backend != "glfw":
            _probe_errors[backend] = f"PYOPENGL_PLATFORM is {platform!r}"
            continue
        if backend not in _probe_errors:
            err = _probe_backend(backend)
            if err is not None:
                _probe_errors[backend] = err
                log.info("GL backend %s does not work here: %s", backend, err)
                continue
        else:
            continue
        os.environ.setdefault("MUJOCO_GL", backend)
        if backend != "glfw":
            os.environ.setdefault("PYOPENGL_PLATFORM", backend)
        _chosen_backend = backend
        log.info("rendering with the %s GL backend", backend)
        return backend
    why = "; ".join(f"{b}: {_probe_errors.get(b, 'not tried')}" for b in candidates)
    raise RenderUnavailable(f"no offscreen OpenGL backend works ({why}); {INSTALL_HINT}")


def _open_gl_context(backend: str, width: int, height: int) -> Any:
    import importlib

    try:
        module = importlib.import_module(f"mujoco.{backend}")
        ctx = module.GLContext(width, height)
        ctx.make_current()
    except Exception as exc:  # noqa: BLE001 - any backend failure becomes one typed error
        raise RenderUnavailable(f"cannot create a {backend} GL context: {type(exc).__name__}: {exc}; "
                                f"{INSTALL_HINT}") from exc
    return ctx


# ---------------------------------------------------------------------------------------- colours
#: Colours (RGBA) of the NAO's parts, by SimSpark part name (prefix stripped); "team" = team colour.
_PART_COLOURS: dict[str, tuple[float, float, float, float] | str] = {
    "torso": (0.93, 0.93, 0.94, 1.0),
    "neck": (0.35, 0.35, 0.38, 1.0),
    "head": (0.95, 0.95, 0.96, 1.0),
    "upperarm": "team",
    "lowerarm": (0.90, 0.90, 0.92, 1.0),
    "thigh": "team",
    "shank": (0.90, 0.90, 0.92, 1.0),
    "foot": (0.25, 0.25, 0.28, 1.0),
    "toe": (0.25, 0.25, 0.28, 1.0),
}
_JOINT_COLOUR = (0.30, 0.30, 0.33, 1.0)  # the small visual spheres at the joint centres
TEAM_COLOURS: dict[str, tuple[float, float, float, float]] = {
    "left": (0.15, 0.35, 0.85, 1.0),
    "right": (0.85, 0.20, 0.15, 1.0),
}
_FIELD_GREENS = ((0.20, 0.52, 0.22, 1.0), (0.24, 0.58, 0.25, 1.0))
_LINE_RGBA = (0.96, 0.96, 0.96, 1.0)
_SKY_TOP = np.array([110.0, 160.0, 220.0])
_SKY_BOTTOM = np.array([200.0, 220.0, 240.0])
_ROBOT_GEOM = re.compile(r"^r(\d+)_(.+)$")


def part_colour(part: str, team_rgba: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
    """Display colour of SimSpark body part ``part`` (``rthigh``, ``lfoot``, ``head``, ...)."""
    key = part[1:] if part[:1] in ("l", "r") and part[1:] in _PART_COLOURS else part
    c = _PART_COLOURS.get(key)
    if c is None:
        return _JOINT_COLOUR
    return team_rgba if c == "team" else c  # type: ignore[return-value]


def robot_geom_colours(model: Any, team_of: Callable[[int], str | None] | None = None) -> dict[int, tuple]:
    """Geom id -> display RGBA for every robot geom of ``model`` (geoms named ``r<rid>_<part>``).

    ``team_of(rid)`` gives 'left'/'right'/None (None and no callback: the left team's blue).
    """
    import mujoco

    out: dict[int, tuple] = {}
    for g in range(model.ngeom):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        hit = _ROBOT_GEOM.match(name)
        if not hit:
            continue
        side = team_of(int(hit.group(1))) if team_of is not None else None
        out[g] = part_colour(hit.group(2), TEAM_COLOURS.get(side or "left", TEAM_COLOURS["left"]))
    return out


# ---------------------------------------------------------------------------------------- camera
@dataclass
class FollowCamera:
    """A free camera whose look-at point follows a robot's torso, smoothed per frame.

    ``smoothing``: fraction of the remaining offset kept per frame (0 = rigid follow).
    """

    distance_m: float = 1.8
    elevation_deg: float = -18.0
    azimuth_offset_deg: float = 125.0
    lookat_height_m: float = 0.28
    smoothing: float = 0.8
    _lookat: np.ndarray | None = None
    _heading_deg: float | None = None

    def update(self, torso_pos_m: Sequence[float], heading_deg: float) -> tuple[np.ndarray, float]:
        """Feed the torso position and heading of this frame; returns (look-at point, azimuth deg)."""
        target = np.array([float(torso_pos_m[0]), float(torso_pos_m[1]), self.lookat_height_m])
        if self._lookat is None or self._heading_deg is None:
            self._lookat, self._heading_deg = target, float(heading_deg)
        else:
            k = self.smoothing
            self._lookat = k * self._lookat + (1.0 - k) * target
            dh = (float(heading_deg) - self._heading_deg + 180.0) % 360.0 - 180.0
            self._heading_deg += (1.0 - k) * dh
        return self._lookat.copy(), self._heading_deg + self.azimuth_offset_deg

    def reset(self) -> None:
        """Forget the smoothed state (the next update jumps to the robot)."""
        self._lookat = None
        self._heading_deg = None


def heading_deg_from_quat(quat_wxyz: Sequence[float]) -> float:
    """Heading (deg, 0 = world +x, counter-clockwise) of the torso's forward axis (body +y)."""
    w, x, y, z = (float(q) for q in quat_wxyz)
    fx = 2.0 * (x * y - w * z)
    fy = 1.0 - 2.0 * (x * x + z * z)
    return math.degrees(math.atan2(fy, fx))


# ---------------------------------------------------------------------------------------- renderer
def _box_geom(scn: Any, pos: Sequence[float], half: Sequence[float], yaw_rad: float, rgba: Sequence[float]) -> bool:
    """Append a visual box to the scene; False when the scene is full."""
    import mujoco

    if scn.ngeom >= scn.maxgeom:
        return False
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    mat = np.array([c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0])
    g = scn.geoms[scn.ngeom]
    mujoco.mjv_initGeom(g, int(mujoco.mjtGeom.mjGEOM_BOX), np.asarray(half, dtype=float),
                        np.asarray(pos, dtype=float), mat, np.asarray(rgba, dtype=np.float32))
    g.category = int(mujoco.mjtCatBit.mjCAT_DECOR)
    scn.ngeom += 1
    return True


def _field_line_segments() -> np.ndarray:
    from server_stub.perception.vision import FIELD_LINES_M

    return np.asarray(FIELD_LINES_M)


class WorldRenderer:
    """Offscreen renderer of a live ``NaoWorld`` (one GL context; use it from one thread only).

    ``render(...)`` returns an (height, width, 3) uint8 RGB image, top row first. The MuJoCo
    render context is rebuilt when the world recompiles its model (robots added/removed).
    ``team_of(rid) -> 'left'|'right'|None`` picks each robot's team colour.
    """

    def __init__(self, world: NaoWorld, width: int = 640, height: int = 480,
                 team_of: Callable[[int], str | None] | None = None, shadows: bool = False,
                 floor_tiles_m: float = 1.0, floor_radius_m: float = 9.0) -> None:
        if width < 16 or height < 16 or width > 4096 or height > 4096:
            raise ValueError(f"image size must be 16..4096 pixels a side, got {width}x{height}")
        self.world = world
        self.width, self.height = int(width), int(height)
        self.team_of = team_of
        self.shadows = shadows
        self.floor_tiles_m = float(floor_tiles_m)
        self.floor_radius_m = float(floor_radius_m)
        self.backend = choose_gl_backend()
        import mujoco

        self._mj = mujoco
        self._ctx = _open_gl_context(self.backend, self.width, self.height)
        self._model: Any = None
        self._con: Any = None
        self._scn: Any = None
        self._colours: dict[int, tuple] = {}
        self._field_geom = -1
        self._cam = mujoco.MjvCamera()
        self._cam.type = int(mujoco.mjtCamera.mjCAMERA_FREE)
        self._opt = mujoco.MjvOption()
        self._opt.geomgroup[1] = 1
        self._viewport = mujoco.MjrRect(0, 0, self.width, self.height)
        self._rgb = np.zeros((self.height, self.width, 3), dtype=np.uint8)
        self._depth = np.zeros((self.height, self.width), dtype=np.float32)
        self._lines = _field_line_segments()
        self._closed = False

    # -- model (re)binding ----------------------------------------------------------------
    def _bind_model(self) -> None:
        mj = self._mj
        model = self.world.model
        if model is self._model:
            return
        self._ctx.make_current()
        if self._con is not None:
            self._con.free()
        # offscreen buffer size is a visual setting; set it before the render context reads it
        model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), self.width)
        model.vis.global_.offheight = max(int(model.vis.global_.offheight), self.height)
        scale = mj.mjtFontScale.mjFONTSCALE_100 if self.height <= 400 else mj.mjtFontScale.mjFONTSCALE_150
        self._con = mj.MjrContext(model, int(scale))
        mj.mjr_setBuffer(int(mj.mjtFramebuffer.mjFB_OFFSCREEN), self._con)
        self._scn = mj.MjvScene(model, maxgeom=model.ngeom + 2000)
        self._colours = robot_geom_colours(model, self.team_of)
        self._field_geom = mj.mj_name2id(model, mj.mjtObj.mjOBJ_GEOM, "field")
        self._model = model

    # -- camera ---------------------------------------------------------------------------
    def set_camera(self, lookat_m: Sequence[float], azimuth_deg: float, elevation_deg: float = -18.0,
                   distance_m: float = 1.8) -> None:
        """Place the free camera: look at ``lookat_m`` from ``distance_m`` along azimuth/elevation (deg)."""
        cam = self._cam
        cam.lookat[:] = [float(v) for v in lookat_m]
        cam.azimuth = float(azimuth_deg)
        cam.elevation = float(elevation_deg)
        cam.distance = float(distance_m)

    # -- drawing --------------------------------------------------------------------------
    def _decorate(self) -> None:
        scn, mj = self._scn, self._mj
        geom_type = int(mj.mjtObj.mjOBJ_GEOM)
        colours = self._colours
        for i in range(scn.ngeom):
            g = scn.geoms[i]
            if g.objtype != geom_type:
                continue
            rgba = colours.get(int(g.objid))
            if rgba is not None:
                g.rgba[:] = rgba
            elif g.objid == self._field_geom:
                g.rgba[:] = np.add(_FIELD_GREENS[0], _FIELD_GREENS[1]) * 0.5
        # floor checker near the look-at point (motion cue), then the field lines on top
        tile = self.floor_tiles_m
        if tile > 0:
            cx, cy = self._cam.lookat[0], self._cam.lookat[1]
            n = int(self.floor_radius_m / tile)
            i0, j0 = int(math.floor(cx / tile)), int(math.floor(cy / tile))
            for i in range(i0 - n, i0 + n + 1):
                for j in range(j0 - n, j0 + n + 1):
                    x, y = (i + 0.5) * tile, (j + 0.5) * tile
                    if abs(x) > 25.5 or abs(y) > 25.5:
                        continue
                    _box_geom(scn, (x, y, 0.0002), (tile / 2, tile / 2, 0.0002), 0.0, _FIELD_GREENS[(i + j) % 2])
        half_w = 0.025
        for (x0, y0, _), (x1, y1, _) in self._lines:
            length = math.hypot(x1 - x0, y1 - y0)
            _box_geom(scn, ((x0 + x1) / 2, (y0 + y1) / 2, 0.0006), (length / 2 + half_w, half_w, 0.0003),
                      math.atan2(y1 - y0, x1 - x0), _LINE_RGBA)
        # team-coloured chest plate and a soft blob shadow for each robot
        self._robot_extras()

    def _robot_extras(self) -> None:
        world, scn, mj = self.world, self._scn, self._mj
        for rid in world.robot_ids:
            side = self.team_of(rid) if self.team_of is not None else None
            rgba = TEAM_COLOURS.get(side or "left", TEAM_COLOURS["left"])
            pose = world.body_poses(rid)["torso"]
            rot = pose[:3, :3]
            pos = pose[:3, 3] + rot @ np.array([0.0, 0.051, 0.02])
            if scn.ngeom >= scn.maxgeom:
                return
            g = scn.geoms[scn.ngeom]
            mj.mjv_initGeom(g, int(mj.mjtGeom.mjGEOM_BOX), np.array([0.035, 0.002, 0.04]), pos,
                            rot.reshape(-1), np.asarray(rgba, dtype=np.float32))
            g.category = int(mj.mjtCatBit.mjCAT_DECOR)
            scn.ngeom += 1
            if not self.shadows and scn.ngeom < scn.maxgeom:
                g = scn.geoms[scn.ngeom]
                mj.mjv_initGeom(g, int(mj.mjtGeom.mjGEOM_CYLINDER), np.array([0.13, 0.0004, 0.0]),
                                np.array([pose[0, 3], pose[1, 3], 0.0009]), np.eye(3).reshape(-1),
                                np.array([0.0, 0.0, 0.0, 0.35], dtype=np.float32))
                g.category = int(mj.mjtCatBit.mjCAT_DECOR)
                scn.ngeom += 1

    def render(self, text_left: str = "", text_right: str = "", segmentation: bool = False) -> np.ndarray:
        """Render the world from the current camera.

        Returns RGB uint8 (height, width, 3); with ``segmentation`` an int (height, width)
        array of model geom ids instead (-1 = no model geom: sky, floor pattern, lines).
        ``text_left``/``text_right``: overlay columns at the top left (lines split by ``\\n``).
        """
        if self._closed:
            raise RuntimeError("renderer is closed")
        mj = self._mj
        self._ctx.make_current()
        self._bind_model()
        m, d, scn, con = self._model, self.world.data, self._scn, self._con
        mj.mjv_updateScene(m, d, self._opt, None, self._cam, int(mj.mjtCatBit.mjCAT_ALL), scn)
        self._decorate()
        scn.flags[int(mj.mjtRndFlag.mjRND_SHADOW)] = int(self.shadows and not segmentation)
        scn.flags[int(mj.mjtRndFlag.mjRND_SEGMENT)] = int(segmentation)
        scn.flags[int(mj.mjtRndFlag.mjRND_IDCOLOR)] = int(segmentation)
        vp = self._viewport
        mj.mjr_render(vp, scn, con)
        mj.mjr_readPixels(self._rgb, self._depth, vp, con)
        if segmentation:
            return self._decode_segmentation()
        rgb = self._rgb
        sky = self._depth >= 1.0 - 1e-7
        if sky.any():
            rows = np.linspace(1.0, 0.0, self.height, dtype=np.float32)[:, None, None]  # bottom row first
            grad = (_SKY_BOTTOM * (1.0 - rows) + _SKY_TOP * rows).astype(np.uint8)
            rgb[sky] = np.broadcast_to(grad, rgb.shape)[sky]
        if text_left or text_right:
            mj.mjr_drawPixels(rgb.reshape(-1), None, vp, con)
            mj.mjr_overlay(int(mj.mjtFont.mjFONT_NORMAL), int(mj.mjtGridPos.mjGRID_TOPLEFT), vp, text_left,
                           text_right, con)
            mj.mjr_readPixels(rgb, None, vp, con)
        return np.flipud(rgb).copy()

    def _decode_segmentation(self) -> np.ndarray:
        mj, scn = self._mj, self._scn
        px = self._rgb.astype(np.int64)
        seg = px[..., 0] + px[..., 1] * 256 + px[..., 2] * 65536 - 1  # scene geom index, -1 = background
        lut = np.full(scn.ngeom + 1, -1, dtype=np.int64)
        geom_type = int(mj.mjtObj.mjOBJ_GEOM)
        for i in range(scn.ngeom):
            g = scn.geoms[i]
            if g.objtype == geom_type and g.category != int(mj.mjtCatBit.mjCAT_DECOR):
                lut[i] = int(g.objid)
        seg = np.where((seg >= 0) & (seg < scn.ngeom), seg, scn.ngeom)
        return np.flipud(lut[seg]).copy()

    def follow(self, rid: int, camera: FollowCamera) -> None:
        """Point the camera at robot ``rid`` through ``camera`` (call once per frame)."""
        lookat, az = camera.update(self.world.torso_pos_m(rid), heading_deg_from_quat(self.world.torso_quat_wxyz(rid)))
        self.set_camera(lookat, az, camera.elevation_deg, camera.distance_m)

    def close(self) -> None:
        """Free the render and GL contexts (idempotent)."""
        if self._closed:
            return
        self._closed = True
        try:
            self._ctx.make_current()
            if self._con is not None:
                self._con.free()
        finally:
            self._ctx.free()

    def __enter__(self) -> WorldRenderer:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()


# ---------------------------------------------------------------------------------------- PNG
def write_png(path: str | Path, rgb: np.ndarray) -> None:
    """Write an (height, width, 3) uint8 RGB image as PNG (stdlib zlib; no imaging library needed)."""
    img = np.ascontiguousarray(rgb, dtype=np.uint8)
    if img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"expected an (h, w, 3) image, got shape {img.shape}")
    h, w = img.shape[:2]
    raw = np.concatenate([np.zeros((h, 1), dtype=np.uint8), img.reshape(h, w * 3)], axis=1).tobytes()

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
           + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))
    Path(path).write_bytes(png)


# ---------------------------------------------------------------------------------------- stub hook
class FrameDumper:
    """PNG frames of a running stub: every ``every_n_cycles``-th cycle -> ``out_dir/frame_<cycle>.png``.

    The GL context is created on the first frame, in the thread that calls :meth:`after_cycle`
    (the server's loop). The camera follows the first robot (an overview of the field while
    there is none). A rendering failure is logged once and switches the dumper off; it never
    stops the server. Default: every 5th cycle = 10 frames per simulated second.
    """

    def __init__(self, world: NaoWorld, out_dir: str | Path, every_n_cycles: int = 5, width: int = 640,
                 height: int = 480, team_of: Callable[[int], str | None] | None = None) -> None:
        if int(every_n_cycles) < 1:
            raise ValueError(f"every_n_cycles must be >= 1, got {every_n_cycles}")
        self.world = world
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.every_n_cycles = int(every_n_cycles)
        self.width, self.height = int(width), int(height)
        self.team_of = team_of
        self.frames_written = 0
        self.enabled = True
        self._renderer: WorldRenderer | None = None
        self._camera = FollowCamera()
        self._followed: int | None = None

    def after_cycle(self, cycle: int) -> Path | None:
        """Call after each physics step with the server's cycle count; returns the file written, if any."""
        if not self.enabled or cycle % self.every_n_cycles != 0:
            return None
        try:
            if self._renderer is None:
                self._renderer = WorldRenderer(self.world, self.width, self.height, team_of=self.team_of)
            return self._write(cycle)
        except (RenderUnavailable, RuntimeError, OSError, ValueError) as exc:
            log.error("frame rendering switched off: %s", exc)
            self.enabled = False
            return None

    def _write(self, cycle: int) -> Path:
        r = self._renderer
        assert r is not None
        world = self.world
        ids = world.robot_ids
        r.floor_tiles_m = 1.0 if ids else 0.0  # the checker patch only makes sense close up
        if ids:
            if ids[0] != self._followed:
                self._camera.reset()
                self._followed = ids[0]
            r.follow(ids[0], self._camera)
        else:
            self._followed = None
            r.set_camera((0.0, 0.0, 0.0), 90.0, -40.0, 30.0)
        img = r.render("t\ncycle", f"{world.sim_time_s:.2f} s\n{cycle}")
        path = self.out_dir / f"frame_{cycle:06d}.png"
        write_png(path, img)
        self.frames_written += 1
        return path

    def close(self) -> None:
        """Free the GL resources (idempotent)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
