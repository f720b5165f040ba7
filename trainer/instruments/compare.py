"""The sim-vs-real instrument: walk one gait set on two servers and compare what they make of it.

Both servers get the same agent, the same trial and the same jittered starts. Per gait: mean
fitness, falls, speed; overall (pure functions, tested on their own):

* Spearman rank correlation of the per-gait mean fitness (ties get their mean rank);
* fall agreement: the share of gaits that both servers call "falls" or both "walks" (a gait
  falls on a server when at least half of its trials there fell);
* speed difference for the gaits that walk on both: mean signed and mean absolute difference of
  the mean speed (distance / time walked, over the trials that did not fall), m/s.

A server is ``stub`` (the trainer's own stub; ``stub:ARG,ARG`` passes ``tfswalk stub`` options,
e.g. ``stub:--timestep=0.004``), ``real`` (a local rcssserver3d this process starts, see
``trainer.engines.rcssserver3d``) or ``HOST:AGENT_PORT:MONITOR_PORT`` (a running server in sync mode).
The two sides run in two processes at once.
"""

from __future__ import annotations

import json
import logging
import math
import multiprocessing as mp
import statistics
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from trainer.instruments.gait_set import GaitSet
from trainer.trials.fitness import TrialResult
from trainer.workers.worker_spec import DEFAULT_ENGINE

log = logging.getLogger(__name__)
T = TypeVar("T")


# ----------------------------------------------------------------------------- statistics (pure)
def ranks(values: Sequence[float]) -> np.ndarray:
    """1-based ranks; tied values share their mean rank."""
    x = np.asarray(values, dtype=float)
    order = np.argsort(x, kind="mergesort")
    r = np.empty(len(x))
    i = 0
    while i < len(x):
        j = i
        while j + 1 < len(x) and x[order[j + 1]] == x[order[i]]:
            j += 1
        r[order[i:j + 1]] = 0.5 * (i + j) + 1.0
        i = j + 1
    return r


def spearman(a: Sequence[float], b: Sequence[float]) -> float:
    """Spearman's rank correlation of two equally long samples (nan if either is constant or n < 2)."""
    if len(a) != len(b):
        raise ValueError(f"samples differ in length: {len(a)} and {len(b)}")
    if len(a) < 2:
        return math.nan
    ra, rb = ranks(a), ranks(b)
    sa, sb = ra.std(), rb.std()
    if sa == 0 or sb == 0:
        return math.nan
    return float(((ra - ra.mean()) * (rb - rb.mean())).mean() / (sa * sb))


@dataclass(frozen=True, slots=True)
class GaitOutcome:
    """One gait's trials on one server."""

    name: str
    genes: tuple[float, ...]
    fitness: tuple[float, ...]
    fell: tuple[bool, ...]
    fall_time_s: tuple[float | None, ...]
    distance_m: tuple[float, ...]
    sim_time_s: tuple[float, ...]
    #: sideways end position per trial (trial frame, m); empty in results saved before it was kept
    deviation_m: tuple[float, ...] = ()

    @property
    def mean_fitness(self) -> float:
        return statistics.fmean(self.fitness)

    @property
    def falls(self) -> bool:
        """At least half of the trials fell."""
        return sum(self.fell) * 2 >= len(self.fell)

    @property
    def mean_speed_m_s(self) -> float:
        """Distance over time walked (m/s), averaged over the trials that did not fall (over all of
        them when every one fell): a trial that fell early says little about the walking speed, and
        one that fell at its first frame would swamp the mean (-5 m/s for a 0.2 m slump in 0.04 s)."""
        trials = list(zip(self.distance_m, self.sim_time_s, self.fell, strict=True))
        walked = [(d, t) for d, t, fell in trials if not fell] or [(d, t) for d, t, _ in trials]
        return statistics.fmean(d / t if t > 0 else 0.0 for d, t in walked)


@dataclass(frozen=True, slots=True)
class Agreement:
    """How two servers agree on a gait set."""

    n: int
    spearman: float
    fall_agreement: float
    both_walk: int
    speed_diff_mean_m_s: float
    speed_diff_abs_m_s: float
    falls_a: int
    falls_b: int

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def agreement(a: Sequence[GaitOutcome], b: Sequence[GaitOutcome]) -> Agreement:
    """Compare two servers' outcomes of the same gaits (matched by name)."""
    by_b = {o.name: o for o in b}
    pairs = [(o, by_b[o.name]) for o in a if o.name in by_b]
    if not pairs:
        raise ValueError("the two result sets share no gait")
    rho = spearman([p.mean_fitness for p, _ in pairs], [q.mean_fitness for _, q in pairs])
    agree = sum(p.falls == q.falls for p, q in pairs) / len(pairs)
    walk = [(p.mean_speed_m_s, q.mean_speed_m_s) for p, q in pairs if not p.falls and not q.falls]
    diffs = [sa - sb for sa, sb in walk]
    return Agreement(
        n=len(pairs), spearman=rho, fall_agreement=agree, both_walk=len(walk),
        speed_diff_mean_m_s=statistics.fmean(diffs) if diffs else math.nan,
        speed_diff_abs_m_s=statistics.fmean(abs(d) for d in diffs) if diffs else math.nan,
        falls_a=sum(p.falls for p, _ in pairs), falls_b=sum(q.falls for _, q in pairs),
    )


def table_text(a_label: str, b_label: str, a: Sequence[GaitOutcome], b: Sequence[GaitOutcome]) -> str:
    """Per-gait table and the summary line, as Markdown."""
    by_b = {o.name: o for o in b}
    lines = [f"| gait | genes (ch, ck, A, B, C, ω) | fitness {a_label} | fitness {b_label} | falls {a_label} "
             f"| falls {b_label} | speed {a_label} m/s | speed {b_label} m/s |",
             "|---|---|---|---|---|---|---|---|"]
    for o in a:
        q = by_b.get(o.name)
        if q is None:
            continue
        genes = ", ".join(f"{g:.1f}" for g in o.genes[:5]) + f", {o.genes[5]:.3f}"

        def falls(x: GaitOutcome) -> str:
            times = [f"{t:.1f}" for t in x.fall_time_s if t is not None]
            return f"{sum(x.fell)}/{len(x.fell)}" + (f" ({', '.join(times)} s)" if times else "")

        lines.append(f"| {o.name} | {genes} | {o.mean_fitness:.2f} | {q.mean_fitness:.2f} | {falls(o)} | {falls(q)} "
                     f"| {o.mean_speed_m_s:.3f} | {q.mean_speed_m_s:.3f} |")
    ag = agreement(a, b)
    lines += ["", summary_text(a_label, b_label, ag)]
    return "\n".join(lines)


def summary_text(a_label: str, b_label: str, ag: Agreement) -> str:
    return (f"{ag.n} gaits: Spearman {ag.spearman:.3f}; falls agree for {ag.fall_agreement * 100:.0f} % "
            f"({ag.falls_a} fall on {a_label}, {ag.falls_b} on {b_label}); {ag.both_walk} walk on both, speed "
            f"{a_label} - {b_label} {ag.speed_diff_mean_m_s:+.3f} m/s mean, "
            f"{ag.speed_diff_abs_m_s:.3f} m/s mean |diff|")


# ----------------------------------------------------------------------------- running a side
@dataclass(frozen=True, slots=True)
class SideSpec:
    """One side of a comparison: which server, and the trial to walk."""

    server: str
    trial: str = "paper"
    trial_duration_s: float | None = 20.0
    repeats: int = 1
    seed: int = 1
    template: dict[str, Any] = field(default_factory=dict)
    rcssserver3d: str | None = None
    #: the own stub's trials: ``inprocess`` (in worker processes, the same results bit for bit as
    #: over sockets; stub options it cannot follow walk over sockets) or ``socket`` (a stub process)
    engine: str = DEFAULT_ENGINE
    #: processes walking the own stub's trials (None: one per core); a server walks one at a time
    workers: int | None = None
    robot_type: int = 0  # the NAO hetero type walked

    @property
    def label(self) -> str:
        return self.server


def parse_side(server: str) -> tuple[str, tuple[str, ...]]:
    """``'stub'`` / ``'stub:--timestep=0.004,--seed=3'`` / ``'real'`` / ``'HOST:AP:MP'`` ->
    (kind, stub args or (address,)). ``ValueError`` on anything else."""
    from trainer.workers.worker import ServerAddress

    if server == "stub" or server.startswith("stub:"):
        rest = server[5:]
        args: list[str] = []
        for item in filter(None, rest.split(",")):
            args += item.split("=", 1) if item.startswith("--") else [item]
        return "stub", tuple(args)
    if server == "real":
        return "real", ()
    return "address", (str(ServerAddress.parse(server)),)


def side_worker_spec(spec: SideSpec, gait_set: GaitSet, address: Any = None) -> Any:
    """The :class:`trainer.workers.worker.WorkerSpec` the trials of ``spec`` run with (``address``: the
    server of a ``real`` / ``HOST:AP:MP`` side)."""
    from agent.gait.gait_file import gait_to_dict, load_gait
    from server_stub.config import StubSettings
    from trainer.runs.config import DEFAULT_TEMPLATE
    from trainer.trials.trial_spec import trial_by_name
    from trainer.workers.worker import ServerAddress, WorkerSpec

    kind, args = parse_side(spec.server)
    trial = trial_by_name(spec.trial)
    if spec.trial_duration_s is not None:
        trial = trial.with_duration(spec.trial_duration_s)
    template = spec.template or gait_to_dict(load_gait(gait_set.template or DEFAULT_TEMPLATE))
    if kind == "address":
        address = ServerAddress.parse(args[0])
    engine, stub = spec.engine, StubSettings()
    if kind == "stub":
        try:
            stub = StubSettings.from_args(args)
        except ValueError:
            stub, engine = StubSettings(extra_args=tuple(args)), "socket"  # options only a stub process follows
    return WorkerSpec(trial=trial, gait_template=template, server=address if kind != "stub" else None,
                      stub=stub, engine=engine, robot_type=spec.robot_type)


def run_side(spec: SideSpec, gait_set: GaitSet, on_trial: Callable[[], None] | None = None) -> list[GaitOutcome]:
    """Walk every gait of the set ``spec.repeats`` times on ``spec.server``; results in set order.

    A stub side's trials go through :func:`trainer.workers.trial_batch.walk_batch` (on ``spec.workers``
    processes; a trial that fails after the worker's retries raises
    :class:`trainer.workers.trial_batch.TrialFailed`); a server's walk one after the other on one session
    (its errors raised at once, as before). ``on_trial`` runs after each trial."""
    from trainer.engines.rcssserver3d import RealServer, find_rcssserver3d
    from trainer.runs.config import jitter_for
    from trainer.workers.trial_batch import TrialFailed, walk_batch
    from trainer.workers.worker import EvalTask, ServerAddress

    kind, _ = parse_side(spec.server)
    real: RealServer | None = None
    address: ServerAddress | None = None
    if kind == "real":
        real = RealServer.start(find_rcssserver3d(spec.rcssserver3d))
        address = ServerAddress.parse(real.address)
    tasks = [EvalTask(gi * spec.repeats + r, 0, gi, r, tuple(g.genes), jitter_for(spec.seed, 0, gi, r, 5.0, 0.5))
             for gi, g in enumerate(gait_set.gaits) for r in range(spec.repeats)]
    try:
        wspec = side_worker_spec(spec, gait_set, address)
        if kind == "stub":
            answers = walk_batch(wspec, tasks, spec.workers, None if on_trial is None else lambda i, p: on_trial())
            for i, answer in enumerate(answers):
                if answer.error is not None:
                    name = gait_set.gaits[i // spec.repeats].name
                    raise TrialFailed(f"{spec.label}: a trial of {name} failed: {answer.error}")
            results = [a.result for a in answers if a.result is not None]
        else:  # a server: one trial after the other, a failure raised at once
            results = _walk_on_server(wspec, tasks, on_trial)
    finally:
        if real is not None:
            real.stop()
    out = []
    for gi, g in enumerate(gait_set.gaits):
        res = results[gi * spec.repeats:(gi + 1) * spec.repeats]
        out.append(GaitOutcome(g.name, g.genes, tuple(x.fitness for x in res), tuple(x.fell for x in res),
                               tuple(x.fall_time_s for x in res), tuple(x.distance_m for x in res),
                               tuple(x.sim_time_s for x in res), tuple(x.deviation_m for x in res)))
        log.info("%s %s: fitness %.2f, %d/%d fell", spec.label, g.name, out[-1].mean_fitness, sum(out[-1].fell),
                 spec.repeats)
    return out


def _walk_on_server(wspec: Any, tasks: Sequence[Any], on_trial: Callable[[], None] | None) -> list[TrialResult]:
    """The tasks on one session of a server, in order (its errors propagate)."""
    from trainer.engines.session import TrialSession

    session = TrialSession(wspec)
    out = []
    try:
        for task in tasks:
            out.append(session.evaluate(task.genes, task.jitter))
            if on_trial is not None:
                on_trial()
    finally:
        session.close()
    return out


def _side_process(index: int, spec: SideSpec, gait_set: GaitSet, conn: Connection) -> None:
    """A side in its own process: ``("trial", index)`` after each trial, then ``("done", index, outcomes)``
    or ``("error", index, exception)``."""
    from trainer.workers.worker import LOG_FORMAT

    logging.basicConfig(level=logging.WARNING, format=LOG_FORMAT)  # the format of the tfswalk command
    try:
        outcomes = run_side(spec, gait_set, lambda: conn.send(("trial", index)))
        conn.send(("done", index, outcomes))
    except Exception as exc:  # handed to the parent, which raises it
        try:
            conn.send(("error", index, exc))
        except Exception:  # an exception that does not pickle
            conn.send(("error", index, RuntimeError(f"{type(exc).__name__}: {exc}")))
    finally:
        conn.close()


def run_pair(fn: Callable[..., T], args_a: tuple[Any, ...], args_b: tuple[Any, ...], parallel: bool = True
             ) -> tuple[T, T]:
    """``fn(*args_a)`` and ``fn(*args_b)``: in two spawned processes at once, or one after the other."""
    if not parallel:
        return fn(*args_a), fn(*args_b)
    with mp.get_context("spawn").Pool(2) as pool:
        fa = pool.apply_async(fn, args_a)
        fb = pool.apply_async(fn, args_b)
        return fa.get(), fb.get()


def run_both(a: SideSpec, b: SideSpec, gait_set: GaitSet, parallel: bool = True,
             on_trial: Callable[[int], None] | None = None) -> tuple[list[GaitOutcome], list[GaitOutcome]]:
    """Both sides of a comparison, in two processes at once unless ``parallel`` is False;
    ``on_trial(side)`` (0 = ``a``, 1 = ``b``) after each trial. The side processes are not daemons
    (a stub side runs its own worker pool); each is stopped by its handle if the other fails."""
    if not parallel:
        return (run_side(a, gait_set, None if on_trial is None else lambda: on_trial(0)),
                run_side(b, gait_set, None if on_trial is None else lambda: on_trial(1)))
    from trainer.workers.trial_batch import TrialFailed

    ctx = mp.get_context("spawn")
    conns: list[Connection] = []
    procs: list[mp.process.BaseProcess] = []
    try:
        for i, spec in enumerate((a, b)):
            parent, child = ctx.Pipe(duplex=False)
            proc = ctx.Process(target=_side_process, args=(i, spec, gait_set, child), name=f"tfswalk-compare-{i}")
            proc.start()
            child.close()
            conns.append(parent)
            procs.append(proc)
        results: dict[int, list[GaitOutcome]] = {}
        open_conns = list(conns)
        while len(results) < 2:
            for conn in wait(open_conns):
                try:
                    msg = conn.recv()  # type: ignore[union-attr]
                except EOFError:
                    open_conns.remove(conn)  # type: ignore[arg-type]
                    side = conns.index(conn)  # type: ignore[arg-type]
                    if side not in results:
                        raise TrialFailed(f"the {(a, b)[side].label} side of the comparison died "
                                          f"(exit code {procs[side].exitcode})") from None
                    continue
                if msg[0] == "trial":
                    if on_trial is not None:
                        on_trial(msg[1])
                elif msg[0] == "done":
                    results[msg[1]] = msg[2]
                else:
                    raise msg[2]
        return results[0], results[1]
    finally:
        for proc in procs:
            proc.join(timeout=10.0)
            if proc.is_alive():
                proc.terminate()
                proc.join(timeout=5.0)
        for conn in conns:
            conn.close()


def outcomes_to_json(outcomes: Sequence[GaitOutcome]) -> list[dict[str, Any]]:
    return [asdict(o) for o in outcomes]


def outcomes_from_json(rows: Sequence[dict[str, Any]]) -> list[GaitOutcome]:
    return [GaitOutcome(r["name"], tuple(r["genes"]), tuple(r["fitness"]), tuple(r["fell"]),
                        tuple(r["fall_time_s"]), tuple(r["distance_m"]), tuple(r["sim_time_s"]),
                        tuple(r.get("deviation_m", ()))) for r in rows]


def save_comparison(path: str | Path, a: SideSpec, b: SideSpec, gait_set: GaitSet, ra: Sequence[GaitOutcome],
                    rb: Sequence[GaitOutcome]) -> None:
    data = {"gait_set": gait_set.name, "a": asdict(a), "b": asdict(b), "agreement": agreement(ra, rb).as_dict(),
            "results_a": outcomes_to_json(ra), "results_b": outcomes_to_json(rb)}
    Path(path).write_text(json.dumps(data, indent=1), encoding="utf-8")


def plot_comparison(path: str | Path, a_label: str, b_label: str, ra: Sequence[GaitOutcome],
                    rb: Sequence[GaitOutcome], title: str = "") -> None:
    """Scatter of per-gait mean fitness, A against B; marker by fall agreement (needs matplotlib)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by_b = {o.name: o for o in rb}
    fig, ax = plt.subplots(figsize=(6, 5))
    styles = {(False, False): ("o", "tab:green", "walk on both"), (True, True): ("x", "tab:grey", "fall on both"),
              (True, False): ("v", "tab:red", f"falls on {a_label} only"),
              (False, True): ("^", "tab:orange", f"falls on {b_label} only")}
    for key, (marker, colour, label) in styles.items():
        xs = [o.mean_fitness for o in ra if o.name in by_b and (o.falls, by_b[o.name].falls) == key]
        ys = [by_b[o.name].mean_fitness for o in ra if o.name in by_b and (o.falls, by_b[o.name].falls) == key]
        if xs:
            ax.scatter(xs, ys, marker=marker, c=colour, label=f"{label} ({len(xs)})")
    lim = [min([o.mean_fitness for o in ra] + [o.mean_fitness for o in rb] + [0.0]) - 0.5,
           max([o.mean_fitness for o in ra] + [o.mean_fitness for o in rb] + [1.0]) + 0.5]
    ax.plot(lim, lim, "k:", lw=0.8)
    ax.set_xlabel(f"fitness on {a_label} (m)")
    ax.set_ylabel(f"fitness on {b_label} (m)")
    ag = agreement(ra, rb)
    ax.set_title(title or f"Spearman {ag.spearman:.2f}, falls agree {ag.fall_agreement * 100:.0f} %")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
