"""Data engine v2: supports and backgrounds, cameras, sensors, procedural families, the wild split."""

import dataclasses
import json

import numpy as np
import pytest
import trimesh
from conftest import box_mesh

import model.data.generate as generate_module
import model.data.objects as objects_module
from model.data.__main__ import main as cli
from model.data.families import FAMILIES, GRASPABLE_EXTENT, HELD_OUT_FAMILIES, RejectedObject, check_object, family_mesh
from model.data.generate import GenerationConfig, SceneGenerator
from model.data.objects import get_object, o3d_mesh, object_family, usable_objects
from model.data.render import cast_rays
from model.data.sensors import SENSORS, Surface, stereo_shadow
from model.data.views import load_view, view_paths
from model.data.world import Part, World, WorldConfig, WorldConfigError, _box, sample_camera_pose, sample_world
from model.geometry.camera import CAMERA_MODELS, RANDOM_FOV_DEG, Intrinsics, sample_camera_intrinsics
from model.geometry.frames import make_transform
from model.geometry.grasp import GraspSet

EVERYTHING = dict(bin_share=1.0, wall_share=1.0, shelf_share=1.0, pedestal_share=1.0, large_box_share=1.0, objects=(2, 2))


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("annotations")


@pytest.fixture(scope="module")
def busy_scene(tmp_path_factory, cache):
    """One scene of the varied world with every kind of part, 2 views at 640x480 (noiseless)."""
    world = dataclasses.replace(
        WorldConfig.named("varied"),
        name="busy",
        cameras=("d435_640x480",),
        sensors=("noiseless",),
        camera_distance=(0.6, 0.9),
        **EVERYTHING,
    )
    out = tmp_path_factory.mktemp("busy")
    generator = SceneGenerator(GenerationConfig(split="train_varied", scenes=1, views=2, num_points=6000, world=world), out, cache)
    manifest = generator.generate(3)
    return generator, out, manifest


def _part_of_each_point(view):
    """Which background part (index into the view's parts) each point's pixel sees, -1 for objects."""
    specs = [get_object(str(name)) for name in view.object_names]
    from model.data.objects import scaled_mesh
    from model.data.world import parts_from_arrays

    objects = [scaled_mesh(spec).transform(pose) for spec, pose in zip(specs, view.object_poses)]
    parts = parts_from_arrays(view.part_names, view.part_shapes, view.part_sizes, view.part_poses)
    hits = cast_rays(objects + [o3d_mesh(p.mesh()) for p in parts], view.intrinsics, view.camera_pose)
    surface = hits.surface.reshape(-1)[view.pixels]
    return np.where(surface >= len(objects), surface - len(objects), -1), [p.name for p in parts]


def test_every_support_and_background_part_is_labelled_background(busy_scene):
    _, out, manifest = busy_scene
    assert set(manifest["world"]["parts"]) >= {"table", "floor", "bin_floor", "bin_wall", "wall", "shelf", "pedestal", "large_box"}
    seen = set()
    for path in view_paths(out):
        view = load_view(path)
        part, names = _part_of_each_point(view)
        on_part = part >= 0
        assert np.all(view.labels.semantic[on_part] == 0) and np.all(view.labels.instance[on_part] == 0)
        assert not np.any(view.labels.graspable[on_part])
        assert np.all(view.labels.semantic[~on_part] == 1), "a point on an object was labelled background"
        seen |= {names[i] for i in np.unique(part[on_part])}
    assert {"table", "bin_wall", "bin_floor"} <= seen, f"the support should be in view, saw {seen}"


def test_bin_walls_and_the_pedestal_collide_with_the_gripper_in_the_labels(busy_scene, gripper):
    generator, _, _ = busy_scene
    camera_pose = np.eye(4)  # the world frame is the camera frame: the support plane is z = 0
    wall = _box("bin_wall", (0.01, 0.4, 0.2), (0.0, 0.0, 0.1))
    pedestal = Part("pedestal", "cylinder", (0.05, 0.05, 0.4), make_transform(np.eye(3), [0.3, 0.0, 0.2]))
    table = _box("table", (1.0, 1.0, 0.02), (0.0, 0.0, -0.01))
    # One grasp of a small object beside each obstacle, its jaws closing across the obstacle, well above the support.
    approach, closing = np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0])
    rotation = np.stack([approach, closing, np.cross(approach, closing)], axis=-1)
    centres = np.array([[0.035, 0.0, 0.12], [0.3 + 0.075, 0.0, 0.25]])
    annotations = [
        GraspSet(
            translations=centre[None],
            rotations=rotation[None],
            widths=np.array([0.08]),
            depths=np.array([0.02]),
            heights=np.array([0.02]),
            scores=np.ones(1),
            object_ids=np.zeros(1, dtype=np.int64),
        )
        for centre in centres
    ]
    meshes = [box_mesh(0.01, centre) for centre in centres]
    poses = np.stack([np.eye(4)] * 2)

    def collision(parts):
        labels = generator.label(centres, np.array([1, 2], np.int16), annotations, meshes, poses, camera_pose, parts)
        assert labels.graspable.all()
        return labels.collision.tolist()

    assert collision([table]) == [False, False]
    assert collision([table, wall, pedestal]) == [True, True]
    assert collision([table, wall]) == [True, False]


def test_camera_poses_and_intrinsics_stay_within_their_ranges():
    config = WorldConfig.named("varied")
    rng = np.random.default_rng(0)
    objects = np.array([[0.1, -0.05, 0.02], [-0.08, 0.12, 0.03]])
    lower, upper = objects.min(axis=0)[:2] - 0.03, objects.max(axis=0)[:2] + 0.03
    for _ in range(300):
        pose = sample_camera_pose(config, rng, objects)
        eye, forward = pose[:3, 3], pose[:3, 2]
        elevation = np.degrees(np.arcsin(-forward[2]))
        assert config.camera_elevation_deg[0] - 1e-6 <= elevation <= config.camera_elevation_deg[1] + 1e-6
        assert np.allclose(pose[:3, :3] @ pose[:3, :3].T, np.eye(3), atol=1e-9) and np.isclose(np.linalg.det(pose[:3, :3]), 1.0)
        # The optical axis reaches the aim point (z in [0, 0.05] over the objects) after the camera distance.
        reach = sorted([(0.05 - eye[2]) / forward[2], -eye[2] / forward[2]])
        low, high = max(reach[0], config.camera_distance[0]), min(reach[1], config.camera_distance[1])
        assert low <= high + 1e-9
        aim = eye + (low + high) / 2 * forward
        assert np.all(aim[:2] >= lower - 0.2 * np.abs(forward[:2]) - 1e-9) and np.all(aim[:2] <= upper + 0.2 * np.abs(forward[:2]) + 1e-9)
    for model, nominal in CAMERA_MODELS.items():
        for _ in range(20):
            intrinsics = sample_camera_intrinsics(rng, model)
            if model == "random":
                fov = np.degrees(2 * np.arctan(intrinsics.width / 2 / intrinsics.fx))
                assert RANDOM_FOV_DEG[0] - 1e-6 <= fov <= RANDOM_FOV_DEG[1] + 1e-6
            else:
                assert (intrinsics.width, intrinsics.height) == (nominal.width, nominal.height)
                assert 0.97 <= intrinsics.fx / nominal.fx <= 1.03 and 0.98 <= intrinsics.cx / nominal.cx <= 1.02


def test_a_camera_never_looks_from_behind_the_wall():
    config = dataclasses.replace(WorldConfig.named("varied"), wall_share=1.0)
    rng = np.random.default_rng(1)
    for _ in range(20):
        world = sample_world(config, rng)
        wall = next(p for p in world.parts if p.name == "wall")
        towards_wall = wall.pose[:2, 3] - world.drop_centre
        pose = sample_camera_pose(config, rng, np.array([[*world.drop_centre, 0.0]]), world.camera_side)
        assert np.dot(pose[:2, 3] - world.drop_centre, towards_wall) < 0


PLANE = (480, 640)
INTRINSICS = Intrinsics(615.0, 615.0, 320.0, 240.0, 640, 480)


def _surface(shape=PLANE, luminance=0.5):
    return Surface(np.ones(shape), np.full(shape, luminance), np.zeros(shape, bool))


@pytest.mark.parametrize(
    "sensor, sigma",
    [("noiseless", lambda z: 0.0), ("realsense", lambda z: 0.0003 + 0.0025 * z**2), ("tof", lambda z: 2 * (0.001 + 0.001 * z))],
)
def test_sensor_noise_on_a_plane_at_two_depths(sensor, sigma):
    rng = np.random.default_rng(0)
    for z in (0.5, 1.0):
        measured = SENSORS[sensor](np.full(PLANE, z), _surface(), INTRINSICS, rng)
        valid = measured > 0
        assert valid.mean() > 0.95
        values = measured[valid]
        assert np.all(np.abs(np.round(values * 1000) - values * 1000) < 1e-3), "depth is quantized to 1 mm"
        expected = np.sqrt(sigma(z) ** 2 + (0.001**2 / 12 if sigma(z) > 0 else 0.0))  # quantization adds 1/12 mm^2
        assert np.std(values) == pytest.approx(expected, rel=0.15, abs=1e-9)
        assert np.median(values) == pytest.approx(z, abs=0.0011)


def _step(foreground_on_right: bool):
    depth = np.full(PLANE, 1.0)
    if foreground_on_right:
        depth[:, 320:] = 0.5
    else:
        depth[:, :320] = 0.5
    return depth


def test_realsense_stereo_shadow_falls_on_one_side_of_an_edge_only():
    rng = np.random.default_rng(0)
    width = int(INTRINSICS.fx * 0.05 * (1 / 0.5 - 1 / 1.0))  # 30 px: the disparity step
    measured = SENSORS["realsense"](_step(True), _surface(), INTRINSICS, rng)
    shadowed = measured[:, 320 - width + 1 : 319] == 0
    assert shadowed.mean() > 0.99, "the background left of a nearer surface is hidden from the second imager"
    mirrored = SENSORS["realsense"](_step(False), _surface(), INTRINSICS, rng)
    assert (mirrored[:, 322 : 320 + width] == 0).mean() < 0.01, "no shadow right of a nearer surface"
    assert stereo_shadow(_step(True), INTRINSICS.fx).sum(axis=1)[0] == pytest.approx(width, abs=1)
    # Away from any edge only the random dropout remains; at the edge pixels themselves half are dropped.
    assert (measured[:, 100:200] == 0).mean() < 0.01
    assert 0.3 < (mirrored[:, 319:321] == 0).mean() < 0.7


def test_tof_flying_pixels_at_an_edge_and_no_shadow():
    rng = np.random.default_rng(0)
    measured = SENSORS["tof"](_step(True), _surface(), INTRINSICS, rng)
    edge = measured[:, 319:321]
    assert (edge == 0).mean() < 0.01, "a ToF camera has no stereo shadow"
    between = (edge > 0.52) & (edge < 0.98)
    assert 0.5 < between.mean() < 0.9, "most edge pixels fly between the two surfaces"
    assert (measured[:, 280:318] == 0).mean() < 0.01


def test_dark_and_shiny_surfaces_drop_out_of_realsense_depth():
    rng = np.random.default_rng(0)
    dark = SENSORS["realsense"](np.full(PLANE, 0.7), _surface(luminance=0.05), INTRINSICS, rng)
    shiny = Surface(np.ones(PLANE), np.full(PLANE, 0.5), np.ones(PLANE, bool))
    glare = SENSORS["realsense"](np.full(PLANE, 0.7), shiny, INTRINSICS, rng)
    assert 0.6 < (dark == 0).mean() < 0.8 and 0.7 < (glare == 0).mean() < 0.9


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_each_family_is_watertight_and_within_the_gripper(family):
    made = 0
    for index in range(12):
        try:
            mesh = family_mesh(f"{family}{index:03d}")
        except RejectedObject:
            continue
        made += 1
        assert mesh.is_watertight and mesh.volume > 0
        assert np.sort(mesh.bounding_box_oriented.primitive.extents)[0] <= GRASPABLE_EXTENT
        assert np.abs(mesh.bounds.mean(axis=0)).max() < 1e-9  # centred
    assert made >= 10, f"{family}: only {made} of 12 objects passed the checks"
    assert np.allclose(family_mesh(f"{family}000").vertices, family_mesh(f"{family}000").vertices), "a name means one mesh"


def test_unusable_objects_are_rejected_with_a_reason():
    open_box = trimesh.creation.box((0.05, 0.05, 0.05))
    open_box.faces = open_box.faces[:-2]
    with pytest.raises(RejectedObject, match="not watertight"):
        check_object(open_box, "open box")
    with pytest.raises(RejectedObject, match="exceeds the gripper"):
        check_object(trimesh.creation.box((0.2, 0.2, 0.2)), "crate")
    with pytest.raises(KeyError, match="not a procedural object name"):
        family_mesh("spaceship001")


def test_a_rejected_object_is_counted_in_the_scene_manifest(tmp_path, cache, monkeypatch):
    monkeypatch.setattr(objects_module, "FAMILY_MESH_DIR", tmp_path / "meshes")  # box999: outside every split's pool
    monkeypatch.setitem(FAMILIES, "box", lambda rng: __import__("manifold3d").Manifold.cube((0.2, 0.2, 0.2), True))
    good = [spec for spec in usable_objects("novel") if spec.name == "toy_cube"]
    monkeypatch.setattr(generate_module, "usable_objects", lambda split: (get_object("box999"), *good))
    generator = SceneGenerator(
        GenerationConfig(split="train_varied", scenes=1, views=1, num_points=2000, min_objects=2, max_objects=2), tmp_path / "out", cache
    )
    manifest = generator.generate(0)
    reasons = [item["reason"] for item in manifest["skipped"] if item["what"] == "box999"]
    assert reasons and "rejected" in reasons[0] and "exceeds the gripper" in reasons[0]
    assert json.loads((tmp_path / "out" / "scene_000000.json").read_text())["skipped"] == manifest["skipped"]


def test_the_same_seed_gives_the_same_view(tmp_path, cache):
    config = GenerationConfig(split="wild", scenes=1, views=1, num_points=3000, max_objects=3)
    for name in ("a", "b"):
        SceneGenerator(config, tmp_path / name, cache).generate(0)
    (first,), (second,) = view_paths(tmp_path / "a"), view_paths(tmp_path / "b")
    with np.load(first) as a, np.load(second) as b:
        assert a.files == b.files
        for key in a.files:
            assert np.array_equal(a[key], b[key], equal_nan=a[key].dtype.kind == "f"), key
        assert str(a["world"]) == "wild" and str(a["sensor"]) in ("noiseless", "tof")


def test_wild_shares_no_object_family_with_training():
    wild = {object_family(spec.name) for spec in usable_objects("wild")}
    for split in ("train", "train_varied"):
        assert not wild & {object_family(spec.name) for spec in usable_objects(split)}, split
    assert set(HELD_OUT_FAMILIES) <= wild and "blob" not in wild


def test_classic_world_draws_nothing_and_keeps_the_first_engines_table():
    rng = np.random.default_rng(5)
    state = rng.bit_generator.state
    world = sample_world(WorldConfig.named("classic"), rng)
    assert rng.bit_generator.state == state
    assert isinstance(world, World) and [p.name for p in world.parts] == ["table"] and world.drop_half == 0.12


@pytest.mark.parametrize(
    "change, field",
    [
        ({"bin_wall_height": (-0.05, 0.1)}, "bin_wall_height"),
        ({"camera_distance": (0.1, 1.0)}, "camera_distance"),
        ({"sensors": ("lidar",)}, "sensors"),
        ({"cameras": ("pinhole9000",)}, "cameras"),
        ({"bin_share": 1.5}, "bin_share"),
        ({"table_side": (2.0, 1.0)}, "table_side"),
    ],
)
def test_a_world_outside_its_ranges_is_refused_naming_the_field(change, field):
    with pytest.raises(WorldConfigError, match=field):
        dataclasses.replace(WorldConfig.named("varied"), **change)


def test_unknown_world_fields_and_names_are_refused(tmp_path, capsys):
    with pytest.raises(WorldConfigError, match="unknown fields"):
        WorldConfig.from_dict({"name": "x", "bin_height": 0.1})
    with pytest.raises(SystemExit, match="unknown world 'moon'"):
        cli(["generate", "--split", "wild", "--scenes", "1", "--out", str(tmp_path), "--world", "moon"])
