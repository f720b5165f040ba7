"""``tfswalk train`` and ``tfswalk evaluate``."""

from __future__ import annotations

import json
import logging
import shlex
import signal
import sys
from pathlib import Path
from typing import Any

import click
import yaml

from trainer.optimisers.registry import OPTIMIZER_NAMES
from trainer.runs.config import DEFAULT_RESTARTS
from trainer.trials.trial_spec import TRIALS
from trainer.workers.worker_spec import DEFAULT_ENGINE, ENGINES


def _load_config_file(path: str | None) -> dict[str, Any]:
    if path is None:
        return {}
    try:
        data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise click.BadParameter(f"cannot read {path}: {exc}", param_hint="--config") from exc
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise click.BadParameter(f"{path} must hold a mapping of settings", param_hint="--config")
    return data


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _check_stub_physics(items: tuple[str, ...]) -> list[str]:
    """``--stub-physics`` items checked (``click.BadParameter`` naming the bad one)."""
    from server_stub.physics.params import parse_physics_overrides

    try:
        parse_physics_overrides(items)
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="'--stub-physics'") from None
    return [i.strip() for i in items]


def _check_servers(servers: tuple[str, ...]) -> list[str]:
    from trainer.workers.worker import ServerAddress

    out = []
    for s in servers:
        try:
            out.append(str(ServerAddress.parse(s)))
        except ValueError as exc:
            raise click.BadParameter(str(exc), param_hint="--server") from exc
    return out


@click.command("train")
@click.option("--config", "config_path", type=click.Path(dir_okay=False), help="YAML file of training settings "
              "(keys as TrainConfig: generations, population, seed, trial, repeats, ...); options override it.")
@click.option("--generations", type=click.IntRange(1), help="Generations of the optimiser.  [default: 28, the paper's]")
@click.option("--population", type=click.IntRange(2), help="Individuals per generation.  [default: 100, the paper's]")
@click.option("--workers", type=click.IntRange(1), help="Workers walking trials on own stubs (default: one per core).")
@click.option("--server", "servers", multiple=True, metavar="HOST:AGENTPORT:MONITORPORT",
              help="Use a running rcssserver3d (sync mode, real time off) instead of stubs; repeatable.")
@click.option("--real-servers", "real_servers", type=click.IntRange(1), metavar="N",
              help="Start N local rcssserver3d servers (sync mode, real time off, trial rules) instead of stubs.")
@click.option("--rcssserver3d", "rcssserver3d", type=click.Path(exists=True, dir_okay=False), metavar="PATH",
              help="The rcssserver3d executable for --real-servers.  [default: $RCSSSERVER3D, else PATH]")
@click.option("--seed", type=int, help="Seed of the optimiser and the start jitter.  [default: 1]")
@click.option("--restarts", type=click.IntRange(1), help="Independent runs of the optimiser (seeds --seed, --seed + 1, "
              "...), each in OUT/seed-S; the best one's gait is kept (fewest falls in its final re-evaluation, then "
              f"the best mean).  [default: {DEFAULT_RESTARTS} on the own stubs, 1 on servers]")
@click.option("--robot-type", "robot_type", type=click.IntRange(0, 4),
              help="NAO hetero type 0-4 to train (robot_type in --config; best.yaml records it).  [default: 0]")
@click.option("--optimizer", type=click.Choice(OPTIMIZER_NAMES),
              help="ga: the paper's genetic algorithm; cmaes: CMA-ES (the cma package) on the genes scaled to "
                   "[0, 1] over Table I, sigma0 0.3, population --population.  [default: ga]")
@click.option("--repeats", type=click.IntRange(1), help="Trials per individual from jittered starts.  [default: 1]")
@click.option("--trial", type=click.Choice(sorted(TRIALS)), help=f"paper: {TRIALS['paper'].duration_s:g} s walk, "
              f"fitness x-0.5|y|; run: the league's {TRIALS['run'].duration_s:g} s run challenge.  [default: paper]")
@click.option("--trial-duration", "trial_duration_s", type=click.FloatRange(0.1),
              help=f"Override the trial length, s.  [default: the trial's own: {TRIALS['paper'].duration_s:g} s "
                   f"paper, {TRIALS['run'].duration_s:g} s run]")
@click.option("--template", type=click.Path(exists=True, dir_okay=False),
              help="Gait YAML whose posture, PD gains and ramp the genes are combined with.  "
                   "[default: agent/gait/starter.yaml, the paper's open-loop gait; agent/gait/train-template.yaml "
                   "adds the gyro heading hold]")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="runs/train", show_default=True,
              help="Results folder (must be new or empty).")
@click.option("--resume", "resume_dir", type=click.Path(exists=True, file_okay=False),
              help="Continue a killed run in this folder (its stored settings, back end and template win; "
                   "a finished run only prints its report).")
@click.option("--override-backend", "override_backend", is_flag=True,
              help="With --resume: go on on the back end this command names (--real-servers, --server, "
                   "--workers, --engine; none: own stubs) instead of the run's; the report says where each "
                   "generation ran.")
@click.option("--final-repeats", type=click.IntRange(1),
              help="Trials of each final candidate at the end.  [default: 10]")
@click.option("--final-candidates", type=click.IntRange(1),
              help="Gaits re-walked at the end (the optimiser's best and the best others of the last generation); "
                   "best.yaml is the one with the fewest falls over their --final-repeats starts, then the best "
                   "mean (1: the optimiser's best).  "
                   "[default: 10]")
@click.option("--stub-timestep", "stub_timestep_s", type=float, metavar="S",
              help="MuJoCo step of the own stubs, s (finer steps walk gaits faster than the real server: docs/"
                   "calibration.md).  [default: 0.02, one step per cycle as the real server]")
@click.option("--stub-physics", "stub_physics", multiple=True, metavar="K=V",
              help="A physics setting of the own stubs (PhysicsParams, as tfswalk stub --physics), e.g. "
                   "contact_law=mujoco (the calibrated model alone); repeatable; the settings given replace the "
                   "default.  [default: contact_law=ode, ODE's contact law on the calibrated model's rows]")
@click.option("--engine", type=click.Choice(list(ENGINES)),
              help="How the own stubs' trials run: inprocess (in each worker process, the same results bit for "
                   "bit, faster) or socket (a stub server process per worker, over TCP).  [default: inprocess]")
@click.option("--physics-variant", "physics_variants", multiple=True, metavar='"K=V;K=V"',
              help="Robust training: also walk every trial under this stub physics variant (PhysicsParams "
                   "settings, as tfswalk stub --physics) and score the mean; repeatable.  [default: none]")
@click.option("--backend", type=click.Choice(["local", "dask"]), default=None,
              help="Where trials run: local worker processes (default) or a Dask cluster (needs "
              "pip install 'tfswalk[cluster]'; without --cluster a local Dask cluster of --workers workers).")
@click.option("--cluster", "cluster_address", metavar="ADDRESS",
              help="Dask scheduler to run the trials on, e.g. tcp://host:8786 (implies --backend dask).")
@click.option("--log-level", default="WARNING", show_default=True, help="Logging level (stderr).",
              type=click.Choice(["DEBUG", "INFO", "WARNING", "ERROR"], case_sensitive=False))
def train(config_path: str | None, generations: int | None, population: int | None, workers: int | None,
          servers: tuple[str, ...], real_servers: int | None, rcssserver3d: str | None, seed: int | None,
          restarts: int | None,
          robot_type: int | None, optimizer: str | None, repeats: int | None, trial: str | None,
          trial_duration_s: float | None, template: str | None, out_dir: str, resume_dir: str | None,
          override_backend: bool,
          final_repeats: int | None, final_candidates: int | None, stub_timestep_s: float | None,
          stub_physics: tuple[str, ...], engine: str | None, physics_variants: tuple[str, ...],
          backend: str | None, cluster_address: str | None, log_level: str) -> None:
    """Run the paper's GA: N generations of TFS gaits walked on stub servers (or given rcssserver3d servers).

    Without options these are three runs of the paper's GA (seeds 1-3, --restarts 1 for one): 28
    generations of 100, 77 s trials, one worker per core walking the trainer's own stubs in process;
    the best run's gait is kept. Results (per run evaluations.jsonl, checkpoint.json, final_candidates.json;
    best.yaml, fitness.png, report.txt) go to --out; kill it any time and continue with --resume.
    --optimizer cmaes trains with CMA-ES instead of the GA on the same budget (generations x
    population); --physics-variant adds robustness trials.
    """
    from trainer.workers.worker import LOG_FORMAT

    logging.basicConfig(level=log_level.upper(), format=LOG_FORMAT)
    from trainer.engines.rcssserver3d import Rcssserver3dError
    from trainer.runs.checkpoint import ResultsDirError
    from trainer.runs.config import TrainConfig
    from trainer.runs.restarts import train as run_training
    from trainer.workers.cluster import ClusterError
    from trainer.workers.pool import NoServerLeft

    settings = _load_config_file(config_path)
    overrides = {"generations": generations, "population": population, "workers": workers, "seed": seed,
                 "restarts": restarts,
                 "optimizer": optimizer, "repeats": repeats, "trial": trial, "trial_duration_s": trial_duration_s,
                 "template": template, "final_repeats": final_repeats, "final_candidates": final_candidates,
                 "stub_timestep_s": stub_timestep_s, "engine": engine, "robot_type": robot_type}
    settings.update({k: v for k, v in overrides.items() if v is not None})
    if physics_variants:
        settings["physics_variants"] = list(physics_variants)
    if stub_physics:
        settings["stub_physics"] = _check_stub_physics(stub_physics)
    if servers:
        settings["servers"] = _check_servers(servers)
    if real_servers is not None and settings.get("physics_variants"):
        raise click.UsageError("--physics-variant varies the trainer's own stubs: it cannot go with --real-servers")
    if real_servers is not None and servers:
        raise click.UsageError("--real-servers starts its own servers: it cannot go with --server")
    if real_servers is not None and settings.get("stub_timestep_s") is not None:
        raise click.UsageError("--stub-timestep sets the trainer's own stubs: it cannot go with --real-servers")
    if real_servers is not None and settings.get("stub_physics"):
        raise click.UsageError("--stub-physics sets the trainer's own stubs: it cannot go with --real-servers")
    if override_backend and resume_dir is None:
        raise click.UsageError("--override-backend changes the back end of a resumed run: it needs --resume")
    if real_servers is not None:
        settings["real_servers"] = real_servers
    if real_servers is not None or rcssserver3d is not None:
        settings["rcssserver3d"] = str(_find_install(rcssserver3d).executable)
    if stub_timestep_s is not None:
        from server_stub.config import check_substep

        try:
            check_substep(stub_timestep_s, "--stub-timestep")
        except ValueError as exc:
            raise click.BadParameter(str(exc).removeprefix("--stub-timestep "), param_hint="'--stub-timestep'") \
                from None
    given = set(settings)  # what the command line and --config asked for (a resume compares only these)
    if isinstance(settings.get("template"), str):
        settings["template"] = str(Path(settings["template"]).resolve())  # config.yaml works from any folder
    try:
        cfg = TrainConfig.from_dict(settings)
        cfg.ga_config()
    except (TypeError, ValueError) as exc:
        raise click.UsageError(f"bad training settings: {exc}") from None
    if resume_dir is None:
        _check_template(cfg)
    if cluster_address is not None and backend == "local":
        raise click.UsageError("--cluster runs the trials on Dask: it cannot go with --backend local")
    backend = "dask" if cluster_address is not None else (backend or "local")
    if backend == "dask" and (cfg.servers or real_servers):
        raise click.UsageError("--server and --real-servers need the local back end "
                               "(Dask workers start their own stubs)")
    target = resume_dir or out_dir
    signal.signal(signal.SIGTERM, _interrupt)  # SIGTERM like Ctrl-C: the pool stops its workers and servers
    resume_command = f"tfswalk train --resume {shlex.quote(target)}"
    try:
        summary = run_training(cfg, target, resume=resume_dir is not None, backend=backend,
                               cluster_address=cluster_address, given=given, override_backend=override_backend)
    except (ResultsDirError, ClusterError, Rcssserver3dError) as exc:
        raise click.ClickException(str(exc)) from None
    except NoServerLeft as exc:
        raise click.ClickException(f"{exc}the run stopped; once its servers run again continue with  "
                                   f"{resume_command}  (or move it: --override-backend)") from None
    except KeyboardInterrupt:
        click.echo(f"\ninterrupted: continue with  {resume_command}", err=True)
        sys.exit(130)
    if summary.get("finished_before"):
        click.echo(f"{target}: the run is finished ({summary.get('generations_done')} generations); "
                   "nothing to resume. Its report:", err=True)
    click.echo((Path(target) / "report.txt").read_text(encoding="utf-8"))
    click.echo(f"best gait: {Path(target) / 'best.yaml'}")
    if summary.get("speed_m_s") is not None:
        click.echo(json.dumps({k: summary[k] for k in ("speed_m_s", "distance_m", "deviation_m", "final_falls")}))


def _find_install(executable: str | None) -> Any:
    """The rcssserver3d install (``trainer.engines.rcssserver3d.find_rcssserver3d``), or a one-line error."""
    from trainer.engines.rcssserver3d import Rcssserver3dError, find_rcssserver3d

    try:
        return find_rcssserver3d(executable)
    except Rcssserver3dError as exc:
        raise click.ClickException(str(exc)) from None


def _check_template(cfg: Any) -> None:
    """A bad template is refused before anything is made (no half-made results folder)."""
    from trainer.runs.config import load_template

    try:
        load_template(cfg)
    except (OSError, ValueError) as exc:
        raise click.BadParameter(str(exc), param_hint="'--template'") from None


@click.command("evaluate")
@click.argument("gait_path", type=click.Path(exists=True, dir_okay=False), metavar="GAIT.yaml")
@click.option("--trial", type=click.Choice(sorted(TRIALS)), default="paper", show_default=True)
@click.option("--trial-duration", "trial_duration_s", type=click.FloatRange(0.1), help="Override the trial length, s.")
@click.option("--server", metavar="HOST:AGENTPORT:MONITORPORT", help="A running rcssserver3d (default: start a stub).")
@click.option("--real-server", "real_server", is_flag=True,
              help="Start a local rcssserver3d (sync mode, real time off, trial rules) instead of a stub.")
@click.option("--rcssserver3d", "rcssserver3d", type=click.Path(exists=True, dir_okay=False), metavar="PATH",
              help="The rcssserver3d executable for --real-server.  [default: $RCSSSERVER3D, else PATH]")
@click.option("--repeats", type=click.IntRange(1), default=1, show_default=True,
              help="Trials from jittered starts (±5 mm, ±0.5 deg); the first is unjittered.")
@click.option("--seed", type=int, default=1, show_default=True, help="Seed of the start jitter.")
@click.option("--stub-timestep", "stub_timestep_s", type=float, metavar="S",
              help="MuJoCo step of the own stub, s.  [default: 0.02]")
@click.option("--stub-physics", "stub_physics", multiple=True, metavar="K=V",
              help="A physics setting of the own stub (as tfswalk stub --physics); repeatable.")
@click.option("--robot-type", "robot_type", type=click.IntRange(0, 4),
              help="NAO hetero type to walk.  [default: the gait's robot_type; 0 for a file without one]")
@click.option("--allow-other-type", is_flag=True, help="Walk a gait whose robot_type is not --robot-type.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object per trial.")
@click.option("--record", "record_path", type=click.Path(dir_okay=False),
              help="Record the first trial's target and measured leg angles (CSV) for tfswalk plot-trajectory "
                   "(the trials then walk one after the other over sockets).")
@click.option("--workers", type=click.IntRange(1), help="Processes walking the own stub's trials.  "
              "[default: one per core; a server takes one trial at a time]")
@click.option("--engine", type=click.Choice(list(ENGINES)), default=DEFAULT_ENGINE, show_default=True,
              help="How the own stub's trials run: in the worker processes (the same results bit for bit, faster) "
                   "or on stub server processes over TCP.")
@click.option("--log-level", default="WARNING", show_default=True, help="Logging level (stderr).",
              type=click.Choice(["DEBUG", "INFO", "WARNING", "ERROR"], case_sensitive=False))
def evaluate(gait_path: str, trial: str, trial_duration_s: float | None, server: str | None, real_server: bool,
             rcssserver3d: str | None, repeats: int,
             seed: int, stub_timestep_s: float | None, stub_physics: tuple[str, ...], robot_type: int | None,
             allow_other_type: bool, as_json: bool, record_path: str | None, workers: int | None, engine: str,
             log_level: str) -> None:
    """Walk one gait: prints distance, speed, deviation and fall time per trial."""
    from trainer.workers.worker import LOG_FORMAT

    logging.basicConfig(level=log_level.upper(), format=LOG_FORMAT)
    from agent.cli import check_gait_type, check_output_file
    from agent.gait.gait_file import GaitFileError, gait_to_dict, load_gait
    from server_stub.config import check_substep
    from trainer.engines.rcssserver3d import Rcssserver3dError
    from trainer.engines.session import ServerSettingsError, TrialSession
    from trainer.runs.config import jitter_for, stub_settings
    from trainer.trials.trial_spec import trial_by_name
    from trainer.workers.worker import ServerAddress, WorkerSpec

    try:
        gait = load_gait(gait_path)
    except GaitFileError as exc:
        raise click.ClickException(str(exc)) from None
    robot_type = check_gait_type(gait, gait_path, robot_type, allow_other_type)
    if record_path is not None:
        check_output_file(record_path, "--record")  # before any trial is walked
    spec_trial = trial_by_name(trial)
    if trial_duration_s is not None:
        spec_trial = spec_trial.with_duration(trial_duration_s)
    address = _check_servers((server,))[0] if server else None
    if real_server and address:
        raise click.UsageError("--real-server starts its own server: it cannot go with --server")
    if stub_timestep_s is not None:
        if address or real_server:
            raise click.UsageError("--stub-timestep sets the trainer's own stub: it cannot go with servers (--server)")
        try:
            check_substep(stub_timestep_s, "--stub-timestep")
        except ValueError as exc:
            raise click.UsageError(str(exc)) from exc
    if stub_physics and (address or real_server):
        raise click.UsageError("--stub-physics sets the trainer's own stub: it cannot go with servers")
    physics = _check_stub_physics(stub_physics)
    executable = str(_find_install(rcssserver3d).executable) if real_server else None
    spec = WorkerSpec(trial=spec_trial, gait_template=gait_to_dict(gait),
                      server=ServerAddress.parse(address) if address else None,
                      stub=stub_settings(stub_timestep_s, physics), rcssserver3d=executable, engine=engine,
                      robot_type=robot_type)
    if record_path is None and spec.server is None and spec.rcssserver3d is None:  # the own stub: on all cores
        jitters = [jitter_for(seed, 0, 0, r, 5.0, 0.5) for r in range(repeats)]
        rows: list[Any] = []
        try:
            _evaluate_batch(spec, gait.genes, jitters, workers, as_json, rows)
        except KeyboardInterrupt:
            _echo_mean(rows, repeats, as_json, robot_type, always=True)
            click.echo(f"interrupted after {len(rows)} of {repeats} trials", err=True)
            sys.exit(130)
        _echo_mean(rows, repeats, as_json, robot_type)
        return
    session = TrialSession(spec)  # it starts (and stops) its own stub or real server
    if record_path is not None:
        from agent.recording import TrajectoryRecorder

        try:
            session.recorder = TrajectoryRecorder(record_path)
        except OSError as exc:
            session.close()
            raise click.ClickException(f"cannot write --record {record_path}: {exc}") from None
    rows = []
    try:
        for r in range(repeats):
            res = session.evaluate(gait.genes, jitter_for(seed, 0, 0, r, 5.0, 0.5))
            if session.recorder is not None:
                session.recorder.close()
                session.recorder = None
            rows.append(res)
            _echo_trial(r, res, as_json)
    except ServerSettingsError as exc:
        raise click.ClickException(f"the server is not set up for trials: {exc}") from None
    except (ConnectionError, TimeoutError, Rcssserver3dError) as exc:
        cause = session.failure_cause(exc)
        _echo_mean(rows, repeats, as_json, robot_type)
        raise click.ClickException(f"trial {len(rows)} failed: {cause}") from None
    except KeyboardInterrupt:
        _echo_mean(rows, repeats, as_json, robot_type, always=True)
        click.echo(f"interrupted after {len(rows)} of {repeats} trials", err=True)
        sys.exit(130)
    finally:
        if session.recorder is not None:
            session.recorder.close()
        session.close()
    _echo_mean(rows, repeats, as_json, robot_type)


def _echo_mean(rows: list[Any], repeats: int, as_json: bool, robot_type: int, always: bool = False) -> None:
    """The mean line of ``evaluate`` over the trials walked (``rows``, TrialResults): when more than one
    was asked for (``always``: whenever one or more were walked, e.g. after an interrupt)."""
    import statistics

    if as_json or not rows or (repeats <= 1 and not always):
        return
    click.echo(f"mean over {len(rows)}{'' if len(rows) == repeats else f' of {repeats}'} (robot type {robot_type}): "
               f"speed {statistics.mean(r.mean_speed_m_s for r in rows):.3f} m/s, "
               f"distance {statistics.mean(r.distance_m for r in rows):.2f} m, "
               f"|deviation| {statistics.mean(abs(r.deviation_m) for r in rows):.2f} m, "
               f"falls {sum(r.fell for r in rows)}/{len(rows)}")


def _echo_trial(index: int, res: Any, as_json: bool) -> None:
    """One trial's line of ``tfswalk evaluate`` (or its JSON object)."""
    if as_json:
        click.echo(json.dumps(res.as_dict()))
        return
    fall = f"fell at {res.fall_time_s:.2f} s" if res.fell else "no fall"
    note = " (extrapolated at the wall)" if res.extrapolated else ""
    click.echo(f"trial {index}: distance {res.distance_m:.2f} m in {res.sim_time_s:.2f} s, speed "
               f"{res.mean_speed_m_s:.3f} m/s, deviation {res.deviation_m:+.2f} m, {fall}, "
               f"fitness {res.fitness:.2f}{note}")


def _evaluate_batch(spec: Any, genes: tuple[float, ...], jitters: list[tuple[float, float, float]],
                    workers: int | None, as_json: bool, rows: list[Any]) -> None:
    """The trials of ``tfswalk evaluate`` on all cores (``trainer.workers.trial_batch``), each printed in order
    and appended to ``rows`` as soon as the ones before it are in (so an interrupt keeps the finished
    ones), with a progress bar on stderr; a failed trial is a one-line error."""
    from trainer.runs.report import ProgressBar
    from trainer.trials.fitness import TrialResult
    from trainer.workers.answer import TaskAnswer
    from trainer.workers.trial_batch import walk_batch
    from trainer.workers.worker import EvalTask

    tasks = [EvalTask(r, 0, 0, r, tuple(genes), j) for r, j in enumerate(jitters)]
    progress = ProgressBar(len(tasks), sys.stderr, label="trials") if len(tasks) > 1 else None
    done: dict[int, TrialResult] = {}
    errors: list[str] = []
    shown = 0

    def on_result(i: int, answer: TaskAnswer) -> None:
        nonlocal shown
        res = answer.result
        if res is None:
            errors.append(f"trial {i}: {answer.error}")
            res = TrialResult(fitness=float("nan"), distance_m=float("nan"), deviation_m=float("nan"), fell=False,
                              fall_time_s=None, sim_time_s=0.0, end_reason="error")
        done[i] = res
        if progress is not None:
            progress.update(best=res.fitness)
        while shown in done and not errors:
            if progress is not None and progress.is_tty and progress.done < progress.total:
                sys.stderr.write("\n")
            _echo_trial(shown, done[shown], as_json)
            rows.append(done[shown])
            shown += 1

    walk_batch(spec, tasks, workers, on_result)
    if progress is not None:
        progress.finish()
    if errors:
        raise click.ClickException(f"trial failed: {errors[0]}")
