"""Command line of the data engine.

python -m model.data generate --split train --scenes 500 --views 4 --seed 0 --workers 2 --out data/train
python -m model.data generate ... --shard 0/4        # one of 4 independent parts
python -m model.data generate --split train_varied --scenes 1500 --views 4 --workers 2 --out data/train_varied
python -m model.data generate --split wild --scenes 30 --views 2 --out data/wild
python -m model.data annotate --split train --workers 2
python -m model.data bench
python -m model.data sample --out model/data/sample
python -m model.data relabel --dir data/train --workers 2     # upgrade views to this format
python -m model.data label-quality --dir model/data/sample [--radius 0.005 0.01 --margin 0.1]
python -m model.data picture --dir data/train_varied --dir data/wild --out docs/data/world_grid.png
"""

from __future__ import annotations

import argparse
import logging
import multiprocessing
import shutil
import statistics
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

import numpy as np
from tqdm import tqdm

from model.data.annotate import AnnotationCache, annotate_object
from model.data.generate import RESOLUTIONS, GenerationConfig, SceneGenerator, shard_indices
from model.data.label_quality import label_quality
from model.data.labels import LabelConfig
from model.data.objects import SPLITS, get_object, usable_objects
from model.data.views import load_view, view_paths
from model.data.world import WorldConfigError
from model.geometry.gripper import add_gripper_option

DEFAULT_CACHE = Path("cache/annotations")
log = logging.getLogger("model.data")


def _parse_shard(text: str) -> tuple[int, int]:
    try:
        part, parts = (int(x) for x in text.split("/"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--shard must look like I/N, got {text!r}") from None
    if not 0 <= part < parts:
        raise argparse.ArgumentTypeError(f"--shard {text}: need 0 <= I < N")
    return part, parts


def generate(args: argparse.Namespace) -> int:
    config = GenerationConfig(
        split=args.split,
        scenes=args.scenes,
        views=args.views,
        seed=args.seed,
        num_points=args.num_points,
        resolution=args.resolution,
        world=args.world,
    )
    try:
        generator = SceneGenerator(config, args.out, args.cache, args.gripper)
    except WorldConfigError as error:
        raise SystemExit(f"error: {error}") from None
    indices = [i for i in shard_indices(args.scenes, args.shard) if not generator.is_done(i)]
    print(
        f"{args.split}: {len(indices)} scenes to generate into {args.out} "
        f"({args.scenes} in all, shard {args.shard[0]}/{args.shard[1]}), {args.workers} workers"
    )
    started = time.perf_counter()
    views = skipped = 0
    if args.workers > 1:
        context = multiprocessing.get_context("spawn")
        pool = context.Pool(args.workers)
        # Mesh and annotation caches live per worker process, so each worker loads a mesh once.
        results = pool.imap_unordered(generator.generate, indices)
    else:
        pool, results = None, map(generator.generate, indices)
    for manifest in tqdm(results, total=len(indices), unit="scene", dynamic_ncols=True):
        views += len(manifest["views"])
        skipped += len(manifest["skipped"])
    if pool is not None:
        pool.close()
        pool.join()
    elapsed = time.perf_counter() - started
    print(f"wrote {views} views in {elapsed:.0f} s; {skipped} skipped items (reasons in the scene manifests)")
    return 0


def annotate(args: argparse.Namespace) -> int:
    names = [spec.name for spec in usable_objects(args.split)][: args.limit]
    counts, seconds = [], []
    cache = AnnotationCache(args.cache, args.gripper)
    with multiprocessing.get_context("spawn").Pool(args.workers) as pool:
        jobs = pool.imap_unordered(partial(annotate_object, cache), names)
        for _name, count, elapsed in tqdm(jobs, total=len(names), unit="object"):
            counts.append(count)
            if np.isfinite(elapsed):
                seconds.append(elapsed)
    print(
        f"{len(names)} objects: mean {np.mean(counts):.0f} grasps/object (min {min(counts)}, "
        f"{sum(c == 0 for c in counts)} with none)" + (f"; {statistics.median(seconds):.2f} s/object median (new ones)" if seconds else "")
    )
    return 0


def relabel(args: argparse.Namespace) -> int:
    """Recompute the labels of existing view files in place, after a change of the labelling rule."""
    paths = view_paths(args.dir)
    generator = SceneGenerator(GenerationConfig(split="train", scenes=0), args.dir, args.cache, args.gripper)
    with multiprocessing.get_context("spawn").Pool(args.workers) as pool:
        for _ in tqdm(pool.imap_unordered(generator.relabel, paths), total=len(paths), unit="view"):
            pass
    print(f"relabelled {len(paths)} views in {args.dir}")
    return 0


def label_quality_table(args: argparse.Namespace) -> int:
    """Label-quality figures of stored views, or of their labels recomputed under other settings."""
    paths = view_paths(args.dir)[: args.views]
    if not paths:
        raise SystemExit(f"no view files under {args.dir}")
    if args.radius or args.margin or args.candidates:
        defaults = LabelConfig()
        settings = [
            LabelConfig(radius, margin, candidates)
            for radius in (args.radius or [defaults.mapping_radius])
            for margin in (args.margin or [defaults.score_margin])
            for candidates in (args.candidates or [defaults.max_candidates])
        ]
    else:
        settings = [None]
    rows = []
    for setting in settings:
        generator = SceneGenerator(
            GenerationConfig(split="train", scenes=0, labels=setting or LabelConfig()), args.dir, args.cache, args.gripper
        )
        views = [generator.relabelled(path) if setting else load_view(path) for path in paths]
        figures = [label_quality(view.points, view.labels) for view in views]
        row = {
            "setting": "stored"
            if setting is None
            else f"radius {setting.mapping_radius * 1000:g} mm, margin {setting.score_margin:g}, K {setting.max_candidates}"
        }
        row.update({name: float(np.nanmedian([f[name] for f in figures])) for name in figures[0]})
        rows.append(row)
    names = list(rows[0])
    print(f"label quality, median over {len(paths)} views of {args.dir}")
    print("| " + " | ".join(names) + " |")
    print("|" + "---|" * len(names))
    for row in rows:
        print("| " + " | ".join(row[n] if n == "setting" else f"{row[n]:.3g}" for n in names) + " |")
    return 0


def bench(args: argparse.Namespace) -> int:
    """Seconds per object annotation (fresh cache) and per view (annotations cached), one process."""
    with tempfile.TemporaryDirectory() as scratch:
        cache = AnnotationCache(Path(scratch) / "cache", args.gripper)
        per_object, counts = [], []
        for name in [f"blob{i:03d}" for i in range(0, 700, 700 // args.objects)][: args.objects]:
            started = time.perf_counter()
            counts.append(len(cache.get(get_object(name))))
            per_object.append(time.perf_counter() - started)
        print(
            f"annotation: {statistics.median(per_object):.2f} s/object median over {len(per_object)} objects, "
            f"{np.mean(counts):.0f} grasps/object mean"
        )
        config = GenerationConfig(split="train", scenes=args.scenes, views=args.views, resolution="640x480")
        generator = SceneGenerator(config, Path(scratch) / "warm", Path(scratch) / "cache", args.gripper)
        for index in range(args.scenes):  # first pass fills the annotation cache
            generator.generate(index)
        timed = SceneGenerator(config, Path(scratch) / "timed", Path(scratch) / "cache", args.gripper)
        per_view = []
        for index in range(args.scenes):
            started = time.perf_counter()
            views = len(timed.generate(index)["views"])
            if views:
                per_view.append((time.perf_counter() - started) / views)
        print(
            f"views (cached annotations, physics included): {statistics.median(per_view):.2f} s/view median, "
            f"p90 {np.percentile(per_view, 90):.2f} over {len(per_view)} scenes x {args.views} views, one process"
        )
    return 0


def sample(args: argparse.Namespace) -> int:
    """The small committed samples: a fixed test scene of the seen split, 3 views at 640 x 480
    (model.SAMPLE_VIEWS), or 2 at 1280 x 720 for the benchmark (model.SAMPLE_VIEWS_1280X720)."""
    out = Path(args.out)
    with tempfile.TemporaryDirectory() as scratch:
        config = GenerationConfig(split="seen", scenes=1, views=args.views, seed=2026, resolution=args.resolution, min_objects=6)
        manifest = SceneGenerator(config, scratch, args.cache, args.gripper).generate(0)
        out.mkdir(parents=True, exist_ok=True)
        for name in manifest["views"]:
            shutil.copy(Path(scratch) / name, out / name)
    print(f"wrote {len(manifest['views'])} views to {out}")
    return 0


def picture(args: argparse.Namespace) -> int:
    from model.data.picture import view_grid  # matplotlib only for this command

    view_grid(args.dir, args.per_row, args.out)
    print(f"wrote {args.out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m model.data", description=__doc__.splitlines()[0])
    parser.add_argument("--log-level", default="WARNING")
    commands = parser.add_subparsers(dest="command", required=True)
    # Labels are made for one gripper; the annotation cache keeps each gripper's apart.
    labelled = argparse.ArgumentParser(add_help=False)
    add_gripper_option(labelled, "the gripper to label grasps for")

    gen = commands.add_parser("generate", help="generate labelled views of one split", parents=[labelled])
    gen.add_argument("--split", choices=SPLITS, required=True)
    gen.add_argument("--scenes", type=int, required=True)
    gen.add_argument("--views", type=int, default=4)
    gen.add_argument("--seed", type=int, default=0)
    gen.add_argument("--workers", type=int, default=1)
    gen.add_argument("--out", type=Path, required=True)
    gen.add_argument("--cache", type=Path, default=DEFAULT_CACHE)
    gen.add_argument("--shard", type=_parse_shard, default=(0, 1), help="I/N: generate part I of N")
    gen.add_argument("--num-points", type=int, default=20000)
    gen.add_argument("--resolution", choices=sorted(RESOLUTIONS), default="mixed", help="image sizes of the classic world")
    gen.add_argument("--world", default=None, help="model/config/worlds/<name>.yaml; default: the split's world")
    gen.set_defaults(run=generate)

    ann = commands.add_parser("annotate", help="fill the per-object grasp annotation cache", parents=[labelled])
    ann.add_argument("--split", choices=SPLITS, required=True)
    ann.add_argument("--workers", type=int, default=1)
    ann.add_argument("--limit", type=int, default=None)
    ann.add_argument("--cache", type=Path, default=DEFAULT_CACHE)
    ann.set_defaults(run=annotate)

    rel = commands.add_parser("relabel", help="recompute the labels of existing views in place", parents=[labelled])
    rel.add_argument("--dir", type=Path, required=True)
    rel.add_argument("--workers", type=int, default=1)
    rel.add_argument("--cache", type=Path, default=DEFAULT_CACHE)
    rel.set_defaults(run=relabel)

    qual = commands.add_parser("label-quality", help="how smooth and coherent the labels of some views are", parents=[labelled])
    qual.add_argument("--dir", type=Path, required=True)
    qual.add_argument("--views", type=int, default=16)
    qual.add_argument("--cache", type=Path, default=DEFAULT_CACHE)
    qual.add_argument("--radius", type=float, nargs="*", help="recompute the labels at these mapping radii (m)")
    qual.add_argument("--margin", type=float, nargs="*", help="... and these score margins")
    qual.add_argument("--candidates", type=int, nargs="*", help="... and these K")
    qual.set_defaults(run=label_quality_table)

    ben = commands.add_parser("bench", help="seconds per object annotation and per view", parents=[labelled])
    ben.add_argument("--objects", type=int, default=10)
    ben.add_argument("--scenes", type=int, default=5)
    ben.add_argument("--views", type=int, default=4)
    ben.set_defaults(run=bench)

    smp = commands.add_parser("sample", help="regenerate the committed sample views", parents=[labelled])
    smp.add_argument("--out", type=Path, default=Path("model/data/sample"))
    smp.add_argument("--resolution", choices=sorted(RESOLUTIONS), default="640x480")
    smp.add_argument("--views", type=int, default=3)
    smp.add_argument("--cache", type=Path, default=DEFAULT_CACHE)
    smp.set_defaults(run=sample)

    pic = commands.add_parser("picture", help="a grid of sample views, one row per directory")
    pic.add_argument("--dir", type=Path, action="append", required=True)
    pic.add_argument("--per-row", type=int, default=6)
    pic.add_argument("--out", type=Path, required=True)
    pic.set_defaults(run=picture)

    args = parser.parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(), format="%(levelname)s %(name)s: %(message)s")
    return args.run(args)


if __name__ == "__main__":
    sys.exit(main())
