"""The AP benchmark: views -> predictions (timed) -> per-view scores, all as files.

Two phases, so that timings are clean and scoring can be parallel:

1. ``predict``: every method on every selected view, one after another in this process (each
   method's wall time per view is measured in the same run, on the same machine). Grasps are saved
   as graspnetAPI GraspGroup arrays, ``predictions/<method>/<split>/<view>.npy``; the times go to
   ``predictions.csv``.
2. ``score``: each saved prediction is scored (graspnetAPI's ``eval_grasp`` or the fast scorer) in
   a process pool over views; ``scores_<scorer>.csv`` gets AP, AP_0.8 and AP_0.4 per view and
   ``precision/<scorer>/...npy`` the Precision@k matrix (k x mu) behind them.

Both phases skip what their CSV already holds, so an interrupted run continues where it stopped.
``time_methods`` (the ``timing`` stage) re-times each method on a few views with the machine idle.
"""

from __future__ import annotations

import logging
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from model.data.views import load_view, view_paths
from model.evaluation.ap.precision import precision_at_k, summarize
from model.evaluation.ap.scene_model import SceneModel
from model.evaluation.ap.scorer import label_grasps, select_for_evaluation
from model.evaluation.peers import Frame, Method
from model.evaluation.records import CsvLog
from model.geometry.grasp import GraspSet
from model.storage import atomic_target

log = logging.getLogger(__name__)
SCORERS = ("graspnet", "fast")
PREDICTION_COLUMNS = ["method", "split", "view", "seconds", "grasps"]
TIMING_COLUMNS = ["method", "split", "view", "seconds"]
# same_label / same_success: on graspnetAPI-scored views, how many grasps the fast scorer labels alike.
SCORE_COLUMNS = ["method", "split", "view", "evaluated", "successes", "same_label", "same_success", "AP", "AP0.8", "AP0.4"]


@dataclass(frozen=True)
class ViewSet:
    split: str
    paths: tuple[Path, ...]


def select_views(directory: Path, split: str, scenes: int, views_per_scene: int) -> ViewSet:
    """The first ``views_per_scene`` views of the first ``scenes`` scenes that have views (fixed order)."""
    by_scene: dict[str, list[Path]] = {}
    for path in view_paths(directory):
        by_scene.setdefault(path.name.split("_view_")[0], []).append(path)
    chosen = [p for scene in sorted(by_scene)[:scenes] for p in by_scene[scene][:views_per_scene]]
    return ViewSet(split, tuple(chosen))


def prediction_path(out: Path, method: str, split: str, view: Path) -> Path:
    return out / "predictions" / method / split / f"{view.stem}.npy"


def _pending(log_file: CsvLog, view_sets: list[ViewSet], methods: dict[str, Method], views_per_split: int | None = None):
    """(name, method, split, view path) of every prediction that ``log_file`` does not hold yet."""
    done = {(r["method"], r["split"], r["view"]) for r in log_file.rows()}
    for name, method in methods.items():
        for views in view_sets:
            for path in views.paths[:views_per_split]:
                if (name, views.split, path.stem) not in done:
                    yield name, method, views.split, path


def _timed(method: Method, path: Path) -> tuple[GraspSet, float]:
    frame = Frame.from_view(load_view(path))
    started = time.perf_counter()
    grasps = method(frame)
    return grasps, time.perf_counter() - started


def predict(out: Path, view_sets: list[ViewSet], methods: dict[str, Method]) -> None:
    log_file = CsvLog(out / "predictions.csv", PREDICTION_COLUMNS)
    for name, method, split, path in _pending(log_file, view_sets, methods):
        grasps, seconds = _timed(method, path)
        with atomic_target(prediction_path(out, name, split, path)) as temporary, open(temporary, "wb") as stream:
            np.save(stream, grasps.to_graspnet_array())
        log_file.append(method=name, split=split, view=path.stem, seconds=seconds, grasps=len(grasps))
        log.info("%s %s %s: %d grasps in %.2f s", name, split, path.stem, len(grasps), seconds)


def time_methods(out: Path, view_sets: list[ViewSet], methods: dict[str, Method], views_per_split: int) -> None:
    """The ``timing`` stage: each method's wall time on the first views of each split, into
    ``timing.csv``. Run it with the machine otherwise idle; ``predict`` times whatever load the
    run had (e.g. the simulation running beside it), so the report prefers these."""
    log_file = CsvLog(out / "timing.csv", TIMING_COLUMNS)
    for name, method, split, path in _pending(log_file, view_sets, methods, views_per_split):
        _, seconds = _timed(method, path)
        log_file.append(method=name, split=split, view=path.stem, seconds=seconds)
        log.info("timing %s %s %s: %.2f s", name, split, path.stem, seconds)


def score_view(task: tuple[str, Path, Path]) -> dict:
    """Precision@k matrix, grasps evaluated and successes of one saved prediction; on the
    graspnetAPI scorer also how many of its labels the fast scorer reproduces on the same grasps."""
    scorer, view_path, prediction = task
    grasps = GraspSet.from_graspnet_array(np.load(prediction, allow_pickle=False))
    scene = SceneModel.from_view(load_view(view_path))
    if scorer == "graspnet":
        from model.evaluation.ap.graspnet_adapter import graspnet_eval_view

        evaluated, labels = graspnet_eval_view(grasps, scene)
        fast = label_grasps(evaluated, scene)
        same_label, same_success = int(np.sum(np.isclose(fast, labels))), int(np.sum((fast > 0) == (labels > 0)))
    else:
        labels = label_grasps(select_for_evaluation(grasps, scene), scene)
        same_label = same_success = len(labels)
    return {
        "precision": precision_at_k(labels),
        "evaluated": len(labels),
        "successes": int(np.sum(labels > 0)),
        "same_label": same_label,
        "same_success": same_success,
    }


def score(out: Path, view_sets: list[ViewSet], methods: list[str], scorer: str, workers: int = 2) -> None:
    if scorer not in SCORERS:
        raise ValueError(f"scorer must be one of {SCORERS}, got {scorer!r}")
    log_file = CsvLog(out / f"scores_{scorer}.csv", SCORE_COLUMNS)
    done = {(r["method"], r["split"], r["view"]) for r in log_file.rows()}
    keys, tasks = [], []
    for name in methods:
        for views in view_sets:
            for path in views.paths:
                prediction = prediction_path(out, name, views.split, path)
                if (name, views.split, path.stem) not in done and prediction.exists():
                    keys.append((name, views.split, path.stem))
                    tasks.append((scorer, path, prediction))
    with ProcessPoolExecutor(max_workers=workers) as pool:
        for (name, split, stem), result in zip(keys, pool.map(score_view, tasks)):
            precision = result.pop("precision")
            target = out / "precision" / scorer / name / split / f"{stem}.npy"
            with atomic_target(target) as temporary, open(temporary, "wb") as stream:
                np.save(stream, precision)
            summary = summarize([precision])
            log_file.append(
                method=name, split=split, view=stem, **result, AP=summary["AP"], **{"AP0.8": summary["AP0.8"], "AP0.4": summary["AP0.4"]}
            )


def precision_paths(out: Path, scorer: str, method: str, split: str) -> list[Path]:
    return sorted((out / "precision" / scorer / method / split).glob("*.npy"))


def load_precisions(out: Path, scorer: str, method: str, split: str) -> list[np.ndarray]:
    return [np.load(p) for p in precision_paths(out, scorer, method, split)]
