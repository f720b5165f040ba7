"""Offscreen rendering (server_stub/render.py, trainer/extras/render.py, ``tfswalk render``, ``stub --render-dir``).

GL tests skip with the reason when no offscreen backend (EGL/OSMesa) works here; the video test
also skips without the ``render`` extra (imageio + Pillow).
"""

from __future__ import annotations

import math
import struct
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from agent.gait.gait_file import load_gait, starter_gait_path
from server_stub.render import (
    FollowCamera,
    FrameDumper,
    RenderUnavailable,
    WorldRenderer,
    choose_gl_backend,
    heading_deg_from_quat,
    part_colour,
    write_png,
)
from trainer.trials.trial_spec import RUN_TRIAL

W, H = 160, 120


def _read_png(path: Path) -> np.ndarray:
    """Decode an 8-bit RGB, filter-0 PNG as written by write_png."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, w, h = 8, b"", 0, 0
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos : pos + 4])
        tag, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + n]
        if tag == b"IHDR":
            w, h = struct.unpack(">II", body[:8])
        elif tag == b"IDAT":
            idat += body
        pos += 12 + n
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(h, 1 + 3 * w)
    assert not raw[:, 0].any()
    return raw[:, 1:].reshape(h, w, 3)


@pytest.fixture(scope="module")
def gl_backend() -> str:
    try:
        return choose_gl_backend()
    except RenderUnavailable as exc:
        pytest.skip(f"no offscreen OpenGL backend: {exc}")


@pytest.fixture
def standing_world():  # type: ignore[no-untyped-def]
    from server_stub.physics.world import NaoWorld

    world = NaoWorld()
    rid = world.add_robot(0, (1.0, 2.0, 0.385), yaw_deg=-90.0)
    return world, rid


# ------------------------------------------------------------------ pure parts (no GL)
def test_write_png_round_trips_the_pixels(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    img = rng.integers(0, 256, size=(7, 5, 3), dtype=np.uint8)
    write_png(tmp_path / "a.png", img)
    assert np.array_equal(_read_png(tmp_path / "a.png"), img)


def test_write_png_rejects_a_non_rgb_array(tmp_path: Path) -> None:
    with pytest.raises(ValueError):
        write_png(tmp_path / "b.png", np.zeros((4, 4), dtype=np.uint8))


def test_heading_of_the_trainer_move_yaw_convention() -> None:
    from server_stub.physics.world import yaw_quat_wxyz

    assert heading_deg_from_quat(yaw_quat_wxyz(-90.0)) == pytest.approx(0.0, abs=1e-9)  # faces +x
    assert heading_deg_from_quat(yaw_quat_wxyz(0.0)) == pytest.approx(90.0)  # faces +y


def test_follow_camera_converges_on_the_robot_and_keeps_the_azimuth_offset() -> None:
    cam = FollowCamera(smoothing=0.5, azimuth_offset_deg=100.0)
    lookat, az = cam.update((0.0, 0.0, 0.4), 0.0)
    assert lookat[:2] == pytest.approx([0.0, 0.0]) and az == pytest.approx(100.0)
    for _ in range(40):
        lookat, az = cam.update((2.0, -1.0, 0.4), 170.0)
    assert lookat[:2] == pytest.approx([2.0, -1.0], abs=1e-6)
    assert lookat[2] == pytest.approx(cam.lookat_height_m)
    assert az == pytest.approx(270.0, abs=1e-6)


def test_follow_camera_turns_the_short_way_round() -> None:
    cam = FollowCamera(smoothing=0.5, azimuth_offset_deg=0.0)
    cam.update((0, 0, 0), 170.0)
    _, az = cam.update((0, 0, 0), -170.0)
    assert az == pytest.approx(180.0)  # halfway through +20 deg, not -170 deg


def test_team_colour_goes_on_thighs_and_upper_arms_only() -> None:
    blue = (0.0, 0.0, 1.0, 1.0)
    assert part_colour("rthigh", blue) == blue and part_colour("lupperarm", blue) == blue
    assert part_colour("torso", blue) != blue and part_colour("lfoot", blue) != blue


def test_render_command_help_lists_its_options() -> None:
    from agent.cli import main

    res = CliRunner().invoke(main, ["render", "--help"])
    assert res.exit_code == 0, res.output
    for opt in ("--out", "--trial", "--duration", "--fps", "--width", "--height"):
        assert opt in res.output


def test_stub_help_offers_render_every() -> None:
    from server_stub.cli import stub

    res = CliRunner().invoke(stub, ["--help"])
    assert res.exit_code == 0 and "--render-every" in res.output and "not yet supported" not in res.output


def test_render_rejects_an_unknown_output_format(tmp_path: Path) -> None:
    from agent.cli import main

    res = CliRunner().invoke(main, ["render", str(starter_gait_path()), "--out", str(tmp_path / "x.avi")])
    assert res.exit_code == 2 and ".gif" in res.output


def test_stub_without_render_dir_never_imports_the_renderer() -> None:
    code = ("import sys\nfrom server_stub.config import StubConfig\nfrom server_stub.server import StubServer\n"
            "s = StubServer(StubConfig(agent_port=0, monitor_port=0))\n"
            "assert s.frame_dumper is None\nassert 'server_stub.render' not in sys.modules, 'imported'\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr


# ------------------------------------------------------------------ GL
def test_rendered_frames_show_the_robot_near_the_centre(gl_backend: str, standing_world) -> None:  # type: ignore[no-untyped-def]
    world, rid = standing_world
    with WorldRenderer(world, W, H) as r:
        cam = FollowCamera(lookat_height_m=0.2)
        for _ in range(3):
            world.step_cycle()
            r.follow(rid, cam)
            img = r.render("t", "0.00 s")
            assert img.shape == (H, W, 3) and img.dtype == np.uint8
            assert img.reshape(-1, 3).std(axis=0).max() > 10.0  # not a uniform picture
        seg = r.render(segmentation=True)
    import mujoco

    robot = [g for g in range(world.model.ngeom)
             if (mujoco.mj_id2name(world.model, mujoco.mjtObj.mjOBJ_GEOM, g) or "").startswith(f"r{rid}_")]
    ys, xs = np.nonzero(np.isin(seg, robot))
    assert len(xs) > 0.01 * W * H
    assert abs(xs.mean() - W / 2) < 0.2 * W and abs(ys.mean() - H / 2) < 0.25 * H


def test_frame_dumper_writes_one_png_per_n_cycles(gl_backend: str, standing_world, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    world, _ = standing_world
    n, every = 3, 2
    dumper = FrameDumper(world, tmp_path / "frames", every_n_cycles=every, width=W, height=H)
    try:
        for cycle in range(1, n * every + 1):
            world.step_cycle()
            dumper.after_cycle(cycle)
    finally:
        dumper.close()
    files = sorted((tmp_path / "frames").glob("*.png"))
    assert [f.name for f in files] == [f"frame_{c:06d}.png" for c in range(every, n * every + 1, every)]
    assert dumper.frames_written == n
    img = _read_png(files[-1])
    assert img.shape == (H, W, 3) and img.std() > 10.0


def test_frame_dumper_follows_a_robot_added_later(gl_backend: str, tmp_path: Path) -> None:
    from server_stub.physics.world import NaoWorld

    world = NaoWorld()
    dumper = FrameDumper(world, tmp_path, every_n_cycles=1, width=W, height=H)
    try:
        world.step_cycle()
        dumper.after_cycle(1)  # empty field: overview
        world.add_robot(0, (0.0, 0.0, 0.385), yaw_deg=-90.0)  # model recompiled
        world.step_cycle()
        dumper.after_cycle(2)
    finally:
        dumper.close()
    assert dumper.enabled and dumper.frames_written == 2


def test_render_trial_writes_a_gif_at_sim_speed(gl_backend: str, tmp_path: Path) -> None:
    pytest.importorskip("imageio", reason="the 'render' extra (imageio) is not installed")
    pytest.importorskip("PIL", reason="the 'render' extra (Pillow) is not installed")
    import imageio.v3 as iio

    from trainer.extras.render import PREROLL_S, render_trial

    out = tmp_path / "walk.gif"
    s = render_trial(load_gait(starter_gait_path()), out, RUN_TRIAL, duration_s=0.4, fps=10, width=W, height=H)
    frames = iio.imread(out, index=None)
    assert frames.shape[1:3] == (H, W) and len(frames) == s.frames
    assert s.fps == 10 and s.frames == math.floor((PREROLL_S + 0.4) * 10 + 1e-9)
    assert s.bytes_written == out.stat().st_size > 0


def test_a_gif_stores_the_real_frame_interval(tmp_path: Path) -> None:
    """Every 3rd cycle is 60 ms of sim time: a GIF must store 6/100 s (round(1000 / 17) = 59 ms became 5)."""
    pytest.importorskip("imageio", reason="the 'render' extra (imageio) is not installed")
    pytest.importorskip("PIL", reason="the 'render' extra (Pillow) is not installed")
    from trainer.extras.render import _Writer

    out = tmp_path / "t.gif"
    writer = _Writer(out, "gif", 50 / 3, frame_ms=60)
    for k in range(3):
        writer.add(np.full((8, 8, 3), 80 * k, dtype=np.uint8))
    writer.close()
    raw = out.read_bytes()
    delays = []
    i = raw.find(b"\x21\xf9\x04")
    while i >= 0:
        delays.append(raw[i + 4] | raw[i + 5] << 8)  # graphic control extension: delay in 1/100 s
        i = raw.find(b"\x21\xf9\x04", i + 1)
    assert delays and all(d == 6 for d in delays), delays
