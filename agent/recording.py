"""Per-cycle recording of leg joint targets and measured angles (CSV, or .npz by suffix).

Columns: ``sim_time_s``, ``cycle``, then for each leg joint (``llj1..llj6``, ``rlj1..rlj6``)
``<joint>_target_deg`` and ``<joint>_angle_deg``, then ``walking`` (1 while the behaviour walks,
0 while it stands or lies fallen, NaN for a behaviour without that state; recordings made
before this column existed lack it). The target in a row is what the behaviour
aimed at when answering that perception (``behaviour.last_targets_deg``; with the default
``lead_cycles = 2`` that is the target for two cycles later), the angle is the one perceived;
missing values are NaN. Tracking errors are computed in :mod:`agent.plotting`.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from types import TracebackType
from typing import IO, Any

import numpy as np

LEG_JOINTS = tuple(f"{s}lj{i}" for s in ("l", "r") for i in range(1, 7))
COLUMNS = ("sim_time_s", "cycle") + tuple(f"{j}_{k}_deg" for j in LEG_JOINTS for k in ("target", "angle")) + (
    "walking",)


class TrajectoryRecorder:
    """Writes one row per :meth:`record` call; use as a context manager or call :meth:`close`."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._npz = self.path.suffix.lower() == ".npz"
        self._rows: list[list[float]] = []
        self._file: IO[str] | None = None
        self._writer: Any = None
        if not self._npz:
            self._file = self.path.open("w", newline="", encoding="utf-8")
            self._writer = csv.writer(self._file)
            self._writer.writerow(COLUMNS)
        self._closed = False

    def record(self, world: Any, behaviour: Any) -> None:
        """Append the current cycle: ``world`` sim time, cycle and angles, ``behaviour.last_targets_deg``."""
        if self._closed:
            raise ValueError(f"{self.path}: recorder is closed")
        targets = getattr(behaviour, "last_targets_deg", {}) or {}
        angles = world.joint_angles_deg
        row: list[float] = [float(world.sim_time_s), float(getattr(world, "cycle", len(self._rows)))]
        for j in LEG_JOINTS:
            row.append(float(targets.get(j, math.nan)))
            row.append(float(angles.get(j, math.nan)))
        walking = getattr(behaviour, "walking", None)
        row.append(math.nan if walking is None else float(bool(walking)))
        if self._npz:
            self._rows.append(row)
        else:
            self._writer.writerow([repr(v) for v in row])

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self._npz:
            arr = np.asarray(self._rows, dtype=float).reshape(-1, len(COLUMNS))
            np.savez(self.path, columns=np.asarray(COLUMNS), data=arr)
        elif self._file is not None:
            self._file.close()

    def __enter__(self) -> TrajectoryRecorder:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


def load_trajectory(path: str | Path) -> dict[str, np.ndarray]:
    """Columns of a recording (CSV or .npz) as float arrays, keyed by column name."""
    p = Path(path)
    if p.suffix.lower() == ".npz":
        with np.load(p) as z:
            cols = [str(c) for c in z["columns"]]
            data = z["data"]
        return {c: data[:, i] for i, c in enumerate(cols)}
    with p.open(newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        try:
            header = next(reader)
        except StopIteration as exc:
            raise ValueError(f"{p}: empty trajectory file") from exc
        rows = []
        for r in reader:
            if not r:
                continue
            if len(r) != len(header):
                raise ValueError(f"{p}:{reader.line_num}: {len(r)} values, the header names {len(header)}")
            try:
                rows.append([float(v) for v in r])
            except ValueError as exc:
                raise ValueError(f"{p}:{reader.line_num}: {exc}") from None
    arr = np.asarray(rows, dtype=float).reshape(-1, len(header))
    return {c: arr[:, i] for i, c in enumerate(header)}
