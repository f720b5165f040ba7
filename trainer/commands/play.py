"""``tfswalk play``: a small trainer over the monitor port: place robots, then set the play mode.

A server (the stub or rcssserver3d) starts in ``BeforeKickOff``, where a walking agent only
stands; on a real game a referee or a monitor starts play. Against a running server::

    tfswalk play                                   # PlayOn: the walkers start
    tfswalk play --place 1 Left -5 0 0             # BeforeKickOff, move Left 1 to (-5, 0) facing +x,
                                                   # let it settle 1 s, then PlayOn
    tfswalk play --mode BeforeKickOff              # stop play (the walk agents stand again)

``HEADING_DEG`` is the heading in the field frame: 0 faces +x (towards the right goal),
counter-clockwise positive (the trainer ``move`` ROT is HEADING_DEG - 90). Each step is checked
on the monitor stream (the pose read back, the play mode reported), so a command the server
ignored is an error, not a silent no-op. A sync-mode server (the stub's default, and the
trainer's real-server setting) runs its cycles only while every connected agent answers, so
start the agent first.
"""

from __future__ import annotations

import logging
import sys

import click

__all__ = ["PLACE_Z_M", "play"]

#: Torso height of a placed type-0 robot, m (the trainer's value: a standing NAO drops a few cm and
#: stands); ``--robot-type`` raises it by the type's longer legs (``agent.robot_types.place_height_m``).
PLACE_Z_M = 0.4

#: ``--mode`` value that leaves the play mode as it is.
KEEP = "keep"


@click.command("play", context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--host", default="127.0.0.1", show_default=True, help="Server address (monitor port).")
@click.option("--monitor-port", type=click.IntRange(1, 65535), default=3200, show_default=True,
              help="Monitor port of the server (tfswalk stub --monitor-port; rcssserver3d: 3200).")
@click.option("--mode", default="PlayOn", show_default=True,
              help="Play mode to set at the end (a name of the server's list, e.g. PlayOn, BeforeKickOff, "
                   f"KickOff_Left), or '{KEEP}' to leave it.")
@click.option("--place", "places", multiple=True, type=(int, str, float, float, float),
              metavar="UNUM TEAM X Y HEADING_DEG",
              help="Before the play mode: move robot UNUM of TEAM (Left/Right) to field (X m, Y m) facing "
                   "HEADING_DEG (0 = +x, towards the right goal); repeatable. Sets BeforeKickOff first.")
@click.option("--settle", "settle_s", type=click.FloatRange(0.0, 60.0), default=1.0, show_default=True,
              help="With --place: seconds of sim time the placed robots stand before the play mode is set.")
@click.option("--robot-type", "robot_type", type=click.IntRange(0, 4), default=0, show_default=True,
              help="NAO hetero type of the --place robots: types 1 and 3 are placed higher (longer legs).")
@click.option("--timeout", "timeout_s", type=click.FloatRange(0.1, 600.0), default=10.0, show_default=True,
              help="Seconds to wait for the connection and for each confirmation.")
@click.option("--log-level", type=click.Choice(["DEBUG", "INFO", "WARNING", "ERROR"], case_sensitive=False),
              default="WARNING", show_default=True, help="Logging level (stderr).")
def play(host: str, monitor_port: int, mode: str, places: tuple[tuple[int, str, float, float, float], ...],
         settle_s: float, robot_type: int, timeout_s: float, log_level: str) -> None:
    """Start play (and place robots) on a running stub or rcssserver3d, over its monitor port."""
    logging.basicConfig(level=log_level.upper(), stream=sys.stderr,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    from agent.protocol.scene_graph.snapshot import MONITOR_FRAME_S
    from agent.protocol.trainer_commands import (
        TrainerCommandError,
        agent_move_command,
        heading_to_move_rot,
        normalize_team,
        play_mode_command,
    )
    from agent.robot_types import place_height_m
    from trainer.engines.monitor_client import MonitorClient, MonitorConnectError, WaitTimeout

    place_z_m = place_height_m(robot_type)

    moves: list[tuple[int, str, float, float, float]] = []
    for unum, team, x, y, heading in places:
        try:
            side = normalize_team(team)
            agent_move_command(unum, side, x, y, place_z_m, heading_to_move_rot(heading))
        except TrainerCommandError as exc:
            raise click.BadParameter(str(exc), param_hint="'--place'") from None
        moves.append((unum, side, x, y, heading))
    frames = max(1, round(timeout_s / MONITOR_FRAME_S))
    where = f"{host}:{monitor_port}"
    try:
        client = MonitorClient(host, monitor_port, timeout_s=timeout_s)
    except MonitorConnectError as exc:
        raise click.ClickException(str(exc)) from None
    try:
        try:
            snap = client.wait_frame(timeout_s)
        except TimeoutError:
            raise click.ClickException(
                f"no monitor frame from {where} within {timeout_s:g} s: the server is not running its cycles "
                "(a sync-mode server, the stub's default, steps only while its agents answer: start the agent "
                "first)") from None
        known = client.play_modes
        if mode != KEEP and mode not in known:
            raise click.BadParameter(f"{mode!r} is not a play mode of this server (known: {', '.join(known)}, "
                                     f"or '{KEEP}')", param_hint="'--mode'")
        if moves:
            missing = [(u, s) for u, s, *_ in moves if (s, u) not in snap.agents]
            if missing:
                try:  # a robot that has just joined may not be in the first frame yet
                    client.wait_until(lambda sn: all((s, u) in sn.agents for u, s in missing), frames, timeout_s,
                                      include_latest=True)
                except WaitTimeout as exc:
                    present = sorted((exc.last or snap).agents)
                    on_field = ", ".join(f"{s} {u}" for s, u in present) or "none"
                    absent = ", ".join(f"{s} {u}" for u, s in missing)
                    raise click.ClickException(f"no robot {absent} on the field of {where} (robots there: "
                                               f"{on_field})") from None
            client.send_command(play_mode_command("BeforeKickOff", known))
            for unum, side, x, y, heading in moves:
                try:
                    client.place_agent(unum, side, x, y, place_z_m, heading, timeout_frames=min(frames, 50))
                except WaitTimeout:
                    raise click.ClickException(f"{side} {unum}: the server did not confirm the move to "
                                               f"({x:g}, {y:g}) heading {heading:g} deg") from None
                click.echo(f"placed {side} {unum} at ({x:.2f}, {y:.2f}) m heading {heading:g} deg")
            seen, settle_frames = 0, round(settle_s / MONITOR_FRAME_S)
            while seen < settle_frames:  # sim time, counted in monitor frames
                got = client.poll(timeout_s)
                if not got:
                    raise click.ClickException(f"the server at {where} stopped sending frames while the robots "
                                               "settled")
                seen += got
        if mode == KEEP:
            return
        client.send_command(play_mode_command(mode, known))
        try:
            snap = client.wait_play_mode(mode, timeout_frames=frames, timeout_s=timeout_s)
        except WaitTimeout as exc:
            last = exc.last.play_mode if exc.last is not None else "unknown"
            raise click.ClickException(f"the server at {where} did not switch to {mode} within {timeout_s:g} s "
                                       f"(play mode {last})") from None
        click.echo(f"play mode {mode} on {where} (game time {snap.game_time_s:.2f} s)")
    except ConnectionError as exc:
        raise click.ClickException(f"lost the monitor connection to {where}: {exc}") from None
    finally:
        client.close()
