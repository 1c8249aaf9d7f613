import numpy as np
import open3d as o3d

from model.geometry.pointcloud import NORMAL_NEIGHBOURS, NORMAL_RADIUS, estimate_normals


def _scene(seed=0):
    """A table patch and a box seen from a camera 0.6 m away: planes meeting at edges."""
    rng = np.random.default_rng(seed)
    table = np.column_stack([rng.uniform(-0.2, 0.2, 12000), rng.uniform(-0.15, 0.15, 12000), np.full(12000, 0.7)])
    top = np.column_stack([rng.uniform(-0.05, 0.05, 3000), rng.uniform(-0.04, 0.04, 3000), np.full(3000, 0.62)])
    side = np.column_stack([np.full(2000, -0.05), rng.uniform(-0.04, 0.04, 2000), rng.uniform(0.62, 0.7, 2000)])
    return np.vstack([table, top, side]) + rng.normal(0, 0.0005, (17000, 3))


def test_normals_match_open3d_hybrid_search_and_face_the_camera():
    points = _scene()
    normals = estimate_normals(points)
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=NORMAL_RADIUS, max_nn=NORMAL_NEIGHBOURS))
    cloud.orient_normals_towards_camera_location(np.zeros(3))
    agreement = np.sum(normals * np.asarray(cloud.normals), axis=1)
    assert np.percentile(agreement, 1) > 0.999  # same neighbourhoods, same plane fits, same sign
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-5)
    assert np.all(np.sum(normals * -points, axis=1) >= 0)
    table = np.abs(points[:, 2] - 0.7) < 0.002
    assert np.median(normals[table][:, 2]) < -0.999  # the table faces the camera: -z


def test_isolated_points_get_the_direction_to_the_camera():
    points = np.array([[0.0, 0.0, 0.5], [0.3, 0.0, 0.5], [0.0, 0.3, 0.8]])
    normals = estimate_normals(points)
    expected = -points / np.linalg.norm(points, axis=1, keepdims=True)
    np.testing.assert_allclose(normals, expected, atol=1e-6)


def test_image_grid_normals_agree_with_the_k_d_tree_ones_on_a_rendered_view(view):
    """Normals from the depth image's grid (organized clouds) against the k-d tree path on the
    committed sample view: the median angle between them stays under 10 degrees."""
    from model.geometry.pointcloud import estimate_normals, grid_normals, sample_indices
    from model.pipeline.observation import Observation

    observation = Observation.from_rgbd(view.depth_metres, view.color_image, view.intrinsics)
    chosen = sample_indices(len(observation.points), 20000, np.random.default_rng(0))
    from_grid = grid_normals(observation.points, observation.pixels, view.intrinsics, chosen)
    from_tree = estimate_normals(observation.points[chosen])
    assert np.allclose(np.linalg.norm(from_grid, axis=1), 1.0, atol=1e-4)
    assert np.all(np.sum(from_grid * -observation.points[chosen], axis=1) >= 0), "turned toward the camera"
    angles = np.degrees(np.arccos(np.clip(np.abs(np.sum(from_grid * from_tree, axis=1)), 0, 1)))
    assert np.median(angles) < 10.0


def test_image_grid_normals_of_a_tilted_plane():
    from model.geometry.camera import Intrinsics, backproject
    from model.geometry.pointcloud import grid_normals

    intrinsics = Intrinsics(600.0, 600.0, 320.0, 240.0, 640, 480)
    normal = np.array([0.0, -np.sin(np.radians(30)), -np.cos(np.radians(30))])  # a table seen 30 degrees from above
    u, v = np.meshgrid(np.arange(640.0), np.arange(480.0))
    rays = np.stack([(u - 320) / 600, (v - 240) / 600, np.ones_like(u)], -1)
    depth = -0.7 / (rays @ normal)  # the plane normal . x = 0.7 * ... through (0, 0, 0.7 / cos 30)
    points = backproject(depth, intrinsics).reshape(-1, 3)
    pixels = np.arange(len(points))
    keep = np.random.default_rng(1).choice(len(points), 5000, replace=False)
    keep[0] = 0  # a corner pixel: some neighbours fall outside the image
    normals = grid_normals(points, pixels, intrinsics, keep)
    assert np.degrees(np.arccos(np.clip(normals @ normal, -1, 1))).max() < 1.0


def test_closed_form_least_eigenvectors_match_eigh():
    """The plane fits' closed-form eigenvector against numpy's eigh: on random covariances, on
    plane-like ones (one tiny eigenvalue, the normals' case) and on degenerate ones (a double or
    triple eigenvalue, where any unit vector of the eigenspace is right)."""
    from model.geometry.pointcloud import least_eigenvectors

    rng = np.random.default_rng(0)
    factors = rng.normal(size=(5000, 3, 3))
    matrices = factors @ factors.transpose(0, 2, 1)
    flat = rng.normal(size=(5000, 3, 3)) * np.array([1.0, 1.0, 1e-3])  # points on a plane, a little noise
    matrices = np.concatenate(
        [matrices, flat @ flat.transpose(0, 2, 1), np.tile(np.diag([1.0, 1.0, 2.0]), (5, 1, 1)), np.tile(np.eye(3), (5, 1, 1))]
    )
    vectors = least_eigenvectors(*(matrices[:, i, j] for i, j in ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))))
    values, expected = np.linalg.eigh(matrices)
    np.testing.assert_allclose(np.linalg.norm(vectors, axis=1), 1.0, atol=1e-9)
    residual = np.linalg.norm(np.einsum("nij,nj->ni", matrices, vectors) - values[:, :1] * vectors, axis=1)
    assert residual.max() < 1e-9 * np.abs(matrices).max()  # an eigenvector of the least eigenvalue, degenerate ones included
    single = (values[:, 1] - values[:, 0]) > 1e-6 * values[:, 2]
    assert np.min(np.abs(np.sum(vectors[single] * expected[single, :, 0], axis=1))) > 1 - 1e-9  # and eigh's, up to sign
