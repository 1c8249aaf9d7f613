"""Upgrading a view file of an older format in place, and the label-quality figures."""

import numpy as np
import pytest

from model.data.__main__ import main as cli
from model.data.label_quality import label_quality
from model.data.views import FORMAT_VERSION, ViewFormatError, load_view
from model.training.dataset import ViewDataset


def _write_format_1(source, target):
    """What the data engine wrote before candidates: no candidate table, format_version 1."""
    with np.load(source) as stored:
        arrays = {key: stored[key] for key in stored.files if key != "label_candidates" and not key.startswith("candidate_")}
    arrays["format_version"] = np.int64(1)
    np.savez_compressed(target, **arrays)


@pytest.mark.slow
def test_relabel_upgrades_an_old_view_to_what_generation_writes(tmp_path):
    """A view of format 1 relabelled in place equals the same view as the data engine writes it
    now, on this machine: the physics and the grasp annotation differ in their last digits between
    CPUs, so the committed sample cannot be the reference (it regenerates bit for bit only on a
    machine like the one that wrote it)."""
    cache = tmp_path / "cache"
    assert cli(["sample", "--views", "1", "--out", str(tmp_path / "fresh"), "--cache", str(cache)]) == 0
    fresh = sorted((tmp_path / "fresh").glob("scene_*_view_*.npz"))[0]
    old = tmp_path / "views" / fresh.name
    old.parent.mkdir()
    _write_format_1(fresh, old)
    with pytest.raises(ViewFormatError, match="relabel"):
        load_view(old)
    with pytest.raises(ViewFormatError, match="format 1"):
        ViewDataset([old], 1024)[0]
    assert cli(["relabel", "--dir", str(old.parent), "--cache", str(cache)]) == 0
    upgraded, regenerated = load_view(old), load_view(fresh)
    with np.load(old) as stored:
        assert int(stored["format_version"]) == FORMAT_VERSION
    np.testing.assert_array_equal(upgraded.labels.candidates, regenerated.labels.candidates)
    np.testing.assert_array_equal(upgraded.labels.graspable, regenerated.labels.graspable)
    np.testing.assert_allclose(upgraded.labels.table.approach, regenerated.labels.table.approach, atol=1e-6)
    np.testing.assert_array_equal(upgraded.depth_image, regenerated.depth_image)


def test_candidates_are_near_good_grasps_of_their_own_point(sample_paths):
    view = load_view(sample_paths[0])
    labels, table = view.labels, view.labels.table
    graspable = np.flatnonzero(labels.graspable)
    rows = labels.candidates[graspable]
    valid = rows >= 0
    assert valid[:, 0].all() and not (labels.candidates[~labels.graspable] >= 0).any()
    # candidate 0 is the primary grasp of the per-point fields
    np.testing.assert_allclose(table.approach[rows[:, 0]], labels.approach[graspable])
    # every candidate lies within the mapping radius, scores within the margin of the primary's
    point_index = np.repeat(graspable, valid.sum(axis=1))
    distance = np.linalg.norm(table.translation[rows[valid]] - view.points[point_index], axis=1)
    assert distance.max() <= 0.015 + 1e-5
    primary_score = np.repeat(table.score[rows[:, 0]], valid.sum(axis=1))
    assert np.all(table.score[rows[valid]] >= primary_score - 0.1 - 1e-5)
    assert np.median(valid.sum(axis=1)) > 2  # more than one grasp per point, as the loss needs


def test_label_quality_of_the_committed_sample_meets_the_coherence_target(sample_paths):
    figures = [label_quality(load_view(path).points, load_view(path).labels) for path in sample_paths]
    assert np.median([f["mask_agreement"] for f in figures]) >= 0.95
    assert np.median([f["neighbour_approach_deg"] for f in figures]) < 5.0
