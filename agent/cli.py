"""``tfswalk`` command line: the agent, plus lazily loaded commands of the other packages.

``stub`` lives in ``server_stub.cli``, ``train``/``evaluate`` in ``trainer.commands.train_evaluate``,
``render`` in ``trainer.commands.render``; they are imported only when invoked (``agent`` has no
import-time dependency on them).
"""

from __future__ import annotations

import importlib
import logging
import os
import signal
import sys
import threading
from pathlib import Path
from types import FrameType
from typing import Any

import click

__all__ = ["LazyGroup", "check_output_file", "main"]

_log = logging.getLogger(__name__)

#: command name -> "module:attribute" of a click command.
LAZY_COMMANDS: dict[str, str] = {
    "stub": "server_stub.cli:stub",
    "train": "trainer.commands.train_evaluate:train",
    "evaluate": "trainer.commands.train_evaluate:evaluate",
    "render": "trainer.commands.render:render",
    "compare": "trainer.commands.compare:compare",
    "play": "trainer.commands.play:play",
}


class LazyGroup(click.Group):
    """A click group whose extra commands are imported by name only when used."""

    def __init__(self, *args: Any, lazy_commands: dict[str, str] | None = None, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.lazy_commands = dict(lazy_commands or {})

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(set(super().list_commands(ctx)) | set(self.lazy_commands))

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name in self.lazy_commands:
            return self._load(cmd_name)
        return super().get_command(ctx, cmd_name)

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        """Every command with its whole first sentence (click cuts them at ~45 characters)."""
        rows = []
        for name in self.list_commands(ctx):
            cmd = self.get_command(ctx, name)
            if cmd is not None and not cmd.hidden:
                rows.append((name, cmd.get_short_help_str(limit=300)))
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)

    def _load(self, cmd_name: str) -> click.Command:
        target = self.lazy_commands[cmd_name]
        module_name, _, attr = target.partition(":")
        try:
            module = importlib.import_module(module_name)
            command = getattr(module, attr)
        except (ImportError, AttributeError) as exc:
            return _unavailable(cmd_name, target, exc)
        if not isinstance(command, click.Command):
            return _unavailable(cmd_name, target, TypeError(f"{target} is not a click command"))
        return command


def _unavailable(cmd_name: str, target: str, exc: BaseException) -> click.Command:
    """A stand-in command that explains why ``cmd_name`` cannot run (shown in --help too)."""
    message = f"'{cmd_name}' is not available: cannot load {target} ({type(exc).__name__}: {exc})"

    @click.command(cmd_name, help=f"(unavailable) {message}",
                   context_settings={"ignore_unknown_options": True, "allow_extra_args": True})
    def _cmd() -> None:
        raise click.ClickException(message)

    return _cmd


_LOG_LEVELS = click.Choice(["DEBUG", "INFO", "WARNING", "ERROR"], case_sensitive=False)


def check_output_file(path: str | os.PathLike[str], option: str) -> None:
    """``click.BadParameter`` (exit 2) unless a file can be written at ``path``: its folder exists and is
    writable, and ``path`` is not a folder. Call before the work whose result goes there."""
    target = Path(path)
    folder = target.parent
    hint = f"'{option}'"
    if target.is_dir():
        raise click.BadParameter(f"{target} is a folder, not a file", param_hint=hint)
    if not folder.is_dir():
        raise click.BadParameter(f"the folder {folder} does not exist (create it first)", param_hint=hint)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise click.BadParameter(f"the folder {folder} is not writable", param_hint=hint)
    if target.exists() and not os.access(target, os.W_OK):
        raise click.BadParameter(f"{target} is not writable", param_hint=hint)


@click.group(cls=LazyGroup, lazy_commands=LAZY_COMMANDS, context_settings={"help_option_names": ["-h", "--help"]},
             epilog="A walk on the stub, in three terminals: `tfswalk stub`, then `tfswalk agent --behaviour walk "
                    "--gait gaits/starter.yaml --beam -5 0 0`, then `tfswalk play` (PlayOn). "
                    "`tfswalk COMMAND --help` shows the options of each command.")
@click.version_option(package_name="tfswalk", prog_name="tfswalk", message="%(prog)s %(version)s")
def main() -> None:
    """tfswalk: TFS walking for the rcssserver3d NAO (agent, MuJoCo stand-in server, GA trainer)."""


def check_gait_type(gait: Any, gait_path: str, robot_type: int | None, allow_other_type: bool) -> int:
    """The robot type to walk ``gait`` as: ``robot_type``, or the gait's own when None; a type other
    than the gait's is a one-line usage error unless ``allow_other_type`` (then a warning)."""
    from agent.gait.gait_file import other_type_problem

    if robot_type is None:
        return int(gait.robot_type)
    problem = other_type_problem(gait, robot_type, gait_path)
    if problem is not None:
        if not allow_other_type:
            raise click.UsageError(f"{problem} (--allow-other-type walks it anyway)")
        logging.getLogger(__name__).warning("%s: walked anyway (--allow-other-type)", problem)
    return robot_type


def _setup_logging(level: str) -> None:
    logging.basicConfig(level=getattr(logging, level.upper()), stream=sys.stderr,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")


def _build_behaviour(
    behaviour: str, robot_type: int, gait: str | None, sweep_joint: str | None, sweep_amplitude: float,
    sweep_period: float, allow_other_type: bool = False,
) -> Any:
    if behaviour == "stand":
        from agent.behaviours.stand import StandBehaviour

        return StandBehaviour(robot_type)
    if behaviour == "sweep":
        from agent.behaviours.sweep import SweepBehaviour

        if not sweep_joint:
            raise click.UsageError("--behaviour sweep needs --sweep-joint NAME (e.g. hj1, rlj3)")
        try:
            return SweepBehaviour(sweep_joint, sweep_amplitude, sweep_period, robot_type)
        except ValueError as exc:
            raise click.UsageError(str(exc)) from None
    # walk
    try:
        from agent.behaviours.walk import WalkBehaviour
        from agent.gait.gait_file import load_gait, shipped_gait_path
    except ImportError as exc:
        raise click.ClickException(f"the walk behaviour is not available: {exc}") from None
    if not gait:
        gait = str(shipped_gait_path(robot_type))
        if not Path(gait).is_file():
            raise click.UsageError(f"no gait is shipped for robot type {robot_type}: give --gait FILE.yaml")
        logging.getLogger(__name__).info("walking the shipped gait of type %d: %s", robot_type, gait)
    try:
        gait_file = load_gait(gait)
    except (OSError, ValueError) as exc:
        raise click.ClickException(f"cannot load gait {gait}: {exc}") from None
    check_gait_type(gait_file, gait, robot_type, allow_other_type)
    return WalkBehaviour(gait_file, robot_type=robot_type)


@main.command("agent")
@click.option("--host", default="127.0.0.1", show_default=True, help="Server address (agent port).")
@click.option("--port", type=click.IntRange(1, 65535), default=3100, show_default=True, help="Agent port.")
@click.option("--team", default="tfswalk", show_default=True,
              help="Team name (one token: no spaces or parentheses). First team to join plays left.")
@click.option("--unum", type=click.IntRange(0, 11), default=0, show_default=True,
              help="Uniform number 1-11; 0 lets the server assign one.")
@click.option("--type", "robot_type", type=click.IntRange(0, 4), default=0, show_default=True,
              help="Hetero robot type 0-4 (rsg/agent/nao/nao_hetero.rsg T).")
@click.option("--sync/--no-sync", default=True, show_default=True,
              help="Sync mode: end every frame with (syn) (the server waits for it each cycle).")
@click.option("--beam", nargs=3, type=float, default=None, metavar="X Y ROT",
              help="Beam to (X m, Y m) facing ROT deg in the team frame after init (BeforeKickOff only).")
@click.option("--behaviour", type=click.Choice(["stand", "sweep", "walk"]), default="stand", show_default=True,
              help="What to do: hold a standing pose, sweep one joint, or walk with --gait.")
@click.option("--gait", type=click.Path(dir_okay=False), default=None,
              help="Gait YAML for --behaviour walk.  [default: the shipped gait of --type (gaits/paper-ga.yaml "
                   "for type 0, gaits/typeN.yaml for type N)]")
@click.option("--allow-other-type", is_flag=True, default=False,
              help="Walk a --gait whose robot_type is not --type (refused otherwise).")
@click.option("--sweep-joint", default=None, help="Joint (perceptor name, e.g. hj1, rlj3) for --behaviour sweep.")
@click.option("--sweep-amplitude", type=float, default=30.0, show_default=True, help="Sweep amplitude, deg.")
@click.option("--sweep-period", type=click.FloatRange(min=0.0, min_open=True), default=4.0, show_default=True,
              help="Sweep period, s of sim time.")
@click.option("--record", type=click.Path(dir_okay=False, writable=True), default=None,
              help="Record the walk's target and measured joint angles to FILE (walk behaviour only).")
@click.option("--max-cycles", type=click.IntRange(min=1), default=None, help="Stop after N perceptions.")
@click.option("--connect-timeout", type=click.FloatRange(min=0.0), default=10.0, show_default=True,
              help="Seconds to keep retrying the connection.")
@click.option("--log-every", type=click.IntRange(min=0), default=0, show_default=True,
              help="Log a status line every N cycles (0 = never).")
@click.option("--log-level", type=_LOG_LEVELS, default="INFO", show_default=True, help="Logging level (stderr).")
def agent_command(
    host: str, port: int, team: str, unum: int, robot_type: int, sync: bool, beam: tuple[float, ...] | None,
    behaviour: str, gait: str | None, allow_other_type: bool, sweep_joint: str | None, sweep_amplitude: float,
    sweep_period: float, record: str | None, max_cycles: int | None, connect_timeout: float, log_every: int,
    log_level: str,
) -> None:
    """Run one NAO agent against an rcssserver3d (or the stub) until the server closes or Ctrl-C."""
    from agent.loop import AgentConfig, run_agent
    from agent.protocol.effectors import init_command
    from agent.protocol.errors import EffectorError

    _setup_logging(log_level)
    try:
        init_command(unum, team)
    except EffectorError as exc:
        raise click.BadParameter(str(exc), param_hint="--team") from None
    if record and behaviour != "walk":
        raise click.UsageError("--record needs --behaviour walk")
    if gait and behaviour != "walk":
        raise click.UsageError(f"--gait needs --behaviour walk (with --behaviour {behaviour} the gait is not used)")
    if allow_other_type and behaviour != "walk":
        raise click.UsageError("--allow-other-type needs --behaviour walk")
    chosen = _build_behaviour(behaviour, robot_type, gait, sweep_joint, sweep_amplitude, sweep_period,
                              allow_other_type)
    config = AgentConfig(host=host, port=port, team=team, unum=unum, robot_type=robot_type, sync=sync,
                         beam=tuple(beam) if beam else None,  # type: ignore[arg-type]
                         connect_timeout_s=connect_timeout, log_every_cycles=log_every)

    recorder: Any = None
    on_cycle = None
    if record:
        try:
            from agent.recording import TrajectoryRecorder
        except ImportError as exc:
            raise click.ClickException(f"recording is not available: {exc}") from None
        try:
            recorder = TrajectoryRecorder(record)
        except OSError as exc:
            raise click.ClickException(f"cannot open {record}: {exc}") from None

        def on_cycle(world: Any) -> None:
            if getattr(chosen, "last_targets_deg", None) is not None:
                recorder.record(world, chosen)

    stop = threading.Event()

    def _on_signal(signum: int, frame: FrameType | None) -> None:
        stop.set()

    previous = {s: signal.signal(s, _on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        result = run_agent(config, chosen, stop_event=stop, max_cycles=max_cycles, on_cycle=on_cycle)
    except (ConnectionError, TimeoutError) as exc:
        raise click.ClickException(str(exc)) from None
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        if recorder is not None:
            recorder.close()
    t = result.think
    click.echo(
        f"{result.exit_reason}: {result.cycles} cycles, parse errors {result.parse_errors}, "
        f"stale dropped {result.stale_dropped}, think median {t.median_us:.0f} us p99 {t.p99_us:.0f} us "
        f"max {t.max_us:.0f} us",
        err=True,
    )
    if not result.clean:
        raise click.ClickException(f"{result.exit_reason} {result.detail}".strip())


@main.command("plot-trajectory")
@click.argument("file", type=click.Path(exists=True, dir_okay=False))
@click.option("--out", type=click.Path(dir_okay=False, writable=True), required=True, help="PNG to write.")
@click.option("--from", "t_from_s", type=float, default=None, metavar="SECONDS",
              help="Start of the plotted window, s since the walk began (negative: include the stand before "
                   "it).  [default: the walk's start]")
@click.option("--to", "t_to_s", type=float, default=None, metavar="SECONDS",
              help="End of the plotted window, s since the walk began.  [default: the walk's end]")
@click.option("--whole", is_flag=True, default=False,
              help="Plot every recorded row (standing included); --from/--to then count from the first row.")
def plot_trajectory_command(file: str, out: str, t_from_s: float | None, t_to_s: float | None, whole: bool) -> None:
    """Plot a recording of `tfswalk agent --record FILE`: targets vs measured angles, like the paper's Figure 4.

    Only the walk is drawn and measured unless --whole or --from/--to say otherwise.
    """
    if t_from_s is not None and t_to_s is not None and t_to_s <= t_from_s:
        raise click.BadParameter(f"--to {t_to_s:g} must be after --from {t_from_s:g}", param_hint="'--to'")
    check_output_file(out, "--out")
    try:
        from agent.plotting import plot_trajectory
    except ImportError as exc:
        raise click.ClickException(f"plotting is not available: {exc}") from None
    try:
        errors = plot_trajectory(file, out, walk_only=not whole, t_from_s=t_from_s, t_to_s=t_to_s)
    except ValueError as exc:
        raise click.ClickException(f"cannot plot {file}: {exc}") from None
    except OSError as exc:
        name = str(getattr(exc, "filename", None) or "")
        if name and Path(name).resolve() == Path(out).resolve():
            raise click.ClickException(f"cannot write --out {out}: {exc.strerror or exc}") from None
        raise click.ClickException(f"cannot read {file}: {exc.strerror or exc}") from None
    except RuntimeError as exc:  # matplotlib missing
        raise click.ClickException(str(exc)) from None
    for joint in ("llj3", "llj4"):
        e = errors.get(joint)
        if e is not None:
            click.echo(f"{joint}: RMS {e.lagged_deg:.2f} deg at a lag of {e.lag_cycles} cycles, "
                       f"{e.raw_deg:.2f} deg without the lag", err=True)
    click.echo(f"wrote {out}", err=True)


if __name__ == "__main__":  # pragma: no cover
    main()
