"""Which refinement settings help: the bundled weights with each ``RefineConfig`` variant on the
same views, scored by the fast scorer, one run (docs/EVALUATION.md, "Refinement"), with the share of
the best 50 grasps that have an object between the jaws (``world_figures``).

    python -m model.evaluation.refine_sweep --out results/refine_sweep --split seen --scenes 15
    python -m model.evaluation.refine_sweep --out results/rank_sweep --split val_varied --scenes 22 \
        --variants off,slide,slide_rank1,slide_rank2,slide_rank3,slide_small_search_rank2,slide_search_rank2
    python -m model.evaluation.refine_sweep --out results/s15_confidence --split val_varied --scenes 22 \
        --variants slide_turns_rank2,confidence10,confidence30,confidence60,confidence100
    python -m model.evaluation.refine_sweep --out results/s15_conf_classic --split val_classic --scenes 15 \
        --variants slide_turns_rank2,confidence10,confidence30
    python -m model.evaluation.refine_sweep --out results/s17_points12000 --split val_varied --scenes 22 \
        --variants confidence10 --num-points 12000
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import numpy as np

from model.evaluation import world_figures
from model.evaluation.ap import benchmark
from model.evaluation.ap.precision import summarize
from model.geometry.gripper import add_gripper_option
from model.geometry.pointcloud import DEFAULT_NUM_POINTS
from model.net.checkpoint import BUNDLED_WEIGHTS, load_network, read_metadata
from model.pipeline.planner import GraspPlanner, OperatingPoint, PlannerOptions
from model.pipeline.refine import RefineConfig

# Every variant spelled out against the slide alone, so that a change of RefineConfig's defaults
# leaves each name meaning what it meant. The keys of PLANNER_KEYS are the planner's options, not
# the fit's: ``confidence_power`` is its instance_confidence_power (0 unless named: the variants
# before it ranked without it), ``nms_distance`` its pose-NMS radius (m), ``graspable_threshold``
# its minimum graspable probability (the card's operating point unless named), ``foreground_threshold``
# its object-probability threshold (likewise), ``bandwidth`` and
# ``spatial_weight`` its instance grouping's (PlannerOptions).
SLIDE = {"turns_deg": (0.0,), "tilt_deg": 0.0, "quality_power": 0.0}
SEARCH = {"turns_deg": (-12.0, -6.0, 0.0, 6.0, 12.0), "tilt_deg": 8.0}
SMALL_SEARCH = {"turns_deg": (-6.0, 0.0, 6.0), "tilt_deg": 4.0, "prior": 0.005}
SERVED = {"turns_deg": SEARCH["turns_deg"], "quality_power": 2.0, "confidence_power": 10.0}  # the planner's defaults since session 15
SETTINGS: dict[str, dict | None] = {
    "off": None,
    "slide": {},
    "slide_depth": {"fit_depth": True},
    "slide_search": SEARCH,
    "slide_search_strong_prior": {**SEARCH, "prior": 0.01},
    "slide_small_search": SMALL_SEARCH,
    # Ranked by the fit: score = the network's x quality ** power (RefineConfig.quality_power).
    "slide_rank1": {"quality_power": 1.0},
    "slide_rank2": {"quality_power": 2.0},
    "slide_rank3": {"quality_power": 3.0},
    "slide_small_search_rank2": {**SMALL_SEARCH, "quality_power": 2.0},
    "slide_search_rank2": {**SEARCH, "quality_power": 2.0},
    "slide_wide_search_rank2": {"turns_deg": (-20.0, -12.0, -6.0, 0.0, 6.0, 12.0, 20.0), "tilt_deg": 12.0, "quality_power": 2.0},
    "slide_turns_rank2": {"turns_deg": SEARCH["turns_deg"], "quality_power": 2.0},  # RefineConfig's defaults since session 13
    "slide_search_rank2_no_prior": {**SEARCH, "prior": 0.0, "quality_power": 2.0},
    **{f"confidence{power}": {**SERVED, "confidence_power": float(power)} for power in (3, 10, 30, 60, 100)},
    # The served defaults with approach families toward the inward normal (RefineConfig.approach_families).
    **{
        f"families_{name}": {**SERVED, "approach_families": blends}
        for name, blends in (("normal", (0.0, 1.0)), ("halfway", (0.0, 0.5)), ("three", (0.0, 0.5, 1.0)))
    },
    # The served defaults with a wider pose-NMS (the planner's is 1 cm; the benchmark's own, 3 cm).
    **{f"nms{centimetres}cm": {**SERVED, "nms_distance": centimetres / 100} for centimetres in (2, 3, 4)},
    # ... with a lower graspable threshold than the card's (more candidates for the fit to rank).
    **{f"graspable{threshold}": {**SERVED, "graspable_threshold": threshold} for threshold in (0.3, 0.5, 0.6)},
    "graspable0.5_nms3cm": {**SERVED, "graspable_threshold": 0.5, "nms_distance": 0.03},
    # ... at another foreground (object-probability) threshold than the one the weights store: the
    # threshold protocol of a new run, every candidate threshold in one pass over the views.
    **{f"foreground{threshold}": {**SERVED, "foreground_threshold": threshold} for threshold in (0.2, 0.3, 0.5, 0.7, 0.9)},
    # ... with a per-view foreground floor: a view with fewer foreground points than N takes its N
    # most probable above 0.5 (PlannerOptions.min_foreground_points).
    **{f"min_foreground{points}": {**SERVED, "min_foreground_points": points} for points in (200, 500, 1000, 2000)},
    # ... without the fill of a view short of grasps by its candidates turned 90 degrees about the
    # approach (PlannerOptions.crosswise_fill, served since session 27; every variant above has it).
    "no_crosswise": {**SERVED, "crosswise_fill": False},
    # ... with the second pose-NMS over the fitted, re-checked grasps at other distances
    # (PlannerOptions.distinct_distance, 3 cm since session 27; 0: none).
    **{f"distinct{centimetres}cm": {**SERVED, "distinct_distance": centimetres / 100} for centimetres in (0, 2, 3, 4, 5)},
    # ... with instances standing high above the support ranked lower at other heights
    # (PlannerOptions.instance_height_limit, 15 cm since session 27; 0: none).
    **{f"height{centimetres}cm": {**SERVED, "instance_height_limit": centimetres / 100} for centimetres in (0, 8, 10, 15, 20)},
    # ... with instances that are thin upright sheets ranked lower by a factor
    # (PlannerOptions.instance_sheet_factor; 1: none).
    **{f"sheet{factor}": {**SERVED, "instance_sheet_factor": factor} for factor in (1.0, 0.3, 0.1, 0.01)},
    # ... with more grasps than the benchmark's 100 per view, or at most 10 per instance (the
    # benchmark scores at most 10 per object; PlannerOptions.max_grasps, max_grasps_per_instance).
    **{f"max{count}": {**SERVED, "max_grasps": count} for count in (200, 400)},
    "per_instance10": {**SERVED, "max_grasps_per_instance": 10},
    # ... with instances grouped at another mean-shift bandwidth, beside the points' coordinates
    # times a spatial weight (per metre; clustering.instance_space).
    **{
        f"bandwidth{bandwidth}_spatial{weight}": {**SERVED, "bandwidth": bandwidth, "spatial_weight": float(weight)}
        for bandwidth, weight in ((1.0, 0), (1.2, 0), (1.3, 10), (1.5, 14), (1.4, 10))
    },
}
PLANNER_KEYS = {
    "confidence_power": "instance_confidence_power",
    "nms_distance": "nms_distance",
    "graspable_threshold": "graspable_threshold",
    "bandwidth": "bandwidth",
    "spatial_weight": "spatial_weight",
    "foreground_threshold": "foreground_threshold",
    "min_foreground_points": "min_foreground_points",
    "crosswise_fill": "crosswise_fill",
    "distinct_distance": "distinct_distance",
    "instance_height_limit": "instance_height_limit",
    "instance_sheet_factor": "instance_sheet_factor",
    "max_grasps": "max_grasps",
    "max_grasps_per_instance": "max_grasps_per_instance",
}
VARIANTS = {
    name: (None, {"instance_confidence_power": 0.0})
    if change is None
    else (
        RefineConfig(**{**SLIDE, **{k: v for k, v in change.items() if k not in PLANNER_KEYS}}),
        {"instance_confidence_power": 0.0, **{PLANNER_KEYS[k]: v for k, v in change.items() if k in PLANNER_KEYS}},
    )
    for name, change in SETTINGS.items()
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m model.evaluation.refine_sweep", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--data", type=Path, default=Path("data"))
    parser.add_argument("--split", default="seen")
    parser.add_argument("--scenes", type=int, default=15)
    parser.add_argument("--views-per-scene", type=int, default=2)
    parser.add_argument("--weights", type=Path, default=BUNDLED_WEIGHTS)
    parser.add_argument("--variants", default=",".join(VARIANTS), help=f"comma-separated, of: {', '.join(VARIANTS)}")
    parser.add_argument(
        "--num-points", type=int, default=DEFAULT_NUM_POINTS, help="points the planner samples from each view (PlannerOptions.num_points)"
    )
    add_gripper_option(parser, "the gripper the planner checks grasps with")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.variants.split(",")) - set(VARIANTS))
    if unknown:
        parser.error(f"--variants: unknown {', '.join(unknown)}; choose from {', '.join(VARIANTS)}")
    if args.num_points < 1:
        parser.error(f"--num-points must be at least 1, got {args.num_points}")
    logging.basicConfig(level=logging.WARNING)
    network, gripper = load_network(args.weights), args.gripper
    point = OperatingPoint.from_metadata(read_metadata(args.weights))

    def method(config: RefineConfig | None, planner_options: dict):
        planner = GraspPlanner(network, gripper, operating_point=point, refine_config=config or RefineConfig())
        options = PlannerOptions(**{"max_grasps": 100, "refine": config is not None, "num_points": args.num_points, **planner_options})
        return lambda frame: planner.plan(frame.observation(), options).grasps

    methods = {name: method(*VARIANTS[name]) for name in args.variants.split(",")}
    views = [benchmark.select_views(args.data / args.split, args.split, args.scenes, args.views_per_scene)]
    benchmark.predict(args.out, views, methods)
    benchmark.score(args.out, views, list(methods), "fast", 2)
    rows = world_figures.measure(args.out, views, list(methods), gripper, args.weights)
    print(
        f"| refinement ({args.split}, {len(views[0].paths)} views, fast scorer) | AP | AP0.8 | AP0.4 | best 50 on an object, % |\n|---|---|---|---|---|"
    )
    for name in methods:
        summary = summarize(benchmark.load_precisions(args.out, "fast", name, args.split))
        on_object = 100 * np.nanmean([float(r["top50_on_object"]) for r in rows if r["method"] == name])
        print(f"| {name} | {summary['AP']:.2f} | {summary['AP0.8']:.2f} | {summary['AP0.4']:.2f} | {on_object:.1f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
