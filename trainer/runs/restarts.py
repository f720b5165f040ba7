"""Several independent runs of the optimiser, and the best of them: what ``tfswalk train`` runs.

A run of the paper's GA converges on the basin its first generations find (its mutation rate is
0.06), so two seeds can end 0.15 m/s apart. ``TrainConfig.restarts`` runs N of them with the
seeds ``seed``, ``seed + 1``, ... (each a whole results folder of its own, ``OUT/seed-S``, with
its final re-evaluation) and keeps the gait whose final re-evaluation fell the fewest times, then
had the best mean fitness: a choice made on the stub alone, like the final pick inside a run.

``OUT`` holds ``restarts.yaml`` (the settings), one folder per run, and the kept run's
``best.yaml``, ``final_candidates.json`` and ``fitness.png`` with a ``report.txt`` and
``summary.json`` that list every run. ``restarts`` 1 is one run straight in ``OUT``, as before.
A killed run continues with ``--resume OUT``: finished runs are read back, the one in progress
resumes, the rest start.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import shutil
import sys
from collections.abc import Collection, Mapping, Sequence
from pathlib import Path
from typing import IO, Any

import yaml

from trainer.runs.checkpoint import CONFIG_FILE, ResultsDir, ResultsDirError
from trainer.runs.config import TrainConfig
from trainer.runs.final_pick import fewest_falls_then_best
from trainer.runs.training import resume_differences, run_training

__all__ = ["RESTARTS_FILE", "is_restarts_folder", "pick_restart", "restart_folder", "train"]

log = logging.getLogger(__name__)

#: the settings file of a folder of restarts (``{"format": ..., "train": TrainConfig dict}``)
RESTARTS_FILE = "restarts.yaml"
RESTARTS_FORMAT = "tfswalk-restarts/1"
#: what the kept run's folder gives the parent folder
KEPT_FILES = ("best.yaml", "final_candidates.json", "fitness.png")


def is_restarts_folder(path: str | Path) -> bool:
    """Whether ``path`` is a folder of restarts (it holds :data:`RESTARTS_FILE`)."""
    return (Path(path) / RESTARTS_FILE).is_file()


def restart_folder(out: Path, cfg: TrainConfig, index: int) -> Path:
    """The results folder of run ``index`` (0-based) of ``cfg``'s restarts: ``OUT/seed-S``."""
    return out / f"seed-{cfg.seed + index}"


def pick_restart(summaries: Sequence[Mapping[str, Any]]) -> int:
    """Index of the run whose final re-evaluation fell the fewest times, then had the best mean
    fitness (a run without one last); ties: the earlier (:func:`~trainer.runs.final_pick.fewest_falls_then_best`)."""
    return fewest_falls_then_best([int(s.get("final_falls", 0)) for s in summaries],
                                  [float(s.get("fitness", math.nan)) for s in summaries])


def _read_settings(out: Path) -> TrainConfig:
    try:
        data = yaml.safe_load((out / RESTARTS_FILE).read_text(encoding="utf-8"))
        if not isinstance(data, dict) or data.get("format") != RESTARTS_FORMAT:
            raise ValueError(f"not a {RESTARTS_FORMAT} file")
        return TrainConfig.from_dict(data["train"])
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError) as exc:
        raise ResultsDirError(f"{out / RESTARTS_FILE}: cannot be read as the settings of restarts: {exc}") from None


def _create(out: Path, cfg: TrainConfig) -> None:
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        hint = " (continue it with --resume)" if is_restarts_folder(out) or (out / CONFIG_FILE).exists() else ""
        raise ResultsDirError(f"{out} is not empty{hint}; give a new folder with --out")
    out.mkdir(parents=True, exist_ok=True)
    text = yaml.safe_dump({"format": RESTARTS_FORMAT, "train": cfg.to_dict()}, sort_keys=False)
    (out / RESTARTS_FILE).write_text(text, encoding="utf-8")


def train(cfg: TrainConfig, out_dir: str | Path, *, resume: bool = False, stream: IO[str] = sys.stderr,
          given: Collection[str] | None = None, **kwargs: Any) -> dict[str, Any]:
    """Run (or resume) ``cfg.run_count`` runs of the optimiser into ``out_dir`` and keep the best
    (see the module docstring); returns the kept run's summary with ``restarts`` (every run's
    seed, folder, fitness, speed and falls) and ``kept_seed``. ``kwargs`` go to each
    :func:`~trainer.runs.training.run_training`. One restart (and a resumed single run) is
    :func:`run_training` itself."""
    out = Path(out_dir)
    if resume and not is_restarts_folder(out):
        return run_training(cfg, out, resume=True, stream=stream, given=given, **kwargs)
    if not resume and cfg.run_count == 1:
        return run_training(cfg, out, stream=stream, given=given, **kwargs)
    if resume:
        stored = _read_settings(out)
        diffs = [d for d in resume_differences(stored, cfg, given) if not d.startswith(("seed", "restarts"))]
        if diffs:
            log.warning("resuming %s with its stored settings; ignored: %s", out, "; ".join(diffs))
        requested, cfg = cfg, stored
    else:
        requested = cfg
        _create(out, cfg)
    inner_given = None if given is None else set(given) - {"seed", "restarts"}
    summaries: list[dict[str, Any]] = []
    for k in range(cfg.run_count):
        folder = restart_folder(out, cfg, k)
        one = dataclasses.replace(cfg, seed=cfg.seed + k, restarts=1)
        ask = dataclasses.replace(requested, seed=one.seed, restarts=1) if resume else one
        again = resume and (folder / CONFIG_FILE).exists() and ResultsDir.holds_results(folder)
        stream.write(f"run {k + 1} of {cfg.run_count} (seed {one.seed}): {folder}\n")
        stream.flush()
        summary = run_training(ask if again else one, folder, resume=again, stream=stream,
                               given=inner_given, **kwargs)
        summaries.append(summary)
    kept = pick_restart(summaries)
    return _write_kept(out, cfg, summaries, kept)


def _write_kept(out: Path, cfg: TrainConfig, summaries: Sequence[Mapping[str, Any]], kept: int) -> dict[str, Any]:
    """Copy the kept run's gait and files to ``out``; its report and summary with every run listed."""
    source = restart_folder(out, cfg, kept)
    for name in KEPT_FILES:
        if (source / name).exists():
            shutil.copyfile(source / name, out / name)
    runs = [{"seed": cfg.seed + k, "folder": restart_folder(out, cfg, k).name,
             "fitness": s.get("fitness"), "speed_m_s": s.get("speed_m_s"), "final_falls": s.get("final_falls"),
             "train_wall_s": s.get("train_wall_s")} for k, s in enumerate(summaries)]
    summary = {k: v for k, v in summaries[kept].items() if k != "finished_before"}
    summary.update(restarts=runs, kept_seed=cfg.seed + kept,
                   train_wall_s=sum(float(r["train_wall_s"] or 0.0) for r in runs),
                   trials=sum(int(s.get("trials", 0)) for s in summaries))
    lines = [f"{len(runs)} runs of the optimiser (seeds {runs[0]['seed']}-{runs[-1]['seed']}); kept the one "
             "whose final re-evaluation fell the fewest times, then had the best mean fitness:"]
    for k, r in enumerate(runs):
        mark = "kept" if k == kept else "    "
        lines.append(f"  {mark} seed {r['seed']}: fitness {float(r['fitness']):.3f}, speed {float(r['speed_m_s']):.3f} "
                     f"m/s, {r['final_falls']} fell  ({r['folder']}/)")
    report = (source / "report.txt").read_text(encoding="utf-8")
    (out / "report.txt").write_text(report + "\n" + "\n".join(lines) + "\n", encoding="utf-8")
    (out / "summary.json").write_text(json.dumps(summary, indent=1), encoding="utf-8")
    if all(s.get("finished_before") for s in summaries):
        summary["finished_before"] = True
        summary["generations_done"] = summaries[kept].get("generations_done")
    return summary
