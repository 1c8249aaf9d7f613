"""The planner's forward with this tree's network code against another commit's, interleaved in one process.

    python -m tools.bench.forward_against REV [--runs 5] [--threads 2] [--weights PATH]

A change to the network's layers that moves the forward by 10 % is smaller than the drift of a
2-core VM between two benchmark runs minutes apart (docs/lab/2026-12-16-inference-speed.md), so
here both versions run in one process on the same weights, inputs and machine state: each class of
``model.net.pointnet2`` and ``model.net.network`` takes in turn the methods of its namesake at REV
(that commit's source, by ``git show``, run as a module of its own), so REV must have the same
parameters and buffers. The views are the committed 640 x 480 sample and the 1280 x 720 views,
prepared as the served planner prepares them (the weights' calibrated operating point). Prints
the largest output difference, then per view size each version's median and the median of the
per-view ratios.
"""

import argparse
import inspect
import statistics
import subprocess
import sys
import time
import types
from pathlib import Path

import numpy as np
import torch

from model import SAMPLE_VIEWS, SAMPLE_VIEWS_1280X720
from model.data.views import load_view, view_paths
from model.evaluation.peers.sscl import calibrated_planner
from model.geometry.gripper import load_gripper
from model.net import network as network_module
from model.net import pointnet2
from model.net.checkpoint import BUNDLED_WEIGHTS
from model.pipeline.observation import Observation
from model.pipeline.planner import PlannerOptions, run_network

ROOT = Path(__file__).resolve().parents[2]


def module_at(revision: str, module: types.ModuleType) -> types.ModuleType:
    """``module``'s source at ``revision``, executed as a module of its own."""
    path = Path(module.__file__).relative_to(ROOT).as_posix()
    source = subprocess.run(["git", "show", f"{revision}:{path}"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    old = types.ModuleType(f"{module.__name__}@{revision}")
    sys.modules[old.__name__] = old  # dataclasses look their module up there
    exec(compile(source, f"{revision}:{path}", "exec"), old.__dict__)
    return old


def class_methods(module: types.ModuleType) -> dict[type, dict[str, object]]:
    """Each class defined in ``module`` with the functions (plain, static, class) of its own body."""
    kinds = (types.FunctionType, staticmethod, classmethod)
    return {
        cls: {name: value for name, value in vars(cls).items() if isinstance(value, kinds)}
        for _, cls in inspect.getmembers(module, inspect.isclass)
        if cls.__module__ == module.__name__
    }


def switcher(revision: str):
    """``use(old)``: the network classes with REV's methods (True) or this tree's (False)."""
    current = {cls: methods for module in (pointnet2, network_module) for cls, methods in class_methods(module).items()}
    olds = {
        cls.__name__: methods
        for module in (pointnet2, network_module)
        for cls, methods in class_methods(module_at(revision, module)).items()
    }

    def rebound(function, cls: type):
        """``function`` with its ``super()`` cell (``__class__``) pointing at ``cls``."""
        if not isinstance(function, types.FunctionType) or "__class__" not in function.__code__.co_freevars:
            return function
        cells = tuple(
            types.CellType(cls) if name == "__class__" else cell for name, cell in zip(function.__code__.co_freevars, function.__closure__)
        )
        return types.FunctionType(function.__code__, function.__globals__, function.__name__, function.__defaults__, cells)

    olds = {cls: {name: rebound(value, cls) for name, value in olds.get(cls.__name__, {}).items()} for cls in current}

    def use(old: bool) -> None:
        for cls, methods in current.items():
            for name, value in (olds[cls] if old else methods).items():
                setattr(cls, name, value)

    return use


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("revision", help="the commit whose network code is timed against this tree's")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--weights", type=Path, default=BUNDLED_WEIGHTS)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    use = switcher(args.revision)
    planner = calibrated_planner(load_gripper(), args.weights)
    threshold, options = planner.operating_point.foreground_threshold, PlannerOptions()
    sizes: dict[str, list] = {}
    for folder in (SAMPLE_VIEWS, SAMPLE_VIEWS_1280X720):
        for path in view_paths(folder):
            view = load_view(path)
            observation, rng = Observation.from_rgbd(view.depth_metres, view.color_image, view.intrinsics), np.random.default_rng(0)
            prepared = planner.prepare(observation, options, rng, planner.support(observation, options, rng))
            sizes.setdefault(f"{view.depth_image.shape[1]}x{view.depth_image.shape[0]}", []).append(prepared)

    def forward(prepared):
        return run_network(planner.network, [prepared[0]], [prepared[1]], planner.device, threshold)[0]

    times = {(size, old): [] for size in sizes for old in (True, False)}
    worst = 0.0
    with torch.inference_mode():
        for views in sizes.values():
            for prepared in views:
                use(True)
                before = forward(prepared)
                use(False)
                after = forward(prepared)
                if not np.array_equal(before.foreground, after.foreground):
                    print(f"the foreground differs at {int((before.foreground != after.foreground).sum())} points")
                for name, value in vars(before).items():
                    if value is not None and value.dtype != bool:
                        worst = max(worst, float(np.abs(value - getattr(after, name)).max()))
        for _ in range(args.runs):
            for old in (True, False, False, True):  # each order as often: neither side always runs first
                use(old)
                for size, views in sizes.items():
                    for prepared in views:
                        started = time.perf_counter()
                        forward(prepared)
                        times[size, old].append(1000 * (time.perf_counter() - started))
    use(False)
    print(
        f"{args.revision} against this tree, {args.threads} threads, {args.runs} x 2 runs per view; largest output difference {worst:.2e}"
    )
    for size in sizes:
        old, new = times[size, True], times[size, False]
        ratio = statistics.median(b / a for a, b in zip(old, new))
        print(
            f"{size}: {args.revision} {statistics.median(old):.1f} ms, this tree {statistics.median(new):.1f} ms, median ratio {ratio:.3f}"
        )


if __name__ == "__main__":
    main()
