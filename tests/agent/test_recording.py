"""Trajectory recording (agent/recording.py) and Fig. 4 plotting / tracking RMS (agent/plotting.py)."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from agent.plotting import plot_trajectory, select_rows, tracking_errors, tracking_rms_deg
from agent.recording import COLUMNS, LEG_JOINTS, TrajectoryRecorder, load_trajectory

LAG = 2


def _record(path: Path, n: int = 200, lag: int = LAG, offset_deg: float = 0.0) -> list[float]:
    """Angles follow the target exactly, ``lag`` rows later, plus a constant offset."""
    targets = [20.0 * math.sin(0.3 * i) for i in range(n)]
    with TrajectoryRecorder(path) as rec:
        for i in range(n):
            angle = (targets[i - lag] if i >= lag else 0.0) + offset_deg
            world = SimpleNamespace(
                sim_time_s=10.0 + 0.02 * i, cycle=i,
                joint_angles_deg={j: angle for j in LEG_JOINTS} | {"raj1": -90.0},
            )
            beh = SimpleNamespace(last_targets_deg={j: targets[i] for j in LEG_JOINTS if j != "rlj6"})
            rec.record(world, beh)
    return targets


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_recording_round_trips_targets_and_angles(tmp_path: Path, suffix: str) -> None:
    p = tmp_path / f"traj{suffix}"
    targets = _record(p, n=50)
    cols = load_trajectory(p)
    assert set(cols) == set(COLUMNS)
    assert cols["sim_time_s"][3] == pytest.approx(10.06)
    assert list(cols["llj3_target_deg"]) == targets
    assert cols["llj4_angle_deg"][LAG + 5] == targets[5]
    assert np.isnan(cols["rlj6_target_deg"]).all()  # a joint without a target is NaN, not 0


def test_recorder_refuses_rows_after_close(tmp_path: Path) -> None:
    rec = TrajectoryRecorder(tmp_path / "t.csv")
    rec.close()
    rec.close()  # idempotent
    with pytest.raises(ValueError, match="closed"):
        rec.record(SimpleNamespace(sim_time_s=0.0, cycle=0, joint_angles_deg={}), SimpleNamespace())


def test_rms_raw_and_with_the_best_integer_lag(tmp_path: Path) -> None:
    p = tmp_path / "t.csv"
    targets = _record(p, offset_deg=0.5)
    errs = tracking_errors(p)
    e = errs["llj3"]
    assert e.lag_cycles == LAG
    assert e.lagged_deg == pytest.approx(0.5, abs=1e-9)
    raw = np.array([(targets[i - LAG] if i >= LAG else 0.0) + 0.5 - targets[i] for i in range(len(targets))])
    assert e.raw_deg == pytest.approx(float(np.sqrt(np.mean(raw**2))))
    assert e.raw_deg > 5.0
    assert "rlj6" in errs and math.isnan(errs["rlj6"].raw_deg)
    assert tracking_rms_deg(p)["llj3"] == e.lagged_deg


@pytest.mark.skipif(importlib.util.find_spec("matplotlib") is None, reason="matplotlib (extra 'plot') missing")
def test_plot_writes_a_png_of_hip_and_knee(tmp_path: Path) -> None:
    p = tmp_path / "t.csv"
    _record(p)
    out = tmp_path / "fig4.png"
    errs = plot_trajectory(p, out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert errs["llj4"].lag_cycles == LAG


def _record_stand_then_walk(path: Path) -> None:
    """100 rows standing still (target = angle), then 100 rows walking 0.5 deg off the target."""
    with TrajectoryRecorder(path) as rec:
        for i in range(200):
            walking = i >= 100
            target = 20.0 * math.sin(0.3 * i) if walking else 5.0
            angle = target + (0.5 if walking else 0.0)
            world = SimpleNamespace(sim_time_s=10.0 + 0.02 * i, cycle=i,
                                    joint_angles_deg=dict.fromkeys(LEG_JOINTS, angle))
            rec.record(world, SimpleNamespace(last_targets_deg=dict.fromkeys(LEG_JOINTS, target), walking=walking))


def test_the_tracking_error_covers_the_walk_not_the_stand_before_it(tmp_path: Path) -> None:
    p = tmp_path / "t.csv"
    _record_stand_then_walk(p)
    assert tracking_errors(p, max_lag=0)["llj3"].raw_deg == pytest.approx(0.5)
    assert tracking_errors(p, max_lag=0, walk_only=False)["llj3"].raw_deg == pytest.approx(0.5 / math.sqrt(2))
    sel = select_rows(load_trajectory(p), t_from_s=-0.5, t_to_s=1.0)
    assert sel.t_s[0] == pytest.approx(-0.5) and sel.t_s[-1] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="no samples from 5 s on"):
        select_rows(load_trajectory(p), t_from_s=5.0, name="t.csv")
