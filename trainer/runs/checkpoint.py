"""A training run's results folder: configuration, one log line per evaluation, checkpoints.

Layout of a tfswalk results folder::

    config.yaml         the run's configuration (``format: tfswalk-results/1`` marks the folder)
    evaluations.jsonl   one JSON object per trial (EvaluationRecord), appended and flushed
    checkpoint.json     optimiser state after the last completed generation (rng state, config,
                        best so far), replaced atomically (temp file + fsync + os.replace)

``checkpoint.json`` names its optimiser (``"optimizer": "ga"`` or ``"cmaes"``, see
:mod:`trainer.optimisers.registry`) and holds its state under that name (``"ga": {...}``), beside
``best`` and ``extra``; a checkpoint written before optimisers had names has no
``optimizer`` key and holds the GA's state under ``ga``, so it reads the same.

Resuming (:meth:`ResultsDir.open_for_resume`) restores the optimiser from ``checkpoint.json``, so
the rest of the run draws the same random numbers as an uninterrupted run with the same seed.
Trials of the generation that was in progress when the run stopped are still in
``evaluations.jsonl``; :meth:`ResultsDir.logged_evaluations` returns them for reuse
(worthwhile when evaluations are deterministic), and :meth:`ResultsDir.open_for_resume` trims
nothing: re-run trials are simply logged again (the later line wins in
:meth:`logged_evaluations`).
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
import yaml

from trainer.optimisers.ga import GAStateError
from trainer.optimisers.registry import Optimizer, OptimizerStateError, optimizer_from_state
from trainer.trials.fitness import TrialResult

__all__ = [
    "CHECKPOINT_FILE",
    "CONFIG_FILE",
    "EVALUATIONS_FILE",
    "FORMAT_TAG",
    "EvaluationRecord",
    "ResultsDir",
    "ResultsDirError",
    "config_differences",
]

_log = logging.getLogger(__name__)

FORMAT_TAG = "tfswalk-results/1"
CONFIG_FILE = "config.yaml"
EVALUATIONS_FILE = "evaluations.jsonl"
CHECKPOINT_FILE = "checkpoint.json"


class ResultsDirError(RuntimeError):
    """Not a tfswalk results folder, a config that differs from the requested one, a damaged file."""


@dataclass(frozen=True, slots=True)
class EvaluationRecord:
    """One trial of one individual (one line of ``evaluations.jsonl``): which trial it was, the
    genes walked, the judged ``result`` and the ``worker`` that walked it (a worker process id,
    ``"repeat"`` for a copy of an identical trial walked before, None when unknown)."""

    generation: int
    individual: int
    repeat: int
    genes: tuple[float, ...]
    result: TrialResult
    worker: str | int | None = None

    # the result's figures, read through (the record holds them once, in ``result``)
    @property
    def fitness(self) -> float:
        return self.result.fitness

    @property
    def distance_m(self) -> float:
        return self.result.distance_m

    @property
    def deviation_m(self) -> float:
        return self.result.deviation_m

    @property
    def fell(self) -> bool:
        return self.result.fell

    @property
    def fall_time_s(self) -> float | None:
        return self.result.fall_time_s

    @property
    def sim_time_s(self) -> float:
        return self.result.sim_time_s

    @property
    def wall_time_s(self) -> float:
        return self.result.wall_time_s

    @property
    def extrapolated(self) -> bool:
        return self.result.extrapolated

    @property
    def end_reason(self) -> str:
        return self.result.end_reason

    @classmethod
    def from_trial(cls, generation: int, individual: int, repeat: int, genes: np.ndarray | Sequence[float],
                   result: TrialResult, worker: str | int | None = None) -> EvaluationRecord:
        return cls(generation=generation, individual=individual, repeat=repeat,
                   genes=tuple(float(g) for g in genes), result=result, worker=worker)

    @classmethod
    def failed(cls, generation: int, individual: int, repeat: int, genes: Sequence[float],
               worker: str | int | None = None) -> EvaluationRecord:
        """The record of a trial no attempt could walk: NaN figures, counted as a fall, ``end_reason`` ``error``."""
        nan = float("nan")
        return cls.from_trial(generation, individual, repeat, genes,
                              TrialResult(fitness=nan, distance_m=nan, deviation_m=nan, fell=True, fall_time_s=None,
                                          sim_time_s=0.0, end_reason="error"), worker)

    def repeated_as(self, generation: int, individual: int, repeat: int) -> EvaluationRecord:
        """This trial's copy for another individual that walks the same genes from the same start (on the
        deterministic stub the same result): marked ``worker`` ``"repeat"``, wall time 0."""
        return EvaluationRecord(generation, individual, repeat, self.genes,
                                dataclasses.replace(self.result, wall_time_s=0.0), "repeat")

    def to_json(self) -> str:
        r = self.result
        data: dict[str, Any] = {
            "generation": self.generation, "individual": self.individual, "repeat": self.repeat,
            "genes": list(self.genes), "fitness": r.fitness, "distance_m": r.distance_m,
            "deviation_m": r.deviation_m, "fell": r.fell, "fall_time_s": r.fall_time_s, "sim_time_s": r.sim_time_s,
            "wall_time_s": r.wall_time_s, "worker": self.worker, "extrapolated": r.extrapolated,
            "end_reason": r.end_reason}
        for key in ("fitness", "distance_m", "deviation_m", "sim_time_s", "wall_time_s"):
            if not math.isfinite(data[key]):
                data[key] = repr(float(data[key]))  # strict JSON has no NaN
        return json.dumps(data, separators=(",", ":"))

    @classmethod
    def from_json(cls, line: str) -> EvaluationRecord:
        data = json.loads(line)
        result = TrialResult(
            fitness=float(data["fitness"]), distance_m=float(data["distance_m"]),
            deviation_m=float(data["deviation_m"]), fell=bool(data["fell"]), fall_time_s=data.get("fall_time_s"),
            sim_time_s=float(data["sim_time_s"]), wall_time_s=float(data["wall_time_s"]),
            extrapolated=bool(data.get("extrapolated", False)), end_reason=str(data.get("end_reason", "time")))
        return cls(generation=int(data["generation"]), individual=int(data["individual"]),
                   repeat=int(data["repeat"]), genes=tuple(float(g) for g in data["genes"]), result=result,
                   worker=data.get("worker"))


def _normalise(value: Any) -> Any:
    """Plain JSON/YAML types (tuples -> lists, numpy scalars -> Python) for comparison and dumping."""
    if isinstance(value, Mapping):
        return {str(k): _normalise(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_normalise(v) for v in value]
    if isinstance(value, np.ndarray):
        return [_normalise(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        return value.item()
    return value


def config_differences(stored: Any, requested: Any, prefix: str = "") -> list[str]:
    """Dotted paths where two configurations differ (``a.b: 1 != 2``)."""
    stored, requested = _normalise(stored), _normalise(requested)
    if isinstance(stored, dict) and isinstance(requested, dict):
        diffs: list[str] = []
        for key in sorted(set(stored) | set(requested)):
            path = f"{prefix}.{key}" if prefix else key
            if key not in stored:
                diffs.append(f"{path}: missing in the folder's config")
            elif key not in requested:
                diffs.append(f"{path}: missing in the requested config")
            else:
                diffs.extend(config_differences(stored[key], requested[key], path))
        return diffs
    if stored != requested:
        return [f"{prefix or '<root>'}: {stored!r} != {requested!r}"]
    return []


def _atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    try:  # make the rename itself durable
        dir_fd = os.open(path.parent, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(dir_fd)
    except OSError:
        pass
    finally:
        os.close(dir_fd)


class ResultsDir:
    """Handle on one results folder. Create with :meth:`create` or :meth:`open_for_resume`.

    The evaluation log stays open for appending; call :meth:`close` (or use ``with``).
    """

    def __init__(self, path: Path, config: dict[str, Any], optimizer: Optimizer | None,
                 checkpoint: dict[str, Any] | None) -> None:
        self.path = path
        self.config = config
        self.optimizer = optimizer
        self.checkpoint_data = checkpoint
        self._log: IO[str] | None = open(path / EVALUATIONS_FILE, "a", encoding="utf-8")

    # ------------------------------------------------------------ construction
    @classmethod
    def create(cls, path: str | os.PathLike[str], config: Mapping[str, Any]) -> ResultsDir:
        """Make a new results folder (``path`` must not exist, be an empty folder, or be a results
        folder of a run that never got to log a trial: see :meth:`holds_results`)."""
        folder = Path(path)
        if folder.exists():
            if not folder.is_dir():
                raise ResultsDirError(f"{folder} exists and is not a folder")
            if any(folder.iterdir()):
                if cls._is_results_folder(folder) and not cls.holds_results(folder):
                    _log.info("%s: reusing the results folder of a run that never started", folder)
                else:
                    hint = (" (it is a tfswalk results folder: continue it with --resume)"
                            if (folder / CONFIG_FILE).exists() else "")
                    raise ResultsDirError(f"{folder} is not empty{hint}")
        folder.mkdir(parents=True, exist_ok=True)
        plain = _normalise(dict(config))
        _atomic_write_text(folder / CONFIG_FILE,
                           yaml.safe_dump({"format": FORMAT_TAG, "config": plain}, sort_keys=False))
        (folder / EVALUATIONS_FILE).touch()
        return cls(folder, plain, None, None)

    @classmethod
    def open_for_resume(cls, path: str | os.PathLike[str],
                        config: Mapping[str, Any] | None = None) -> ResultsDir:
        """Open an existing folder; restores :attr:`optimizer` from its checkpoint (None if the run
        stopped before the first generation finished). With ``config``, it must equal the
        stored one (else :class:`ResultsDirError` listing the differences)."""
        folder = Path(path)
        stored = cls.read_config(folder)
        if config is not None:
            diffs = config_differences(stored, dict(config))
            if diffs:
                raise ResultsDirError(f"{folder}: the requested configuration differs from the folder's: "
                                      + "; ".join(diffs))
        checkpoint = None
        optimizer = None
        ckpt_path = folder / CHECKPOINT_FILE
        if ckpt_path.exists():
            try:
                checkpoint = json.loads(ckpt_path.read_text(encoding="utf-8"))
                name = checkpoint.get("optimizer", "ga")  # absent: written before optimisers had names (the GA)
                optimizer = optimizer_from_state(name, checkpoint[name])
            except (OSError, json.JSONDecodeError, KeyError, TypeError, AttributeError, GAStateError,
                    OptimizerStateError) as exc:
                raise ResultsDirError(f"{ckpt_path} is damaged: {exc}") from exc
        return cls(folder, stored, optimizer, checkpoint)

    @staticmethod
    def holds_results(path: str | os.PathLike[str]) -> bool:
        """Whether a results folder holds a checkpoint or a logged trial (else nothing is lost by
        starting it afresh: e.g. a run stopped by a bad template before its first trial)."""
        folder = Path(path)
        if (folder / CHECKPOINT_FILE).exists():
            return True
        try:
            with open(folder / EVALUATIONS_FILE, encoding="utf-8") as fh:
                return any(line.strip() for line in fh)
        except FileNotFoundError:
            return False
        except (OSError, UnicodeDecodeError):
            return True

    @classmethod
    def _is_results_folder(cls, folder: Path) -> bool:
        try:
            cls.read_config(folder)
        except ResultsDirError:
            return False
        return True

    @staticmethod
    def read_config(path: str | os.PathLike[str]) -> dict[str, Any]:
        """The configuration stored in a results folder (ResultsDirError if it is not one)."""
        folder = Path(path)
        cfg_path = folder / CONFIG_FILE
        if not folder.is_dir() or not cfg_path.is_file() or not (folder / EVALUATIONS_FILE).is_file():
            raise ResultsDirError(f"{folder} is not a tfswalk results folder (no {CONFIG_FILE} / {EVALUATIONS_FILE})")
        try:
            data = yaml.safe_load(cfg_path.read_text(encoding="utf-8"))
        except (OSError, yaml.YAMLError) as exc:
            raise ResultsDirError(f"{cfg_path} cannot be read: {exc}") from exc
        if not isinstance(data, dict) or data.get("format") != FORMAT_TAG or not isinstance(data.get("config"), dict):
            raise ResultsDirError(f"{folder} is not a tfswalk results folder ({CONFIG_FILE} lacks "
                                  f"'format: {FORMAT_TAG}')")
        return data["config"]

    # ---------------------------------------------------------------- writing
    def update_config(self, config: Mapping[str, Any]) -> None:
        """Replace the stored configuration (``config.yaml``, atomically): a resume that moved the run
        to another back end stores it, so the next resume goes on there."""
        plain = _normalise(dict(config))
        _atomic_write_text(self.path / CONFIG_FILE,
                           yaml.safe_dump({"format": FORMAT_TAG, "config": plain}, sort_keys=False))
        self.config = plain

    def log_evaluation(self, record: EvaluationRecord) -> None:
        """Append one line to ``evaluations.jsonl`` and flush it."""
        if self._log is None:
            raise ResultsDirError("results folder is closed")
        self._log.write(record.to_json() + "\n")
        self._log.flush()

    def write_checkpoint(self, opt: Optimizer, extra: Mapping[str, Any] | None = None) -> None:
        """Replace ``checkpoint.json`` atomically with the optimiser's state (call after every ``tell``)."""
        if self._log is not None:
            self._log.flush()
            os.fsync(self._log.fileno())
        data: dict[str, Any] = {
            "format": FORMAT_TAG,
            "optimizer": opt.name,
            opt.name: opt.state(),
            "best": {
                "fitness": None if not math.isfinite(opt.best_fitness) else opt.best_fitness,
                "genes": None if opt.best_genes is None else opt.best_genes.tolist(),
                "generation": opt.best_generation,
            },
            "extra": _normalise(dict(extra or {})),
        }
        _atomic_write_text(self.path / CHECKPOINT_FILE, json.dumps(data, indent=1))
        self.optimizer = opt
        self.checkpoint_data = data

    # ---------------------------------------------------------------- reading
    def evaluations(self) -> list[EvaluationRecord]:
        """Every logged evaluation, in order. A damaged line (e.g. cut off by a kill) is skipped with a warning."""
        records: list[EvaluationRecord] = []
        path = self.path / EVALUATIONS_FILE
        with open(path, encoding="utf-8") as fh:
            for lineno, line in enumerate(fh, 1):
                if not line.strip():
                    continue
                try:
                    records.append(EvaluationRecord.from_json(line))
                except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
                    _log.warning("%s:%d: skipping damaged evaluation line: %s", path, lineno, exc)
        return records

    def logged_evaluations(self, generation: int) -> dict[tuple[int, int], EvaluationRecord]:
        """Evaluations of ``generation`` already logged, by (individual, repeat); later lines win."""
        return {(r.individual, r.repeat): r for r in self.evaluations() if r.generation == generation}

    def reusable_evaluations(self, generation: int,
                             population: np.ndarray) -> dict[tuple[int, int], EvaluationRecord]:
        """Logged evaluations of ``generation`` whose genes equal row ``individual`` of ``population``
        exactly (the safe subset to reuse after a resume)."""
        pop = np.asarray(population, dtype=np.float64)
        out: dict[tuple[int, int], EvaluationRecord] = {}
        for key, rec in self.logged_evaluations(generation).items():
            if 0 <= rec.individual < len(pop) and tuple(float(g) for g in pop[rec.individual]) == rec.genes:
                out[key] = rec
        return out

    def close(self) -> None:
        if self._log is not None:
            self._log.close()
            self._log = None

    def __enter__(self) -> ResultsDir:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
