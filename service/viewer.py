"""The 3-D scene viewer: its data (``viewer_data``, the documented ``ViewerData`` JSON) and its page.

The page is this module's HTML with ``static/viewer.js`` inline, this project's own Canvas 2D code
(a few hundred lines: orbit, pan, zoom and picking need no 3-D library), served by the service
itself: no CDN, no third-party file, nothing fetched from outside (a robot's network often has
no internet). A browser cannot send a bearer header when it opens a page, so
with ``SSCL_API_TOKEN`` set the service also accepts HTTP Basic credentials whose password is the
token: the browser asks once, then sends them with the page's own requests. The token never
appears in a URL.

Size: at most ``VIEWER_POINTS`` points (uniformly subsampled) and the scene's grasps (at most
``GraspOptions.max_grasps`` <= 1000), so the JSON stays under ``MAX_VIEWER_BYTES`` (a test checks
it on the largest cloud a request may carry).
"""

from __future__ import annotations

from importlib.resources import files

import numpy as np

from clients.schemas import SupportPlaneOut, ViewerData, ViewerGrasp
from model.geometry.boxes import box_corners
from model.geometry.gripper import GripperGeometry
from service.grasp_out import plan_grasp_outs

VIEWER_POINTS = 20000
MAX_VIEWER_BYTES = 3_000_000
GREY = 128  # the service's fill for a missing colour image or point colours


def support_plane_out(support) -> SupportPlaneOut:
    return SupportPlaneOut(
        normal=tuple(support.normal.tolist()), offset=support.offset, source=support.source, inlier_share=round(support.inlier_share, 4)
    )


def viewer_data(scene_id: str, scene, gripper: GripperGeometry) -> ViewerData:
    """What the viewer draws for a cached scene (``service.core.CachedScene``)."""
    result = scene.result
    cloud = result.cloud
    keep = np.arange(len(cloud.points))
    if len(keep) > VIEWER_POINTS:
        keep = np.sort(np.random.default_rng(0).choice(len(keep), VIEWER_POINTS, replace=False))
    colours = cloud.colors[keep]
    has_colour = not np.all(colours == GREY)  # a missing colour arrives as the service's grey
    grasps = result.grasps
    corners = box_corners(grasps, gripper) if len(grasps) else np.zeros((0, 3, 8, 3))
    outs = plan_grasp_outs(result, scene.camera_pose)
    return ViewerData(
        scene_id=scene_id,
        point_count=len(keep),
        point_budget=VIEWER_POINTS,
        observed_points=len(cloud.points),
        points=np.round(cloud.points[keep].astype(np.float64), 4).reshape(-1).tolist(),
        colors=colours.reshape(-1).astype(int).tolist() if has_colour else None,
        support_plane=support_plane_out(result.support),
        instances=[instance.id for instance in result.instances],
        grasps=[ViewerGrasp(**out.model_dump(), index=index, boxes=np.round(corners[index], 5).tolist()) for index, out in enumerate(outs)],
    )


def viewer_page(scene_id: str) -> str:
    """The page: controls, a canvas, and the script inline (one request, one set of credentials);
    the script fetches ``viewer.json`` beside the page."""
    script = files("service").joinpath("static/viewer.js").read_text()
    return PAGE.replace("{scene_id}", scene_id).replace("{script}", script)


PAGE = """<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>sscl-grasp: scene {scene_id}</title>
<style>
  html, body { margin: 0; height: 100%; background: #15171c; color: #dde; font: 13px system-ui, sans-serif; }
  #view { position: absolute; inset: 0; width: 100%; height: 100%; cursor: grab; }
  #panel { position: absolute; top: 8px; left: 8px; background: rgba(20, 22, 28, 0.85); padding: 8px 10px; border-radius: 6px; }
  #info { position: absolute; bottom: 8px; left: 8px; background: rgba(20, 22, 28, 0.85); padding: 8px 10px; border-radius: 6px; }
  #status { position: absolute; top: 45%; width: 100%; text-align: center; font-size: 20px; pointer-events: none; }
  label { margin-right: 10px; }
</style>
</head>
<body>
<canvas id="view"></canvas>
<div id="panel">
  <div><b>scene {scene_id}</b> &middot; <span id="summary">loading</span> &middot; drawn grasps: <span id="drawn-count">0</span></div>
  <label>instance <select id="instance"><option value="all">all</option></select></label>
  <label>min score <input id="min-score" type="range" min="0" max="1" step="0.01" value="0"> <span id="min-score-value">0.00</span></label>
  <label>colour by <select id="colour-by"><option value="instance">instance</option><option value="score">score</option></select></label>
  <div>drag: orbit &middot; shift- or right-drag: pan &middot; wheel: zoom &middot; click a grasp: its figures</div>
</div>
<div id="info">click a grasp's centre</div>
<div id="status"></div>
<script>
{script}
</script>
</body>
</html>
"""
