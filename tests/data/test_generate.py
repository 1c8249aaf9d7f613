"""The data engine end to end: determinism, sharding, resuming, and the bad-input skips."""

import json
import logging

import numpy as np
import pytest

import model.data.generate as generate_module
from model.data.__main__ import main as cli
from model.data.generate import GenerationConfig, SceneGenerator, scene_seed, shard_indices
from model.data.objects import get_object, load_mesh, usable_objects
from model.data.scenes import PhysicsExploded, TableSimulation, build_scene
from model.data.views import load_view, view_paths
from model.geometry.frames import look_at
from model.storage import atomic_save_npz

SMALL = dict(split="novel", scenes=2, views=1, seed=7, num_points=3000, max_objects=3, resolution="640x480")


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("annotations")


def _arrays(directory):
    result = {}
    for path in view_paths(directory):
        with np.load(path) as stored:
            result[path.name] = {key: stored[key] for key in stored.files}
    return result


def test_shards_union_equals_the_unsharded_run_and_reruns_skip(tmp_path, cache):
    whole = SceneGenerator(GenerationConfig(**SMALL), tmp_path / "whole", cache)
    for index in range(2):
        whole.generate(index)
    for part in (0, 1):
        sharded = SceneGenerator(GenerationConfig(**SMALL), tmp_path / "sharded", cache)
        for index in shard_indices(2, (part, 2)):
            sharded.generate(index)
    first, second = _arrays(tmp_path / "whole"), _arrays(tmp_path / "sharded")
    assert first and first.keys() == second.keys()
    for name in first:
        for key in first[name]:
            np.testing.assert_array_equal(first[name][key], second[name][key], err_msg=f"{name}:{key}")
    # a rerun finds the manifests and writes nothing
    stamps = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "whole").iterdir()}
    whole.generate(0)
    assert stamps == {p.name: p.stat().st_mtime_ns for p in (tmp_path / "whole").iterdir()}


def test_cli_generate_resumes(tmp_path, cache, capsys):
    args = [
        "generate",
        "--split",
        "novel",
        "--scenes",
        "1",
        "--views",
        "1",
        "--num-points",
        "2000",
        "--resolution",
        "1280x720",
        "--out",
        str(tmp_path),
        "--cache",
        str(cache),
    ]
    assert cli(args) == 0
    assert "1 scenes to generate" in capsys.readouterr().out
    view = load_view(view_paths(tmp_path)[0])
    assert view.depth_image.shape == (720, 1280)
    assert cli(args) == 0
    assert "0 scenes to generate" in capsys.readouterr().out


def test_bad_shard_is_refused():
    with pytest.raises(SystemExit):
        cli(["generate", "--split", "train", "--scenes", "2", "--out", "x", "--shard", "2/2"])
    with pytest.raises(ValueError, match="shard"):
        shard_indices(4, (3, 2))


def test_splits_and_seeds_give_disjoint_scenes():
    train = {scene_seed("train", 0, i) for i in range(1000)}
    seen = {scene_seed("seen", 0, i) for i in range(1000)}
    assert len(train) == 1000 and not train & seen
    names = {s.name for s in usable_objects("train")}
    assert not names & {s.name for s in usable_objects("similar")}
    assert not names & {s.name for s in usable_objects("novel")}


def test_unreadable_mesh_is_skipped_with_a_reason(tmp_path, caplog):
    broken = tmp_path / "broken.obj"
    broken.write_text("v nan nan nan\nv nan nan nan\nv nan nan nan\nf 1 2 3\n")
    with pytest.raises(ValueError, match="unreadable"):
        load_mesh(broken)
    # pybullet_data really ships one such mesh: random_urdfs/168 has NaN vertices
    with caplog.at_level(logging.WARNING):
        usable_objects.cache_clear()
        names = {s.name for s in usable_objects("train")}
    assert "blob168" not in names and len(names) == 699
    assert "blob168" in caplog.text


def test_exploding_physics_is_detected():
    with TableSimulation() as simulation:
        body = simulation.add_object(get_object("toy_cube"), np.array([0, 0, 0.1]), np.eye(3))
        import pybullet

        pybullet.resetBaseVelocity(body, [500.0, 0, 0], physicsClientId=simulation.client)
        with pytest.raises(PhysicsExploded):
            simulation.step(10)
            simulation.check_sane()


def test_rejected_scene_and_invisible_view_are_logged_in_the_manifest(tmp_path, cache, monkeypatch):
    def explode(*args, **kwargs):
        raise PhysicsExploded("diverged")

    monkeypatch.setattr(generate_module, "build_scene", explode)
    generator = SceneGenerator(GenerationConfig(**SMALL), tmp_path / "a", cache)
    manifest = generator.generate(0)
    assert manifest["views"] == [] and "physics" in manifest["skipped"][-1]["reason"]
    assert json.loads((tmp_path / "a" / "scene_000000.json").read_text()) == manifest

    monkeypatch.setattr(generate_module, "build_scene", build_scene)
    # a camera looking up at the sky sees no object
    monkeypatch.setattr(
        generate_module, "sample_viewpoint", lambda rng, centre: look_at(np.array([0, 0, 0.5]), np.array([0, 0, 2.0]), up=(0, 1, 0))
    )
    manifest = SceneGenerator(GenerationConfig(**SMALL), tmp_path / "b", cache).generate(0)
    assert manifest["views"] == [] and manifest["skipped"][-1]["reason"] == "no visible object"
    assert not view_paths(tmp_path / "b")


def test_atomic_write_leaves_nothing_behind_on_failure(tmp_path):
    class Unsaveable:
        def __array__(self, *args, **kwargs):
            raise RuntimeError("disk on fire")

    with pytest.raises(RuntimeError):
        atomic_save_npz(tmp_path / "view.npz", data=Unsaveable())
    assert list(tmp_path.iterdir()) == []
