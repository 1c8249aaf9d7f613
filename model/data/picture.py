"""A picture of sample views (docs/DATA.md): per view its colour image, and its measured depth with
the objects' pixels over it (everything else is background), two rows per directory."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402

from model.data.views import load_view, view_paths  # noqa: E402


def view_grid(directories: list[Path], per_row: int, out: Path) -> None:
    """Write a grid of ``per_row`` views from each directory (every k-th file, so scenes differ)."""
    figure, axes = plt.subplots(len(directories) * 2, per_row, figsize=(2.6 * per_row, 4.2 * len(directories)), squeeze=False)
    for row, directory in enumerate(directories):
        paths = view_paths(directory)
        if not paths:
            raise SystemExit(f"no view files under {directory}")
        chosen = [paths[i] for i in np.linspace(0, len(paths) - 1, per_row).astype(int)]
        for column, path in enumerate(chosen):
            view = load_view(path)
            top, bottom = axes[2 * row, column], axes[2 * row + 1, column]
            top.imshow(view.color_image)
            top.set_title(f"{Path(directory).name}: {view.sensor}, {view.camera_model}", fontsize=7)
            depth = view.depth_image / 1000.0
            bottom.imshow(depth, cmap="gray")
            mask = np.where(view.instance_image > 0, 1.0, np.nan)
            bottom.imshow(mask, cmap=ListedColormap(["red"]), vmin=0, vmax=1, alpha=0.7)
            bottom.set_title("depth (grey, black = missing); objects (red)", fontsize=7)
            for axis in (top, bottom):
                axis.set_axis_off()
    figure.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=64)
    plt.close(figure)
