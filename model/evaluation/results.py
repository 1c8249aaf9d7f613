"""docs/RESULTS.md, the one place for the project's figures, written from the committed data files.

    python -m model.evaluation.results           # rewrite docs/RESULTS.md
    python -m model.evaluation.results --check   # exit 1 when the page is stale against its sources

``docs/evaluation/sources.yaml`` names, per section, the data files, the command that wrote them and
the commit it ran at. The page is computed from those files only (per-view AP rows, the model
card's validation JSON, the world figures' rows, the robot experiments' attempts, the benchmarks'
JSON), so a figure can
neither drift from its data nor appear twice. A test runs ``--check``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import yaml

from model.evaluation.robot.simulation import summarize_attempts
from model.training.metrics import validation_table

ROOT = Path(__file__).resolve().parents[2]
SOURCES = Path("docs/evaluation/sources.yaml")
PAGE = Path("docs/RESULTS.md")
AP_COLUMNS = ("AP", "AP0.8", "AP0.4")


def _rows(path: Path) -> list[dict[str, str]]:
    with open(ROOT / path, newline="") as stream:
        return list(csv.DictReader(stream))


def _number(value: float, digits: int = 2) -> str:
    return "–" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.{digits}f}"


def _provenance(entry: dict) -> list[str]:
    files = ", ".join(f"`{path}`" for path in entry["files"])
    return [f"Command: `{entry['command']}`", "", f"Commit: `{entry['commit']}`; data: {files}.", ""]


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header), *("| " + " | ".join(row) + " |" for row in rows), ""]


def ap_section(entry: dict) -> list[str]:
    """Mean AP over the views of each method and split (the mean of the per-view AP rows is the
    benchmark's AP: every view's Precision@k matrix has the same shape)."""
    splits = entry["splits"]
    header = ["method", *(f"{split} {column}" for split in splits for column in AP_COLUMNS), "views", "commit"]
    rows = []
    for row in entry["rows"]:
        scores = [r for r in _rows(Path(row["scores"])) if r["method"] == row["method"]]
        cells, views = [], []
        for split in splits:
            mine = [r for r in scores if r["split"] == split]
            views.append(str(len(mine)))
            cells += [_number(float(np.mean([float(r[c]) for r in mine])) if mine else float("nan")) for c in AP_COLUMNS]
        rows.append([row.get("label", row["method"]), *cells, "/".join(views), f"`{row['commit']}`"])
    lines = [f"## {entry['title']}", "", entry["about"], ""]
    lines += _table(header, rows)
    for row in entry["rows"]:
        lines.append(f"- {row.get('label', row['method'])}: `{row['command']}` (`{row['scores']}`)")
    return [*lines, ""]


def world_section(entry: dict) -> list[str]:
    """Means over the views of each file's methods; ``labels`` names each file's weights."""
    table = []
    for path in entry["files"]:
        figures: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
        for row in _rows(Path(path)):
            for name in ("top50_on_object", "background_as_object"):
                if row[name] not in ("", "nan"):
                    figures[row["method"]][name].append(float(row[name]))
        for method, values in figures.items():
            on_object, background = values["top50_on_object"], values["background_as_object"]
            table.append([
                f"{entry.get('labels', {}).get(path, '')} {method}".strip(),
                _number(100 * np.mean(on_object), 1) if on_object else "–",
                _number(100 * np.mean(background), 1) if background else "–",
                str(len(on_object)),
            ])  # fmt: skip
    header = ["method", "best 50 with an object between the jaws, %", "support and background labelled object, %", "views"]
    return [f"## {entry['title']}", "", entry["about"], "", *_table(header, table), *_provenance(entry)]


def card_section(entry: dict) -> list[str]:
    """A model card's validation file (model.training.card): every figure at each point density,
    beside the trivial predictor's and the normal rule's."""
    figures = {int(density): values for density, values in json.loads((ROOT / entry["files"][0]).read_text()).items()}
    return [f"## {entry['title']}", "", entry["about"], "", *validation_table(figures), "", *_provenance(entry)]


def robot_section(entry: dict) -> list[str]:
    table = []
    for path in entry["files"]:
        for (method, count), figures in summarize_attempts(_rows(Path(path))).items():
            table.append([entry["experiments"][path], method, str(count), str(figures["scenes"]), str(figures["attempts"]),
                          _number(100 * figures["success_rate"], 1), _number(100 * figures["completion_rate"], 1)])  # fmt: skip
    header = ["experiment", "method", "objects", "scenes", "attempts", "success %", "completion %"]
    return [f"## {entry['title']}", "", entry["about"], "", *_table(header, table), *_provenance(entry)]


def bench_section(entry: dict) -> list[str]:
    """The pipeline benchmark's JSON (tools.bench.pipeline --out): per frame size, each stage's
    median and p90, then Contact-GraspNet's ratio and the process's peak RSS."""
    report = json.loads((ROOT / entry["files"][0]).read_text())
    sizes = list(report["sizes"])
    names = list(dict.fromkeys(name for size in sizes for name, value in report["sizes"][size].items() if isinstance(value, dict)))
    table = []
    for name in names:
        cells = []
        for size in sizes:
            figures = report["sizes"][size].get(name)
            cells += [_number(figures["median_ms"], 1), _number(figures["p90_ms"], 1)] if figures else ["–", "–"]
        table.append([name, *cells])
    header = ["stage (ms)", *(f"{size} {statistic}" for size in sizes for statistic in ("median", "p90"))]
    ratios = [
        f"{size}: {report['sizes'][size]['contact_graspnet / ours']:.2f}x"
        for size in sizes
        if "contact_graspnet / ours" in report["sizes"][size]
    ]
    served = f"; the service's own process {report['service_peak_rss_mb']:.0f} MB" if "service_peak_rss_mb" in report else ""
    notes = [
        f"Machine: {report['machine']}; {report['points']} points, {report['runs']} runs per view; peak RSS {report['peak_rss_mb']:.0f} MB{served}."
    ]
    if ratios:
        notes.append(f"Contact-GraspNet's in-process wall over ours (medians, same run): {', '.join(ratios)}.")
    return [f"## {entry['title']}", "", entry["about"], "", *_table(header, table), *notes, "", *_provenance(entry)]


def service_section(entry: dict) -> list[str]:
    """The worst-case requests' JSON (tools.bench.worst_case --out) and the container's
    (scripts/image_test.sh, IMAGE_TEST_REPORT)."""
    worst, image = (json.loads((ROOT / path).read_text()) for path in entry["files"])
    table = [[case, _number(f["body_mb"], 1), _number(f["cpu_s"]), _number(f["wall_s"]), _number(f["peak_rss_mb"], 0),
              _number(f["rss_before_mb"], 0), _number(f["grasps"], 0)] for case, f in worst["cases"].items()]  # fmt: skip
    header = ["request", "body (MB)", "CPU time (s)", "wall (s)", "peak RSS (MB)", "RSS before it (MB)", "grasps"]
    notes = [
        f"Machine: {worst['machine']}; medians of {worst['runs']} runs, each in a fresh process.",
        "",
        f"The container: image {image['image_bytes'] / 1e9:.2f} GB, {(image['image_bytes'] - image['base_bytes']) / 1e9:.2f} GB of it "
        f"the Dockerfile's layers above the stand-in base; cold start to ready {image['ready_seconds']} s; "
        f"build {image['build_seconds']} s, the whole check {image['total_seconds']} s.",
    ]
    return [f"## {entry['title']}", "", entry["about"], "", *_table(header, table), *notes, "", *_provenance(entry)]


SECTIONS = {
    "ap": ap_section,
    "world": world_section,
    "card": card_section,
    "robot": robot_section,
    "bench": bench_section,
    "service": service_section,
}


def render(sources: Path = SOURCES) -> str:
    entries = yaml.safe_load((ROOT / sources).read_text())
    lines = [
        "# Results",
        "",
        f"Every figure of the project, once, with the command and commit that made it. Written by "
        f"`python -m model.evaluation.results` from the files `{sources}` names; do not edit by hand.",
        "",
    ]
    for entry in entries:
        if entry["kind"] not in SECTIONS:
            raise ValueError(f"{sources}: unknown section kind {entry['kind']!r}; one of {sorted(SECTIONS)}")
        lines += SECTIONS[entry["kind"]](entry)
    return "\n".join(lines).rstrip() + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m model.evaluation.results", description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 when the page differs from what its sources give")
    args = parser.parse_args(argv)
    page = render()
    target = ROOT / PAGE
    if args.check:
        if not target.exists() or target.read_text() != page:
            print(f"{PAGE} is stale against {SOURCES}: run python -m model.evaluation.results", file=sys.stderr)
            return 1
        return 0
    partial = target.with_suffix(".partial")
    partial.write_text(page)
    partial.replace(target)
    print(f"wrote {PAGE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
