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
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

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


def tracking_errors(path: str | Path, max_lag: int = 5) -> dict[str, TrackingError]:
    """Raw and best-lag RMS tracking error (deg) of every leg joint in the recording at ``path``."""
    cols = load_trajectory(path)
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


def tracking_rms_deg(path: str | Path, max_lag: int = 5) -> dict[str, float]:
    """Best-integer-lag RMS tracking error (deg) per leg joint; see the module docstring."""
    return {j: e.lagged_deg for j, e in tracking_errors(path, max_lag).items()}


def plot_trajectory(csv_path: str | Path, out_png: str | Path, max_lag: int = 5) -> dict[str, TrackingError]:
    """Draw Fig. 4 (llj3 and llj4, desired vs followed) to ``out_png``; return the tracking errors.

    Raises :class:`PlotUnavailableError` when matplotlib is missing.
    """
    try:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise PlotUnavailableError(
            "plotting needs matplotlib: pip install 'tfswalk[plot]' (or pip install matplotlib)"
        ) from exc
    cols = load_trajectory(csv_path)
    errors = tracking_errors(csv_path, max_lag)
    t = cols["sim_time_s"]
    t = t - t[0] if t.size else t
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    try:
        for ax, joint, label in zip(axes, ("llj3", "llj4"), ("left hip (llj3)", "left knee (llj4)"), strict=True):
            ax.plot(t, cols[f"{joint}_target_deg"], label="desired angle")
            ax.plot(t, cols[f"{joint}_angle_deg"], label="followed angle")
            e = errors.get(joint)
            if e is not None:
                label += f" - RMS {e.lagged_deg:.2f} deg at lag {e.lag_cycles} (raw {e.raw_deg:.2f})"
            ax.set_title(label)
            ax.set_ylabel("angle (deg)")
            ax.grid(True, alpha=0.3)
            ax.legend(loc="upper right")
        axes[-1].set_xlabel("time (s)")
        fig.tight_layout()
        fig.savefig(str(out_png), dpi=100)
    finally:
        plt.close(fig)
    return errors
