"""Where grasps land in a world with backgrounds, and what the network calls "object" there.

Two figures per view, beside the AP of the same evaluation folder (the predictions it saved):

* ``top50_on_object``: the share of a method's 50 best grasps (by its score) that have at least one
  object point of the view's full-resolution, noiseless-mask cloud between the jaws: a grasp on the
  table, a bin wall or the pedestal has none;
* ``background_as_object``: for sscl, the share of support and background points of the network's
  sampled cloud that its segmentation head labels object.

    python -m model.evaluation --out results/wild --data data --splits wild --methods sscl,geometric,contact_graspnet --stages ap
    python -m model.evaluation.world_figures --out results/wild --data data --splits wild
    python -m model.evaluation.world_figures --out results/wild --data data --splits wild --guard-sweep 0,1,3,5,10,20
    python -m model.evaluation.world_figures --out results/audit --data data --splits val_varied --scenes 24 --sheet-audit

``--guard-sweep`` calibrates the planner's support guard: at each threshold, the share of grasps
with no object between the jaws that it removes and of grasps on objects (thin ones too) it keeps.
``--sheet-audit`` tells where the planner's best 50 with no object between the jaws come from (the
guard and the sheet rank off): the share from instances that are mostly background, and how many
of those, and of the grasps on objects, the sheet test (``upright_sheets``) marks.
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

import numpy as np

from model.data.generate import manifest_path
from model.data.views import View, load_view
from model.data.world import BELOW_SUPPORT
from model.evaluation.ap.benchmark import ViewSet, prediction_path, select_views
from model.evaluation.peers import Frame
from model.evaluation.peers.sscl import calibrated_planner
from model.evaluation.records import CsvLog
from model.geometry.boxes import points_in_gripper, points_in_gripper_local
from model.geometry.grasp import GraspSet
from model.geometry.gripper import GripperGeometry, add_gripper_option
from model.net.checkpoint import BUNDLED_WEIGHTS
from model.pipeline.planner import GraspPlanner, PlannerOptions, upright_sheets

log = logging.getLogger(__name__)
TOP_K = 50
SEGMENTING = ("sscl", "sscl_no_color")  # the methods whose network labels points object or background
COLUMNS = ["method", "split", "view", "grasps", "top50_on_object", "background_as_object"]


def object_points(view: View) -> np.ndarray:
    """The view's observed points (camera frame) whose pixel shows an object in the noiseless mask."""
    observation = Frame.from_view(view).observation()
    return observation.points[view.instance_image.reshape(-1)[observation.pixels] > 0]


def best_grasps(grasps: GraspSet, top_k: int = TOP_K) -> GraspSet:
    """The ``top_k`` grasps of highest score, best first."""
    return grasps[np.argsort(-grasps.scores, kind="stable")[:top_k]]


def on_object_share(grasps: GraspSet, points: np.ndarray, gripper: GripperGeometry, top_k: int = TOP_K) -> float:
    """Share of the ``top_k`` best grasps with at least one of ``points`` in their closing region."""
    if len(grasps) == 0:
        return float("nan")
    best = best_grasps(grasps, top_k)
    if len(points) == 0:
        return 0.0
    _, inside = points_in_gripper(best, gripper, points)
    return float(np.mean(inside > 0))


def background_as_object(planner: GraspPlanner, view: View, seed: int = 0, no_color: bool = False) -> float:
    """Share of the network's sampled support/background points that it labels object (``no_color``:
    with the view's colour removed, as the ``sscl_no_color`` peer sees it)."""
    frame = Frame.from_view(view).without_color() if no_color else Frame.from_view(view)
    observation, options, rng = frame.observation(), PlannerOptions(seed=seed), np.random.default_rng(seed)
    cloud, features = planner.prepare(observation, options, rng, planner.support(observation, options, rng))
    output = planner.forward([cloud], [features], options)[0]
    background = view.instance_image.reshape(-1)[cloud.pixels] == 0
    return float(np.mean(output.foreground[background])) if background.any() else float("nan")


def measure(
    out: Path, view_sets: list[ViewSet], methods: list[str], gripper: GripperGeometry, weights: Path = BUNDLED_WEIGHTS
) -> list[dict]:
    """One row per (method, view) with a saved prediction, appended to ``<out>/world_figures.csv`` (resumes)."""
    table = CsvLog(out / "world_figures.csv", COLUMNS)
    done = {(r["method"], r["split"], r["view"]) for r in table.rows()}
    planner = calibrated_planner(gripper, weights) if "sscl" in methods else None
    for views in view_sets:
        for path in views.paths:
            pending = [
                m for m in methods if (m, views.split, path.stem) not in done and prediction_path(out, m, views.split, path).exists()
            ]
            if not pending:
                continue
            view = load_view(path)
            points = object_points(view)
            for method in pending:
                grasps = GraspSet.from_graspnet_array(np.load(prediction_path(out, method, views.split, path), allow_pickle=False))
                background = (
                    background_as_object(planner, view, no_color=method == "sscl_no_color") if method in SEGMENTING else float("nan")
                )
                table.append(
                    method=method,
                    split=views.split,
                    view=path.stem,
                    grasps=len(grasps),
                    top50_on_object=on_object_share(grasps, points, gripper),
                    background_as_object=background,
                )
    return table.rows()


def guard_sweep(planner: GraspPlanner, paths: list[Path], thresholds: list[int], seed: int = 0) -> list[dict]:
    """What the support guard would do at each threshold, on the planner's grasps with the guard off:
    the share of grasps with no object between the jaws that it removes, and of grasps on an object
    (all of them, and the narrow ones, at most 3 cm wide: thin objects) that it keeps."""
    held, on_object, narrow = [], [], []
    for path in paths:
        view = load_view(path)
        observation = Frame.from_view(view).observation()
        result = planner.plan(observation, PlannerOptions(max_grasps=100, guard_min_points=0, seed=seed))
        if len(result.grasps) == 0:
            continue
        off_support = result.cloud.points[~result.support.on_support(result.cloud.points)]
        held.append(points_in_gripper_local(result.grasps, planner.gripper, off_support, planner.reach)[1])
        on_object.append(points_in_gripper(result.grasps, planner.gripper, object_points(view))[1] > 0)
        narrow.append(result.grasps.widths <= 0.03)
    held, on_object, narrow = np.concatenate(held), np.concatenate(on_object), np.concatenate(narrow)
    rows = []
    for threshold in thresholds:
        kept = held >= threshold
        rows.append(
            {
                "min_points": threshold,
                "grasps": len(held),
                "off_object": int(np.sum(~on_object)),
                "off_object_removed": float(np.mean(~kept[~on_object])) if (~on_object).any() else float("nan"),
                "on_object_kept": float(np.mean(kept[on_object])) if on_object.any() else float("nan"),
                "narrow_on_object_kept": float(np.mean(kept[on_object & narrow])) if (on_object & narrow).any() else float("nan"),
            }
        )
    return rows


def sheet_audit(planner: GraspPlanner, paths: list[Path], seed: int = 0, top_k: int = TOP_K) -> dict:
    """The planner's best ``top_k`` grasps per view with the guard and the sheet rank off: how many
    hold no object; of those, the share whose instance is mostly background (under half its points
    on an object in the noiseless mask) and the share whose instance the sheet test marks; and the
    share of the grasps on an object that it marks."""
    on_object, background_instance, on_sheet = [], [], []
    for path in paths:
        view = load_view(path)
        options = PlannerOptions(max_grasps=2 * top_k, guard_min_points=0, instance_sheet_factor=1.0, seed=seed)
        result = planner.plan(Frame.from_view(view).observation(), options)
        if len(result.grasps) == 0:
            continue
        best = best_grasps(result.grasps, top_k)
        labels = result.point_instances
        truth = view.instance_image.reshape(-1)[result.cloud.pixels] > 0
        object_share = np.bincount(labels, weights=truth, minlength=1) / np.maximum(np.bincount(labels, minlength=1), 1)
        sheets = (
            upright_sheets(labels, result.cloud.points, result.support.normal)
            if result.support.found
            else np.zeros(len(object_share), bool)
        )
        on_object.append(points_in_gripper(best, planner.gripper, object_points(view))[1] > 0)
        background_instance.append(object_share[best.object_ids] < 0.5)
        on_sheet.append(sheets[best.object_ids])
    on_object, background_instance, on_sheet = (
        np.concatenate(a) if a else np.zeros(0, bool) for a in (on_object, background_instance, on_sheet)
    )
    off = ~on_object
    return {
        "grasps": len(on_object),
        "off_object": int(off.sum()),
        "off_object_background_instance": float(np.mean(background_instance[off])) if off.any() else float("nan"),
        "off_object_sheet": float(np.mean(on_sheet[off])) if off.any() else float("nan"),
        "on_object_sheet": float(np.mean(on_sheet[on_object])) if on_object.any() else float("nan"),
    }


def by_scene_parts(out: Path, view_sets: list[ViewSet], method: str, gripper: GripperGeometry, top_k: int = TOP_K) -> list[dict]:
    """Where ``method``'s saved best ``top_k`` grasps hold no object, per kind of scene (the parts of
    its world in the scene manifest, the support's own left out): the share on an object, and the
    heights above the support (world z; z = 0 is the table top or bin floor) of those that are not."""
    groups: dict[str, dict] = {}
    for views in view_sets:
        for path in views.paths:
            saved = prediction_path(out, method, views.split, path)
            if not saved.exists():
                continue
            view = load_view(path)
            grasps = GraspSet.from_graspnet_array(np.load(saved, allow_pickle=False))
            if len(grasps) == 0:
                continue
            best = best_grasps(grasps, top_k)
            _, inside = points_in_gripper(best, gripper, object_points(view))
            world = json.loads(manifest_path(path.parent, int(view.scene_index)).read_text()).get("world", {})
            parts = sorted({part for part in world.get("parts", []) if part not in BELOW_SUPPORT})
            group = groups.setdefault(f"{world.get('kind', 'classic')}: {', '.join(parts) or 'nothing else'}", {"on": [], "heights": []})
            group["on"].append(float(np.mean(inside > 0)))
            rotation, origin = view.camera_pose[:3, :3], view.camera_pose[:3, 3]
            group["heights"].append(best.translations[inside == 0] @ rotation[2] + origin[2])
    rows = []
    for name, group in sorted(groups.items()):
        heights = np.concatenate(group["heights"])
        low, median, high = np.percentile(heights, [10, 50, 90]) if len(heights) else (np.nan,) * 3
        rows.append(
            {
                "scene": name,
                "views": len(group["on"]),
                "on_object": float(np.mean(group["on"])),
                "off_object": len(heights),
                "height_p10": low,
                "height_median": median,
                "height_p90": high,
            }
        )
    return rows


def summary(rows: list[dict]) -> list[str]:
    """Markdown lines: per method and split, the mean of each figure over views (NaN views left out)."""
    lines = ["| method | split | views | best 50 on an object | background labelled object |", "|---|---|---|---|---|"]
    keys = sorted({(r["method"], r["split"]) for r in rows})
    for method, split in keys:
        chosen = [r for r in rows if (r["method"], r["split"]) == (method, split)]
        on_object = np.nanmean([float(r["top50_on_object"]) for r in chosen])
        background = [float(r["background_as_object"]) for r in chosen]
        shown = f"{100 * np.nanmean(background):.1f} %" if np.isfinite(background).any() else "-"
        lines.append(f"| {method} | {split} | {len(chosen)} | {100 * on_object:.1f} % | {shown} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m model.evaluation.world_figures", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="an evaluation folder whose AP stage saved predictions")
    parser.add_argument("--data", type=Path, default=Path("data"))
    parser.add_argument("--splits", default="wild")
    parser.add_argument("--scenes", type=int, default=30)
    parser.add_argument("--views-per-scene", type=int, default=2)
    parser.add_argument("--methods", default="sscl,geometric,contact_graspnet")
    parser.add_argument("--weights", type=Path, default=BUNDLED_WEIGHTS)
    add_gripper_option(parser, "the gripper the planner checks grasps with")
    parser.add_argument("--guard-sweep", default=None, help="comma-separated guard thresholds: print what each would remove and keep")
    parser.add_argument(
        "--sheet-audit", action="store_true", help="where the best 50 with no object come from, and what the sheet test marks"
    )
    parser.add_argument(
        "--background-only", action="store_true", help="only the share of background labelled object, for --weights (no predictions needed)"
    )
    parser.add_argument(
        "--by-scene-parts", metavar="METHOD", help="where METHOD's saved best 50 hold no object, per kind of scene (its manifest's parts)"
    )
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    view_sets = [select_views(args.data / s, s, args.scenes, args.views_per_scene) for s in args.splits.split(",") if s]
    if args.background_only:
        planner = calibrated_planner(args.gripper, args.weights)
        shares = [background_as_object(planner, load_view(path)) for views in view_sets for path in views.paths]
        print(
            f"{args.weights}: support and background points labelled object, mean over {len(shares)} views: {100 * np.nanmean(shares):.1f} %"
        )
        return 0
    if args.sheet_audit:
        paths = [path for views in view_sets for path in views.paths]
        row = sheet_audit(calibrated_planner(args.gripper, args.weights), paths)
        print(f"sheet audit on {len(paths)} views (the planner's {TOP_K} best grasps per view, guard and sheet rank off)")
        print(
            "| grasps | off an object | of those, on a mostly-background instance | of those, on a sheet | of those on an object, on a sheet |"
        )
        print("|---|---|---|---|---|")
        print(
            f"| {row['grasps']} | {row['off_object']} | {100 * row['off_object_background_instance']:.1f} % "
            f"| {100 * row['off_object_sheet']:.1f} % | {100 * row['on_object_sheet']:.1f} % |"
        )
        return 0
    if args.guard_sweep:
        planner = calibrated_planner(args.gripper, args.weights)
        paths = [path for views in view_sets for path in views.paths]
        print(f"support guard on {len(paths)} views (the planner's 100 best grasps per view, guard off)")
        print("| min points | grasps | off an object | of those removed | on an object kept | narrow (<= 3 cm) on an object kept |")
        print("|---|---|---|---|---|---|")
        for row in guard_sweep(planner, paths, [int(t) for t in args.guard_sweep.split(",")]):
            print(
                f"| {row['min_points']} | {row['grasps']} | {row['off_object']} | {100 * row['off_object_removed']:.1f} % "
                f"| {100 * row['on_object_kept']:.1f} % | {100 * row['narrow_on_object_kept']:.1f} % |"
            )
        return 0
    if args.by_scene_parts:
        print(
            f"| scene ({args.by_scene_parts}) | views | best 50 on an object | grasps on no object | their height p10 / median / p90 (m) |"
        )
        print("|---|---|---|---|---|")
        for row in by_scene_parts(args.out, view_sets, args.by_scene_parts, args.gripper):
            print(
                f"| {row['scene']} | {row['views']} | {100 * row['on_object']:.1f} % | {row['off_object']} "
                f"| {row['height_p10']:.2f} / {row['height_median']:.2f} / {row['height_p90']:.2f} |"
            )
        return 0
    rows = measure(args.out, view_sets, [m for m in args.methods.split(",") if m], args.gripper, args.weights)
    print("\n".join(summary(rows)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
