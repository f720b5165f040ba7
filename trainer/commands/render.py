"""``tfswalk render GAIT.yaml --out walk.gif``: a video of one trial of a gait (see trainer/extras/render.py)."""

from __future__ import annotations

import logging
import sys
from collections.abc import Callable

import click

from trainer.trials.trial_spec import TRIALS

__all__ = ["render"]


@click.command("render", context_settings={"help_option_names": ["-h", "--help"]})
@click.argument("gait_path", metavar="GAIT.yaml", type=click.Path(exists=True, dir_okay=False))
@click.option("--out", "out_path", required=True, type=click.Path(dir_okay=False),
              help="Output file: .gif (needs the 'render' extra), .mp4 (also needs imageio-ffmpeg) or .png "
                   "(the last frame).")
@click.option("--trial", type=click.Choice(sorted(TRIALS)), default="paper", show_default=True,
              help="Start position and heading of the trial (paper: (-21, -21) heading 45 deg; run: (-13.5, 0) "
                   "heading 0).")
@click.option("--duration", "duration_s", type=click.FloatRange(0.0, 600.0), default=10.0, show_default=True,
              help="Walking time after the trial's stand (PlayOn), s.")
@click.option("--fps", type=click.IntRange(1, 50), default=None,
              help="Frames per second of sim time [default: 17 for gif, 25 otherwise].")
@click.option("--width", type=click.IntRange(16, 4096), default=None, help="[default: 320 gif, 640 otherwise]")
@click.option("--height", type=click.IntRange(16, 4096), default=None, help="[default: 240 gif, 480 otherwise]")
@click.option("--robot-type", type=click.IntRange(0, 4),
              help="NAO hetero type.  [default: the gait's robot_type; 0 for a file without one]")
@click.option("--allow-other-type", is_flag=True, help="Render a gait whose robot_type is not --robot-type.")
@click.option("--log-level", type=click.Choice(["DEBUG", "INFO", "WARNING", "ERROR"], case_sensitive=False),
              default="WARNING", show_default=True, help="Logging level (stderr).")
def render(gait_path: str, out_path: str, trial: str, duration_s: float, fps: int | None, width: int | None,
           height: int | None, robot_type: int | None, allow_other_type: bool, log_level: str) -> None:
    """Render a trial of the gait in GAIT.yaml on the stub's MuJoCo world (headless, camera following the robot)."""
    logging.basicConfig(level=log_level.upper(), stream=sys.stderr,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    from agent.cli import check_gait_type, check_output_file
    from agent.gait.gait_file import GaitFileError, load_gait
    from server_stub.render import RenderUnavailable, choose_gl_backend
    from trainer.extras.render import RenderDependencyError, output_format, render_trial
    from trainer.trials.trial_spec import trial_by_name

    try:
        output_format(out_path)
        gait = load_gait(gait_path)
    except (ValueError, GaitFileError, OSError) as exc:
        raise click.UsageError(str(exc)) from None
    robot_type = check_gait_type(gait, gait_path, robot_type, allow_other_type)
    check_output_file(out_path, "--out")  # before the clip is rendered
    progress, end_progress = _progress_bar()
    try:
        choose_gl_backend()  # before the world imports mujoco's renderer: sets MUJOCO_GL
        summary = render_trial(gait, out_path, trial_by_name(trial), duration_s=duration_s, fps=fps, width=width,
                               height=height, robot_type=robot_type, progress=progress)
    except (RenderUnavailable, RenderDependencyError) as exc:
        raise click.ClickException(str(exc)) from None
    except ValueError as exc:
        raise click.UsageError(str(exc)) from None
    except OSError as exc:
        raise click.ClickException(f"cannot write {out_path}: {exc}") from None
    finally:
        end_progress()
    fall = ", fell" if summary.fell else ""
    click.echo(f"wrote {summary.path} ({summary.bytes_written / 1e6:.2f} MB, {summary.frames} frames "
               f"{summary.width}x{summary.height} at {summary.fps:.4g} fps, {summary.backend}): distance "
               f"{summary.distance_m:+.2f} m, deviation {summary.deviation_m:+.2f} m{fall}")


def _progress_bar() -> tuple[Callable[[int, int], None], Callable[[], None]]:
    """``render_trial``'s progress callback (cycles done, cycles in all) drawing a bar on stderr, and
    what ends the bar."""
    from trainer.runs.report import ProgressBar

    bar: list[ProgressBar] = []

    def update(done: int, total: int) -> None:
        if not bar:  # the rate counts from the first frame on (the stand before it runs unfilmed, fast)
            bar.append(ProgressBar(total, sys.stderr, label="cycles filmed"))
            bar[0].resume_at(done)
            return
        bar[0].update(done=done)

    def end() -> None:
        if bar:
            bar[0].finish()

    return update, end
