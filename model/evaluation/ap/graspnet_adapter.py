"""graspnetAPI's own evaluation (``graspnetAPI.utils.eval_utils.eval_grasp``), run unmodified.

graspnetAPI 1.2.11 is installed with ``--no-deps`` (its pins, numpy==1.20.3 among them, do not
install on Python 3.11), plus the modules it really imports (see ``requirements/eval.lock``). Two things
are restored here at import time instead of editing its code:

* numpy aliases removed in numpy 1.24 (``np.int``, ``np.float``, ...), which dex-net's meshpy uses;
* the package is entered below its ``__init__``, which imports the dataset loader, plotting and
  other modules the scorer never needs: ``graspnetAPI`` is registered as a bare namespace over the
  installed folder, so ``graspnetAPI.grasp`` and ``graspnetAPI.utils.eval_utils`` import alone.
"""

from __future__ import annotations

import importlib.util
import logging
import sys
import types
from functools import lru_cache

import numpy as np

from model.evaluation.ap.scene_model import SceneModel, export_dexnet_model
from model.geometry.grasp import GraspSet

REMOVED_NUMPY_ALIASES = {"int": int, "float": float, "bool": bool, "object": object, "str": str, "complex": complex}


def _import_graspnet_api():
    for name, alias in REMOVED_NUMPY_ALIASES.items():
        if name not in np.__dict__:
            setattr(np, name, alias)
    if "graspnetAPI" not in sys.modules:
        spec = importlib.util.find_spec("graspnetAPI")
        if spec is None:
            raise ImportError("graspnetAPI is not installed: `make install` installs it (pip --no-deps)")
        package = types.ModuleType("graspnetAPI")
        package.__path__ = list(spec.submodule_search_locations)
        sys.modules["graspnetAPI"] = package
    logging.disable(logging.WARNING)  # autolab_core warns at import that ROS is absent: expected here
    try:
        from graspnetAPI.grasp import GraspGroup
        from graspnetAPI.utils import config, eval_utils
    finally:
        logging.disable(logging.NOTSET)
    return GraspGroup, eval_utils, config


@lru_cache(maxsize=128)
def _dexnet_model(name: str):
    _, eval_utils, _ = _import_graspnet_api()
    return eval_utils.load_dexnet_model(str(export_dexnet_model(name)))


def graspnet_eval_view(grasps: GraspSet, scene: SceneModel, max_width: float = 0.1) -> tuple[GraspSet, np.ndarray]:
    """graspnetAPI's verdict on one view's grasps.

    Returns the grasps it evaluated, sorted by confidence as graspnetAPI's ``eval_scene`` sorts
    them, with ``object_ids`` set to the object each was assigned to (index into the scene), and
    each one's label: the smallest friction coefficient in {0.2, ..., 1.2} at which dex-net finds
    force closure, or -1 (collision, empty or no closure).
    """
    GraspGroup, eval_utils, config = _import_graspnet_api()
    rows = grasps.to_graspnet_array()
    rows[:, 1] = np.clip(rows[:, 1], 0.0, max_width)  # eval_scene clips widths the same way
    if len(rows) == 0:
        return GraspSet.empty(), np.zeros(0)
    dexnet_models = [_dexnet_model(name) for name in scene.names]
    grasp_list, score_list, _ = eval_utils.eval_grasp(
        GraspGroup(rows),
        scene.model_points,
        dexnet_models,
        list(scene.poses),
        config.get_config(),
        table=scene.table_points,
        voxel_size=0.008,
        TOP_K=50,
    )
    evaluated = [GraspSet.from_graspnet_array(rows_i) for rows_i in grasp_list]
    for index, group in enumerate(evaluated):
        group.object_ids[:] = index
    evaluated = GraspSet.concatenate(evaluated)
    labels = np.concatenate([np.asarray(s, dtype=np.float64).reshape(-1) for s in score_list])
    order = np.argsort(-evaluated.scores, kind="stable")
    return evaluated[order], labels[order]
