"""Plots and tracking errors of a recorded trajectory (agent/recording.py).

``plot_trajectory`` draws the paper's Fig. 4: desired vs followed angle of the left hip (llj3)
and the left knee (llj4), two panels. matplotlib is the optional extra ``plot`` and is imported
only here, lazily.

Tracking error: a row's target is the one the behaviour aimed at when answering that perception,
i.e. for the moment its command ends (``lead_cycles``, default 2, later), and the measured angle
lags it by that pipeline delay. So two RMS figures per joint are computed: ``raw_deg`` (row
against row) and ``lagged_deg`` at the integer lag ``lag_cycles`` in ``[0, max_lag]`` that
minimises it (angle of row i + lag against target of row i). :func:`tracking_rms_deg` reports the
lagged figure -- the error of following the trajectory's shape once the known delay is removed.
Both the plot and the errors cover the walk only (the rows the recording's ``walking`` column
marks; standing before PlayOn is left out), unless asked otherwise (:func:`select_rows`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agent.protocol.timing import CYCLE_S
from agent.recording import LEG_JOINTS, load_trajectory


class PlotUnavailableError(RuntimeError):
    """matplotlib is not installed (``pip install 'tfswalk[plot]'``)."""


@dataclass(frozen=True, slots=True)
class TrackingError:
    raw_deg: float
    lagged_deg: float
    lag_cycles: int


def _rms(a: np.ndarray) -> float:
    a = a[np.isfinite(a)]
    return float(math.sqrt(float(np.mean(a * a)))) if a.size else math.nan


@dataclass(frozen=True, slots=True)
class Selection:
    """The rows of a recording that are plotted: ``t_s`` seconds since ``t0_s`` (the walk's first row,
    else the recording's), their columns, and whether the span is the walk."""

    t_s: np.ndarray
    cols: dict[str, np.ndarray]
    walk_only: bool
    t0_s: float


def select_rows(cols: dict[str, np.ndarray], *, walk_only: bool = True, t_from_s: float | None = None,
                t_to_s: float | None = None, name: str = "the recording") -> Selection:
    """The rows to plot: with ``walk_only`` (and a ``walking`` column that marks any row) the span from
    the first to the last row walked, else every row; the time axis starts at that span's first
    row, and ``t_from_s``/``t_to_s`` (s on that axis; a negative ``t_from_s`` reaches back into the
    stand before the walk) cut it further. ``ValueError`` when nothing is left."""
    if "sim_time_s" not in cols:
        raise ValueError(f"{name} has no sim_time_s column: not a tfswalk trajectory recording")
    t_all = cols["sim_time_s"]
    if t_all.size == 0:
        raise ValueError(f"{name} holds no samples (only the header)")
    walking = cols.get("walking")
    walked = walking is not None and bool(np.any(walking == 1.0))
    keep = np.ones(t_all.size, dtype=bool)
    t0, end_s = float(t_all[0]), float(t_all[-1] - t_all[0])
    if walk_only and walked:
        assert walking is not None
        idx = np.flatnonzero(walking == 1.0)
        t0, end_s = float(t_all[idx[0]]), float(t_all[idx[-1]] - t_all[idx[0]])
        keep &= t_all <= t_all[idx[-1]]
        if t_from_s is None:
            keep &= t_all >= t0
    t = t_all - t0
    if t_from_s is not None:
        keep &= t >= t_from_s - 1e-9
    if t_to_s is not None:
        keep &= t <= t_to_s + 1e-9
    if not keep.any():
        window = (f"from {t_from_s:g} s" if t_from_s is not None else "") + (
            f" to {t_to_s:g} s" if t_to_s is not None else " on")
        span = "the walk runs" if walk_only and walked else "the recording runs"
        raise ValueError(f"{name} holds no samples {window.strip()} ({span} from 0 s to {end_s:g} s)")
    return Selection(t[keep], {k: v[keep] for k, v in cols.items()}, walk_only and walked, t0)


def _errors(cols: dict[str, np.ndarray], max_lag: int) -> dict[str, TrackingError]:
    out: dict[str, TrackingError] = {}
    for j in LEG_JOINTS:
        tk, ak = f"{j}_target_deg", f"{j}_angle_deg"
        if tk not in cols or ak not in cols:
            continue
        tgt, ang = cols[tk], cols[ak]
        raw = _rms(ang - tgt)
        best, best_lag = raw, 0
        for lag in range(1, max(0, max_lag) + 1):
            if lag >= len(tgt):
                break
            e = _rms(ang[lag:] - tgt[:-lag])
            if math.isfinite(e) and (not math.isfinite(best) or e < best):
                best, best_lag = e, lag
        out[j] = TrackingError(raw, best, best_lag)
    return out


def tracking_errors(path: str | Path, max_lag: int = 5, *, walk_only: bool = True, t_from_s: float | None = None,
                    t_to_s: float | None = None) -> dict[str, TrackingError]:
    """Raw and best-lag RMS tracking error (deg) of every leg joint over the rows :func:`select_rows` picks
    (by default the walk, standing excluded) of the recording at ``path``."""
    sel = select_rows(load_trajectory(path), walk_only=walk_only, t_from_s=t_from_s, t_to_s=t_to_s, name=str(path))
    return _errors(sel.cols, max_lag)


def tracking_rms_deg(path: str | Path, max_lag: int = 5) -> dict[str, float]:
    """Best-integer-lag RMS tracking error (deg) per leg joint; see the module docstring."""
    return {j: e.lagged_deg for j, e in tracking_errors(path, max_lag).items()}


def plot_trajectory(csv_path: str | Path, out_png: str | Path, max_lag: int = 5, *, walk_only: bool = True,
                    t_from_s: float | None = None, t_to_s: float | None = None) -> dict[str, TrackingError]:
    """Draw Fig. 4 (llj3 and llj4, desired vs followed) to ``out_png``; return the tracking errors.

    By default only the walk is drawn (and measured): standing before PlayOn would fill the time
    axis and pull the RMS down. ``walk_only=False`` takes every row; ``t_from_s``/``t_to_s`` cut a
    window (see :func:`select_rows`). Raises :class:`PlotUnavailableError` when matplotlib is
    missing, ``ValueError`` when the recording holds no samples to plot.
    """
    sel = select_rows(load_trajectory(csv_path), walk_only=walk_only, t_from_s=t_from_s, t_to_s=t_to_s,
                      name=str(csv_path))
    for joint in ("llj3", "llj4"):
        for kind in ("target", "angle"):
            if f"{joint}_{kind}_deg" not in sel.cols:
                raise ValueError(f"{csv_path} has no {joint}_{kind}_deg column")
    try:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise PlotUnavailableError(
            "plotting needs matplotlib: pip install 'tfswalk[plot]' (or pip install matplotlib)"
        ) from exc
    errors = _errors(sel.cols, max_lag)
    t = sel.t_s
    cols = sel.cols
    fig, axes = plt.subplots(2, 1, figsize=(8, 6.4), sharex=True)
    try:
        for ax, joint, label in zip(axes, ("llj3", "llj4"), ("left hip (llj3)", "left knee (llj4)"), strict=True):
            ax.plot(t, cols[f"{joint}_target_deg"], label="desired angle")
            ax.plot(t, cols[f"{joint}_angle_deg"], label="followed angle")
            e = errors.get(joint)
            if e is not None:
                label += (f": RMS {e.lagged_deg:.2f} deg at a lag of {e.lag_cycles} cycles "
                          f"({e.lag_cycles * CYCLE_S * 1000:.0f} ms), {e.raw_deg:.2f} deg without the lag")
            ax.set_title(label, fontsize=10)
            ax.set_ylabel("angle (deg)")
            ax.grid(True, alpha=0.3)
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="upper center", ncol=2, frameon=False)  # above the panels, off the peaks
        axes[-1].set_xlabel("time since the walk began (s)" if sel.walk_only else "time since the recording began (s)")
        fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.95))
        fig.savefig(str(out_png), dpi=100)
    finally:
        plt.close(fig)
    return errors
