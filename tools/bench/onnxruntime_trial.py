# Session 16 trial (removed in the next commit): eager vs model.net.runtime (ONNX Runtime MLPs), planner stages on the sample; needs pip install onnxruntime onnx.
import time, copy, numpy as np, torch, sys
from model import SAMPLE_VIEWS, SAMPLE_VIEWS_1280X720
from model.data.views import load_view, view_paths
from model.net.checkpoint import BUNDLED_WEIGHTS, load_network, read_metadata
from model.geometry.gripper import gripper_from_metadata
from model.pipeline.observation import Observation
from model.pipeline.planner import GraspPlanner, OperatingPoint, PlannerOptions
from model.net.runtime import mlps_on_onnxruntime
torch.set_num_threads(2)
meta = read_metadata(BUNDLED_WEIGHTS)
g, op = gripper_from_metadata(meta), OperatingPoint.from_metadata(meta)
eager = GraspPlanner(load_network(BUNDLED_WEIGHTS), g, operating_point=op)
ort = GraspPlanner(load_network(BUNDLED_WEIGHTS), g, operating_point=op)
import os; ort.network = mlps_on_onnxruntime(ort.network, int(os.environ.get("ORT_THREADS", "2")))
options = PlannerOptions(num_points=20000)
for folder in (SAMPLE_VIEWS,):
    views = [load_view(p) for p in view_paths(folder)]
    obs = [Observation.from_rgbd(v.depth_metres, v.color_image, v.intrinsics) for v in views]
    for p in (eager, ort): p.plan(obs[0], options)
    t = {"eager": [], "ort": []}
    for run in range(2):
        for o in obs:
            for name, p in (("eager", eager), ("ort", ort)):
                r = p.plan(o, options); t[name].append(r.timings)
    for name in t:
        print(folder.name, name, {k: round(float(np.median([x[k] for x in t[name]])), 1) for k in t[name][0]})
    a, b = eager.plan(obs[0], options), ort.plan(obs[0], options)
    print("grasps", len(a.grasps), len(b.grasps), "max |dscore|", float(np.abs(a.grasps.scores - b.grasps.scores).max()) if len(a.grasps)==len(b.grasps) else "n/a")
