"""``tfswalk stub``: run the MuJoCo stand-in for rcssserver3d 0.7.3 (also ``python -m server_stub``).

Binds loopback by default, refuses a port that is in use (one line on stderr, exit code 2; the
real server silently picks another port), stops cleanly on SIGINT/SIGTERM (exit 0) and prints
``tfswalk stub listening: agents HOST:PORT, monitor HOST:PORT`` once both ports are bound.
"""

from __future__ import annotations

import errno
import logging
import signal
import sys
from types import FrameType

import click

from agent.protocol.framing import DEFAULT_MAX_FRAME_BYTES
from server_stub.config import CYCLE_S, StubConfig, check_substep
from server_stub.network.listen import PortBindError
from server_stub.physics.model import DEFAULT_TIMESTEP_S

__all__ = ["main", "stub"]

_LOG_LEVELS = ("DEBUG", "INFO", "WARNING", "ERROR")


@click.command("stub", context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--agent-port", type=click.IntRange(0, 65535), default=3100, show_default=True,
              help="TCP port for agents.")
@click.option("--monitor-port", type=click.IntRange(0, 65535), default=3200, show_default=True,
              help="TCP port for monitors and trainers.")
@click.option("--host", default="127.0.0.1", show_default=True, help="Address to bind (loopback by default).")
@click.option("--sync/--realtime", "sync", default=True, show_default=True,
              help="Sync mode (wait for (syn) from every agent, run as fast as possible) or real time (50 Hz).")
@click.option("--free-run/--no-free-run", default=False, show_default=True,
              help="In sync mode, step even while no robot exists (the real server does).")
@click.option("--timestep", "substep_s", type=float, default=DEFAULT_TIMESTEP_S, show_default=True,
              help=f"MuJoCo step in s; must divide the {CYCLE_S} s cycle into whole steps ({CYCLE_S} s / N: "
                   "0.01, 0.005, 0.004, 0.0025, 0.002, 0.001, ...).")
@click.option("--seed", type=int, default=None,
              help="Seed for vision and beam noise.  [default: none: a fresh seed from the OS each run]")
@click.option("--vision-noise/--no-vision-noise", default=True, show_default=True,
              help="Noise on the See perceptor as the real server adds it (calibration error and polar "
                   "noise); --no-vision-noise gives exact values (the trainer's own stubs use it).")
@click.option("--vision/--no-vision", default=True, show_default=True,
              help="Send the See perceptor (every 3rd perception); --no-vision leaves it out (the trainer's own "
                   "stubs do: the walk never looks, and a trial's result is the same).")
@click.option("--beam-noise/--no-beam-noise", default=False, show_default=True,
              help="Upstream beam noise (0.05 m, 10 deg).")
@click.option("--own-half-beam", is_flag=True, default=False,
              help="Clamp beams to the own half (stock StartAnyFieldPosition false).")
@click.option("--referee/--no-referee", default=False, show_default=True,
              help="Basic automatic referee (half time, goals, ball out).")
@click.option("--render-dir", type=click.Path(file_okay=False), default=None,
              help="Write PNG frames of the run here (offscreen MuJoCo rendering; needs EGL or OSMesa).")
@click.option("--render-every", "render_every", type=click.IntRange(1), default=5, show_default=True,
              help="With --render-dir: one frame every N cycles (5 = 10 frames per simulated second).")
@click.option("--max-frame-bytes", type=click.IntRange(1), default=None,
              help=f"Largest frame accepted from a client, bytes.  [default: {DEFAULT_MAX_FRAME_BYTES} (4 MiB)]")
@click.option("--physics", "physics", multiple=True, metavar="KEY=VALUE",
              help="Override one physics setting of server_stub.physics.params.PhysicsParams (repeatable), "
                   "e.g. --physics impratio=0.5; for calibration studies.")
@click.option("--log-level", type=click.Choice(_LOG_LEVELS, case_sensitive=False), default="INFO",
              show_default=True, help="Logging level (stderr).")
def stub(agent_port: int, monitor_port: int, host: str, sync: bool, free_run: bool, substep_s: float,
         seed: int | None, vision_noise: bool, vision: bool, beam_noise: bool, own_half_beam: bool, referee: bool,
         render_dir: str | None, render_every: int, max_frame_bytes: int | None, physics: tuple[str, ...],
         log_level: str) -> None:
    """Run the MuJoCo stand-in for rcssserver3d 0.7.3 (agent and monitor protocols)."""
    logging.basicConfig(level=log_level.upper(), stream=sys.stderr,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    log = logging.getLogger("server_stub")
    extra = {} if max_frame_bytes is None else {"max_frame_bytes": max_frame_bytes}
    try:
        check_substep(substep_s, "--timestep")
        from server_stub.physics.params import parse_physics_overrides

        extra["physics"] = parse_physics_overrides(physics)
        config = StubConfig(host=host, agent_port=agent_port, monitor_port=monitor_port, sync=sync,
                            realtime=not sync, substep_s=substep_s, seed=seed, vision_noise=vision_noise, vision=vision,
                            beam_noise=beam_noise, start_any_field_position=not own_half_beam, referee=referee,
                            free_run=free_run, render_dir=render_dir, render_every_cycles=render_every,
                            log_level=log_level.upper(), **extra)
    except ValueError as exc:
        raise click.UsageError(str(exc)) from None
    if render_dir is not None:
        from server_stub.render import RenderUnavailable, choose_gl_backend

        try:
            backend = choose_gl_backend()
        except RenderUnavailable as exc:
            raise click.ClickException(f"--render-dir: {exc}") from None
        log.info("rendering a frame every %d cycles to %s (%s)", render_every, render_dir, backend)
    if agent_port != 0 and agent_port == monitor_port:
        raise click.UsageError(f"--agent-port and --monitor-port must differ (both {agent_port})")

    from server_stub.server import StubServer

    server = StubServer(config)
    try:
        server.bind()
    except OSError as exc:
        server.close()
        if exc.errno == errno.EADDRINUSE and isinstance(exc, PortBindError):
            which = "agent port" if exc.port == agent_port else "monitor port"
            click.echo(f"tfswalk stub: port in use: the {which} {exc.port} on {host} is taken ({exc.strerror}); "
                       f"give another with --{which.replace(' ', '-')}", err=True)
        elif exc.errno == errno.EADDRINUSE:
            click.echo(f"tfswalk stub: port in use: cannot bind agent port {agent_port} / monitor port "
                       f"{monitor_port} on {host} ({exc.strerror})", err=True)
        else:
            click.echo(f"tfswalk stub: cannot bind {host}:{agent_port}/{monitor_port}: {exc}", err=True)
        sys.exit(2)

    def _on_signal(signum: int, _frame: FrameType | None) -> None:
        log.info("signal %s: stopping", signal.Signals(signum).name)
        server.request_stop()

    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)
    click.echo(f"tfswalk stub listening: agents {host}:{server.agent_port}, monitor {host}:{server.monitor_port}")
    sys.stdout.flush()
    server.run()


def main() -> None:
    """Entry point of ``python -m server_stub``."""
    stub(prog_name="python -m server_stub")
