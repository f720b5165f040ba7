"""Progress output, per-generation summaries, the fitness plot (paper Fig. 3) and the final report.

Nothing here prints by itself: the progress bar writes to the stream it is given (e.g.
``sys.stderr``), the other functions return strings or write files. matplotlib is imported
only by :func:`plot_fitness_history` (optional dependency ``tfswalk[plot]``).
"""

from __future__ import annotations

import io
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from agent.protocol.timing import CYCLE_S
from trainer.optimisers.ga import GENE_NAMES, GenerationStats
from trainer.runs.checkpoint import EvaluationRecord

__all__ = [
    "CYCLE_S",
    "PAPER_STEP_PERIOD_S",
    "GenerationSummary",
    "ProgressBar",
    "ProgressGroup",
    "ReportError",
    "format_generation_line",
    "plot_fitness_history",
    "step_period_s",
    "summarize_generation",
    "text_report",
]

#: Step period reported by the paper, s.
PAPER_STEP_PERIOD_S = 0.41


class ReportError(RuntimeError):
    """A report cannot be produced (e.g. matplotlib missing for the plot)."""


def step_period_s(omega: float, cycle_s: float = CYCLE_S) -> float:
    """Step period = half the gait period = pi / omega cycles (omega in rad per cycle)."""
    if omega <= 0:
        return math.inf
    return math.pi / omega * cycle_s


def _fmt(value: float | None, spec: str = ".3f") -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return format(value, spec)


class _ProgressLine:
    """How a progress line is drawn: in place on a TTY (``\\r``); otherwise a full line every
    ``line_every_s`` seconds and when the work is complete, so that logs stay readable."""

    def __init__(self, stream: IO[str], line_every_s: float, is_tty: bool | None,
                 clock: Callable[[], float]) -> None:
        self.stream = stream
        self.line_every_s = line_every_s
        self.clock = clock
        if is_tty is None:
            isatty = getattr(stream, "isatty", None)
            is_tty = bool(isatty()) if callable(isatty) else False
        self.is_tty = is_tty
        self._last_line_t: float | None = None
        self._finished = False

    def render(self) -> str:
        raise NotImplementedError

    def _draw(self, complete: bool) -> None:
        """Draw the line now (a TTY) or when it is due; ``complete``: the work is done (then finish)."""
        now = self.clock()
        if self.is_tty:
            self.stream.write("\r" + self.render())
            self.stream.flush()
        elif self._last_line_t is None or now - self._last_line_t >= self.line_every_s or complete:
            self._last_line_t = now
            self.stream.write(self.render() + "\n")
            self.stream.flush()
        if complete:
            self.finish()

    def finish(self) -> None:
        """End the line (newline on a TTY); idempotent."""
        if self._finished:
            return
        self._finished = True
        if self.is_tty:
            self.stream.write("\n")
            self.stream.flush()


class ProgressBar(_ProgressLine):
    """Text progress over a known number of evaluations, with the running best fitness.

    On a TTY the line is redrawn in place (``\\r``); otherwise a full line is written every
    ``line_every_s`` seconds (and at the end) so logs stay readable. ``clock`` is injectable
    for tests.
    """

    def __init__(self, total: int, stream: IO[str], *, width: int = 30, label: str = "",
                 line_every_s: float = 30.0, is_tty: bool | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        super().__init__(stream, line_every_s, is_tty, clock)
        self.total = max(0, int(total))
        self.width = width
        self.label = label
        self.done = 0
        self._done0 = 0  # evaluations done before this bar started (a resumed run): not in the rate
        self.best: float | None = None
        self._t0 = clock()

    def render(self) -> str:
        """The progress line (no line ending)."""
        frac = self.done / self.total if self.total else 1.0
        frac = min(max(frac, 0.0), 1.0)
        filled = int(round(frac * self.width))
        bar = "#" * filled + "-" * (self.width - filled)
        rate = self.rate_per_s()
        eta = self.eta_s()
        prefix = f"{self.label} " if self.label else ""
        eta_text = f"{eta:.0f}s" if math.isfinite(eta) else "?"
        return (f"{prefix}[{bar}] {self.done}/{self.total} {frac * 100:5.1f}% best {_fmt(self.best)} "
                f"{rate:.2f}/s eta {eta_text}")

    def rate_per_s(self) -> float:
        """Evaluations per second since the bar started (those of :meth:`resume_at` not counted)."""
        elapsed = self.clock() - self._t0
        return (self.done - self._done0) / elapsed if elapsed > 0 else 0.0

    def eta_s(self) -> float:
        """Seconds left at :meth:`rate_per_s` (inf before the first evaluation)."""
        rate = self.rate_per_s()
        return (self.total - self.done) / rate if rate > 0 else math.inf

    def resume_at(self, done: int) -> None:
        """Start from ``done`` evaluations already made (a resumed run); the rate counts only new ones."""
        self.done = self._done0 = max(0, int(done))
        self._t0 = self.clock()

    def update(self, done: int | None = None, best: float | None = None, advance: int = 1) -> None:
        """Record progress (absolute ``done`` or ``advance``) and the best fitness so far."""
        self.done = self.done + advance if done is None else int(done)
        if best is not None and math.isfinite(best) and (self.best is None or best > self.best):
            self.best = best
        self._draw(self.done >= self.total)


class ProgressGroup(_ProgressLine):
    """Several jobs that run at once on one progress line: ``label [bar] done/total eta`` each,
    joined by `` | `` (the sides of ``tfswalk compare``). Drawn like :class:`ProgressBar`: in place
    on a TTY, otherwise a line every ``line_every_s`` seconds and when all are done."""

    def __init__(self, jobs: Sequence[tuple[str, int]], stream: IO[str], *, width: int = 10,
                 line_every_s: float = 30.0, is_tty: bool | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        super().__init__(stream, line_every_s, is_tty, clock)
        self.width = width
        # the counting of each job; drawn here, so their own output goes nowhere
        self.bars = [ProgressBar(total, io.StringIO(), width=width, label=label, line_every_s=math.inf,
                                 is_tty=False, clock=clock) for label, total in jobs]

    def render(self) -> str:
        """The progress line (no line ending)."""
        parts = []
        for b in self.bars:
            frac = min(max(b.done / b.total if b.total else 1.0, 0.0), 1.0)
            filled = int(round(frac * self.width))
            eta = b.eta_s()
            eta_text = "done" if b.done >= b.total else (f"eta {eta:.0f}s" if math.isfinite(eta) else "eta ?")
            parts.append(f"{b.label} [{'#' * filled}{'-' * (self.width - filled)}] {b.done}/{b.total} {eta_text}")
        return " | ".join(parts)

    def update(self, index: int, advance: int = 1) -> None:
        """Job ``index`` made ``advance`` more evaluations."""
        self.bars[index].update(advance=advance)
        self._draw(all(b.done >= b.total for b in self.bars))


@dataclass(frozen=True, slots=True)
class GenerationSummary:
    generation: int
    evaluations: int
    best_fitness: float
    mean_fitness: float
    fallen_fraction: float
    best_distance_m: float
    wall_time_s: float


def summarize_generation(records: Sequence[EvaluationRecord], generation: int | None = None) -> GenerationSummary:
    """Best/mean fitness (per trial), fallen fraction and wall time of one generation's records."""
    recs = [r for r in records if generation is None or r.generation == generation]
    if not recs:
        raise ReportError(f"no evaluations for generation {generation}")
    fits = [r.fitness for r in recs if math.isfinite(r.fitness)]
    best_rec = max((r for r in recs if math.isfinite(r.fitness)), key=lambda r: r.fitness, default=recs[0])
    return GenerationSummary(
        generation=recs[0].generation if generation is None else generation,
        evaluations=len(recs),
        best_fitness=max(fits) if fits else math.nan,
        mean_fitness=sum(fits) / len(fits) if fits else math.nan,
        fallen_fraction=sum(1 for r in recs if r.fell) / len(recs),
        best_distance_m=best_rec.distance_m,
        wall_time_s=sum(r.wall_time_s for r in recs),
    )


def format_generation_line(summary: GenerationSummary, total_generations: int | None = None) -> str:
    """One line per generation: ``gen  3/28  best 12.345  mean 4.567  fallen 35%  (100 trials)``."""
    gen = f"{summary.generation + 1}/{total_generations}" if total_generations else f"{summary.generation + 1}"
    return (f"gen {gen:>7}  best {_fmt(summary.best_fitness):>8}  mean {_fmt(summary.mean_fitness):>8}  "
            f"fallen {summary.fallen_fraction * 100:3.0f}%  best distance {_fmt(summary.best_distance_m, '.2f')} m  "
            f"({summary.evaluations} trials)")


def plot_fitness_history(history: Sequence[GenerationStats], path: str | os.PathLike[str],
                         title: str = "Average and maximum fitness per generation") -> Path:
    """Write the paper's Fig. 3 (mean and max fitness per generation) as a PNG; returns the path."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:
        raise ReportError("the fitness plot needs matplotlib: pip install 'tfswalk[plot]'") from exc
    if not history:
        raise ReportError("no generations to plot")
    gens = [h.generation + 1 for h in history]
    fig = Figure(figsize=(7.0, 4.5), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(gens, [h.best_fitness for h in history], marker="o", label="maximum fitness")
    ax.plot(gens, [h.mean_fitness for h in history], marker="s", label="average fitness")
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness  x - 0.5|y|  (m)")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, format="png")
    return out


def text_report(best_genes: Sequence[float], *, fitness: float | None = None, distance_m: float | None = None,
                deviation_m: float | None = None, speed_m_s: float | None = None, fell: bool | None = None,
                wall_time_s: float | None = None, trials: int | None = None, generations: int | None = None,
                gene_names: Sequence[str] = GENE_NAMES, cycle_s: float = CYCLE_S, walked_s: float | None = None,
                falls: int | None = None, final_trials: int | None = None, robot_type: int | None = None) -> str:
    """Short text summary of a finished run (best genes, distance, speed, deviation, step period vs
    the paper's 0.41 s, wall time, trials/s).

    ``robot_type``: the NAO hetero type walked. ``walked_s``: mean time walked per trial (until the
    end or the fall); ``falls`` of ``final_trials`` fell. The speed of a gait that falls is given
    with the distance and time it walked, and not set against the paper's speed (that is over whole
    trials without a fall)."""
    lines = ["tfswalk training report", "======================="]
    if robot_type is not None:
        lines.append(f"robot type: {robot_type}")
    if generations is not None:
        lines.append(f"generations: {generations}")
    lines.append("best genes:")
    for name, value in zip(gene_names, best_genes, strict=False):
        lines.append(f"  {name:>8} = {float(value)!r}")
    if fitness is not None:
        lines.append(f"fitness: {_fmt(fitness)}")
    if distance_m is not None:
        lines.append(f"distance: {_fmt(distance_m, '.2f')} m")
    if deviation_m is not None:
        lines.append(f"deviation: {_fmt(deviation_m, '.2f')} m")
    if speed_m_s is not None:
        over = ""
        if distance_m is not None and walked_s is not None:
            over = f" over {_fmt(distance_m, '.2f')} m in {_fmt(walked_s, '.2f')} s walked"
        if fell or falls:
            of = f"{falls} of {final_trials} trials fell" if falls and final_trials else "the gait falls"
            lines.append(f"mean speed: {_fmt(speed_m_s)} m/s{over} ({of}: a speed until the fall, not "
                         "comparable with the paper's 0.45 m/s)")
        else:
            lines.append(f"mean speed: {_fmt(speed_m_s)} m/s{over} (paper: 0.45 m/s)")
    if fell is not None:
        counted = f" ({falls} of {final_trials} trials)" if falls and final_trials else ""
        lines.append(f"fell: {'yes' if fell else 'no'}{counted}")
    if "omega" in gene_names and len(best_genes) == len(gene_names):
        omega = float(best_genes[list(gene_names).index("omega")])
        period = step_period_s(omega, cycle_s)
        lines.append(f"step period: {_fmt(period)} s = pi/omega cycles x {cycle_s} s "
                     f"(paper: {PAPER_STEP_PERIOD_S} s, ratio {_fmt(period / PAPER_STEP_PERIOD_S, '.2f')})")
    if wall_time_s is not None:
        lines.append(f"wall time: {_fmt(wall_time_s, '.1f')} s")
        if trials:
            rate = trials / wall_time_s if wall_time_s > 0 else math.inf
            lines.append(f"trials: {trials} ({_fmt(rate, '.2f')} trials/s)")
    elif trials:
        lines.append(f"trials: {trials}")
    return "\n".join(lines) + "\n"
