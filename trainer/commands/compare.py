"""``tfswalk compare``: the sim-vs-real instrument from the command line."""

from __future__ import annotations

import dataclasses
import json
import logging
import sys
from pathlib import Path

import click

from trainer.instruments.controllers import CONTROLLERS
from trainer.trials.trial_spec import TRIALS
from trainer.workers.worker_spec import DEFAULT_ENGINE, ENGINES

_SERVER_HELP = ("stub (the trainer's own stub; stub:--opt=value,... passes tfswalk stub options), real (a local "
                "rcssserver3d started here: --rcssserver3d, $RCSSSERVER3D or PATH) or HOST:AGENTPORT:MONITORPORT.")


@click.command("compare")
@click.argument("gait_sets", nargs=-1, type=click.Path(exists=True, dir_okay=False), metavar="SET.yaml...")
@click.option("--a", "side_a", default="real", show_default=True, help="First server: " + _SERVER_HELP)
@click.option("--b", "side_b", default="stub", show_default=True, help="Second server (same choices).")
@click.option("--trial", type=click.Choice(sorted(TRIALS)), default="paper", show_default=True)
@click.option("--trial-duration", "trial_duration_s", type=click.FloatRange(0.1), default=20.0, show_default=True,
              help="Trial length, s.")
@click.option("--repeats", type=click.IntRange(1), default=1, show_default=True,
              help="Trials per gait from jittered starts (±5 mm, ±0.5 deg; the first unjittered).")
@click.option("--seed", type=int, default=1, show_default=True, help="Seed of the start jitter.")
@click.option("--probes/--no-probes", default=False, show_default=True,
              help="Also run the low-level response probes on both servers.")
@click.option("--rcssserver3d", "rcssserver3d", type=click.Path(exists=True, dir_okay=False),
              help="The rcssserver3d executable for 'real' (default: $RCSSSERVER3D, else PATH).")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="runs/compare", show_default=True,
              help="Folder for the tables (.md), the data (.json) and the plots (.png).")
@click.option("--robot-type", "robot_type", type=click.IntRange(0, 4), default=0, show_default=True,
              help="NAO hetero type walked (gaits and probes) on both servers.")
@click.option("--controller", "controllers", multiple=True, type=click.Choice(list(CONTROLLERS)),
              help="Walk the gaits with this agent controller (repeatable, each reported apart; default: the "
                   "set's own template, the open-loop starter unless it names one): " + ", ".join(CONTROLLERS) + ".")
@click.option("--sequential", is_flag=True, help="Run the two servers one after the other (default: at once).")
@click.option("--engine", type=click.Choice(list(ENGINES)), default=DEFAULT_ENGINE, show_default=True,
              help="How a stub side's trials run: in worker processes on all cores (the same results bit for bit) "
                   "or on one stub server process over TCP.")
@click.option("--log-level", default="WARNING", show_default=True, help="Logging threshold.",
              type=click.Choice(["DEBUG", "INFO", "WARNING", "ERROR"], case_sensitive=False))
def compare(gait_sets: tuple[str, ...], side_a: str, side_b: str, trial: str, trial_duration_s: float, repeats: int,
            seed: int, probes: bool, rcssserver3d: str | None, out_dir: str, robot_type: int,
            controllers: tuple[str, ...], sequential: bool, engine: str, log_level: str) -> None:
    """Walk gait sets (and probes) on two servers with the same agent and trial; print how they agree.

    Per gait set: a Markdown table (per gait: fitness, falls, speed on both) ending in the summary
    (Spearman rank correlation of fitness, fall agreement, speed difference of the gaits that walk
    on both), the data as JSON and a scatter plot, in --out.
    """
    logging.basicConfig(level=log_level.upper(), format="%(levelname)s %(name)s: %(message)s")
    from trainer.engines.rcssserver3d import Rcssserver3dError
    from trainer.instruments.compare import SideSpec, parse_side, plot_comparison, run_both, save_comparison, table_text
    from trainer.instruments.controllers import controller_template
    from trainer.instruments.gait_set import GaitSetError, load_gait_set
    from trainer.runs.report import ProgressGroup
    from trainer.workers.trial_batch import TrialFailed

    if not gait_sets and not probes:
        raise click.UsageError("give at least one gait set (SET.yaml) or --probes")
    for side, opt in ((side_a, "--a"), (side_b, "--b")):
        try:
            parse_side(side)
        except ValueError as exc:
            raise click.BadParameter(str(exc), param_hint=opt) from None
    try:
        sets = [load_gait_set(p) for p in gait_sets]
    except GaitSetError as exc:
        raise click.ClickException(str(exc)) from None
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    specs = [SideSpec(server=s, trial=trial, trial_duration_s=trial_duration_s, repeats=repeats, seed=seed,
                      rcssserver3d=rcssserver3d, engine=engine, robot_type=robot_type) for s in (side_a, side_b)]
    try:
        for controller in controllers or (None,):
            template = {} if controller is None else controller_template(controller)
            sa, sb = (dataclasses.replace(sp, template=template) for sp in specs)
            tag = "" if controller is None else f"-{controller}"
            what = f"robot type {robot_type}, controller {controller or 'set template'}"
            for gs in sets:
                n = len(gs.gaits) * repeats
                progress = ProgressGroup([(f"{gs.name}{tag}: {side_a}", n), (side_b, n)], sys.stderr)
                ra, rb = run_both(sa, sb, gs, parallel=not sequential, on_trial=progress.update)
                progress.finish()
                stem = out / f"{gs.name}{tag}"
                text = table_text(side_a, side_b, ra, rb)
                heading = f"# {gs.name}: {side_a} vs {side_b}, {what}"
                Path(f"{stem}.md").write_text(f"{heading}\n\n{text}\n", encoding="utf-8")
                save_comparison(f"{stem}.json", sa, sb, gs, ra, rb)
                try:
                    plot_comparison(f"{stem}.png", side_a, side_b, ra, rb)
                except ImportError:
                    click.echo("(no plot: matplotlib is not installed; pip install 'tfswalk[plot]')", err=True)
                click.echo(f"## {gs.name} ({what})\n{text}\n")
        if probes:
            from trainer.instruments.probes import probe_table_text, run_probes_both

            pa, pb = run_probes_both(specs[0], specs[1], parallel=not sequential)
            text = probe_table_text(side_a, side_b, pa, pb)
            (out / "probes.md").write_text(f"# probes: {side_a} vs {side_b}, robot type {robot_type}\n\n{text}\n",
                                           encoding="utf-8")
            (out / "probes.json").write_text(json.dumps({"a": pa, "b": pb}, indent=1), encoding="utf-8")
            click.echo(f"## probes\n{text}")
    except Rcssserver3dError as exc:
        raise click.ClickException(str(exc)) from None
    except (ConnectionError, TimeoutError, TrialFailed) as exc:
        raise click.ClickException(f"a trial failed: {exc}") from None
