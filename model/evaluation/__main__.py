"""One command for the whole evaluation: ``python -m model.evaluation --out results/eval``.

AP on the seen/similar/novel views for ours and the peers (graspnetAPI's scorer and the fast one),
the ablations (trained here to a fixed step budget, then scored), the simulated robot experiment,
and ``<out>/report.md`` with its plots. Every stage writes CSV files and resumes from them, so a
long run can be stopped and continued. ``--small`` is the CI-sized version on the committed sample.
"""

from __future__ import annotations

import argparse
import functools
import logging
import shlex
import sys
import time
from pathlib import Path

from model import SAMPLE_VIEWS
from model.evaluation import ablation
from model.evaluation.ap import benchmark
from model.evaluation.peers import METHODS, PEERS, make_method
from model.evaluation.records import CsvLog, append_json_line, read_json_lines
from model.evaluation.report import write_report
from model.evaluation.robot import simulation
from model.geometry.gripper import add_gripper_option
from model.net.checkpoint import BUNDLED_WEIGHTS

log = logging.getLogger("model.evaluation")
SMOKE_CONFIG = Path(__file__).resolve().parents[1] / "config" / "smoke_train.yaml"
SCORE_SECONDS = {"graspnet": 6.0, "fast": 0.3}
TRAIN_STEP_SECONDS = 1.45
ATTEMPTS_PER_SCENE, PHYSICS_SECONDS = 6, 2.5
STAGES = ("ap", "ablation", "simulation", "timing")
INVOCATIONS = "invocations.jsonl"  # every command that ran a stage into the output folder


def parse(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="python -m model.evaluation", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/eval"))
    parser.add_argument("--small", action="store_true", help="CI size: 2 sample views, 1 simulated scene, a few training steps")
    parser.add_argument("--data", type=Path, default=Path("data"), help="folder with the seen/similar/novel view folders")
    parser.add_argument("--splits", default="seen,similar,novel")
    parser.add_argument("--scenes", type=int, default=30, help="scenes per split")
    parser.add_argument("--views-per-scene", type=int, default=2)
    parser.add_argument("--methods", default=",".join(METHODS))
    parser.add_argument(
        "--scorer", choices=benchmark.SCORERS, default="graspnet", help="scorer of the main table (the fast one always runs too)"
    )
    parser.add_argument("--workers", type=int, default=2)
    add_gripper_option(parser, "the gripper the methods plan for (graspnetAPI's scorer keeps its own)")
    parser.add_argument(
        "--weights",
        type=Path,
        default=BUNDLED_WEIGHTS,
        help="the SSCL methods' weights (a candidate before it is bundled; default: the bundled ones)",
    )
    parser.add_argument("--ablation-steps", type=int, default=300, help="training budget of every ablation variant (0: skip)")
    parser.add_argument("--ablation-scenes", type=int, default=30, help="scenes per split (1 view each) to score ablations on")
    parser.add_argument("--sim-scenes", type=int, default=10, help="simulated scenes per object count (0: skip)")
    parser.add_argument("--sim-minutes", type=float, default=None, help="stop the simulation after this long (resumable)")
    parser.add_argument("--timing-views", type=int, default=5, help="views per split that the timing stage times each method on")
    parser.add_argument(
        "--stages",
        default=",".join(STAGES),
        help="stages to run now, or 'report' for none (the report covers whatever the output folder "
        "holds); e.g. one process per method running only 'simulation' shares the two cores",
    )
    return parser.parse_args(argv)


def estimate_seconds(
    views: int, methods: list[str], scorers: list[str], workers: int, ablation_views: int, timed_views: int, args
) -> float:
    predict = (views + timed_views) * sum(PEERS[m].seconds_per_view for m in methods)
    score = views * len(methods) * sum(SCORE_SECONDS[s] for s in scorers) / workers
    ablations = len(ablation.VARIANTS) * (
        args.ablation_steps * TRAIN_STEP_SECONDS + ablation_views * (PEERS["sscl"].seconds_per_view + SCORE_SECONDS["fast"])
    )
    scenes = args.sim_scenes * len(simulation.ExperimentConfig().object_counts)
    sim = scenes * sum(ATTEMPTS_PER_SCENE * (PEERS[m].seconds_per_view + PHYSICS_SECONDS) for m in methods)
    if args.sim_minutes is not None:
        sim = min(sim, 60 * args.sim_minutes)
    return predict + score + ablations + sim


def main(argv: list[str] | None = None) -> int:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(message)s")
    args = parse(argv)
    out = args.out
    methods = [m for m in args.methods.split(",") if m]
    unknown = set(methods) - set(METHODS)
    if unknown:
        raise SystemExit(f"--methods: unknown {sorted(unknown)}; choose from {METHODS}")
    stages = [s for s in args.stages.split(",") if s and s != "report"]
    if set(stages) - set(STAGES):
        raise SystemExit(
            f"--stages: unknown {sorted(set(stages) - set(STAGES))}; choose from {list(STAGES)} or 'report' (only rewrite the report)"
        )
    if args.small:
        splits, view_sets = ["seen"], [benchmark.ViewSet("seen", tuple(sorted(SAMPLE_VIEWS.glob("scene_*_view_*.npz")))[:2])]
        ablation_sets, train_dirs, base_config = view_sets, [str(SAMPLE_VIEWS)], SMOKE_CONFIG
        args.ablation_steps, args.sim_scenes = min(args.ablation_steps, 2), min(args.sim_scenes, 1)
        sim_config = simulation.ExperimentConfig(object_counts=(5,), scenes_per_count=args.sim_scenes, max_attempts=2)
    else:
        splits = [s for s in args.splits.split(",") if s]
        view_sets = [benchmark.select_views(args.data / s, s, args.scenes, args.views_per_scene) for s in splits]
        ablation_sets = [benchmark.select_views(args.data / s, s, args.ablation_scenes, 1) for s in splits]
        train_dirs, base_config = None, ablation.BASE_CONFIG
        sim_config = simulation.ExperimentConfig(scenes_per_count=args.sim_scenes)
    for views in view_sets if {"ap", "ablation"} & set(stages) else []:
        if not views.paths:
            raise SystemExit(f"no views for split {views.split!r} under {args.data / views.split}: generate them first (README)")
    # The fast scorer always runs (it is cheap); graspnetAPI's only when it is the main one.
    scorers = [args.scorer] + [s for s in benchmark.SCORERS if s != args.scorer and s == "fast"]
    if "ablation" not in stages:
        args.ablation_steps = 0
    if "simulation" not in stages:
        args.sim_scenes = 0
    timing_views = (1 if args.small else args.timing_views) if "timing" in stages else 0
    views = sum(len(v.paths) for v in view_sets) if "ap" in stages else 0
    ablation_views = sum(len(v.paths) for v in ablation_sets) if args.ablation_steps else 0
    estimate = estimate_seconds(views, methods, scorers, args.workers, ablation_views, timing_views * len(view_sets), args)
    print(
        f"expected runtime from scratch: about {estimate / 60:.0f} min ({views} views x {len(methods)} methods, "
        f"{len(ablation.VARIANTS) if args.ablation_steps else 0} ablation variants x {args.ablation_steps} steps, "
        f"{args.sim_scenes} simulated scenes per object count); stages already in the CSV files are skipped",
        flush=True,
    )
    started, started_at = time.monotonic(), time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    gripper = args.gripper
    predictors = {name: make_method(name, gripper, weights=args.weights) for name in methods}
    if "ap" in stages:
        benchmark.predict(out, view_sets, predictors)
        for scorer in scorers:
            benchmark.score(out, view_sets, methods, scorer, args.workers)
    if args.ablation_steps:
        weights = ablation.train_variants(out / "ablation", args.ablation_steps, train_dirs=train_dirs, base=base_config)
        variant_methods = {f"ablation:{name}": make_method("sscl", gripper, weights=path) for name, path in weights.items()}
        benchmark.predict(out, ablation_sets, variant_methods)
        benchmark.score(out, ablation_sets, list(variant_methods), "fast", args.workers)
    if args.sim_scenes:
        deadline = time.monotonic() + 60 * args.sim_minutes if args.sim_minutes else None
        players = {name: functools.partial(simulation.run_scene, method, gripper, config=sim_config) for name, method in predictors.items()}
        attempts = CsvLog(out / "attempts.csv", simulation.ATTEMPT_COLUMNS)
        simulation.run_experiment(attempts, players, sim_config, deadline)
    if timing_views:
        benchmark.time_methods(out, view_sets, predictors, timing_views)
    command = "python -m model.evaluation " + " ".join(shlex.quote(a) for a in (argv if argv is not None else sys.argv[1:]))
    if stages:
        append_json_line(
            out / INVOCATIONS, {"started": started_at, "minutes": round((time.monotonic() - started) / 60, 1), "command": command}
        )
    # The variants, their budget and their views as the output folder holds them, whichever invocation made them.
    scored_views = {
        name: sum(len(benchmark.precision_paths(out, "fast", f"ablation:{name}", s)) for s in splits) for name in ablation.VARIANTS
    }
    ablations = [name for name, count in scored_views.items() if count]
    budgets = sorted({ablation.steps_done(out / "ablation" / name) for name in ablations})
    scored = sorted({scored_views[name] for name in ablations})
    meta = {
        # what the report holds, so that two reports never share a title
        "title": f"{', '.join(methods)} on {', '.join(splits)}" + (" (CI size)" if args.small else ""),
        "commands": [
            f"{r['command']}  # started {r['started']}, {r['minutes']} min" + (f"; {r['note']}" if r.get("note") else "")
            for r in read_json_lines(out / INVOCATIONS)
        ],
        "scorers": scorers,
        "facts": {
            "views": ", ".join(
                f"{v.split}: {len(v.paths)} views of {len({p.name.split('_view_')[0] for p in v.paths})} scenes" for v in view_sets
            ),
            "machine": "2 CPU cores, no GPU",
            "SSCL weights": str(args.weights),
        },
        "ablation_budget": f"Budget: every variant trained from scratch for {'/'.join(map(str, budgets))} steps (batch and points of `{base_config.name}`), "
        f"on the same views; scored on {'/'.join(map(str, scored))} views (1 per scene).",
        "simulation": f"Novel-split objects, one oblique RGB-D view per attempt, at most {sim_config.max_attempts} attempts per scene; "
        "success = lifted and still held after the wait; completion = objects removed / objects on the table after the drop "
        "(objects placed). A dropped pile that never came to rest was redrawn from the next layout seed, the same for every method; "
        "an attempt after which the physics diverged counts as a failure and ends its scene. "
        "Counts of scenes, objects and attempts are per row.",
    }
    print(f"report: {write_report(out, methods, splits, ablations, meta)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
