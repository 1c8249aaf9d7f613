"""Atomic file writes: a crash or a kill never leaves a half-written file under its final name."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

import numpy as np


def _atomic_write(path: str | Path, write: Callable[[IO[bytes]], None]) -> None:
    """Run ``write`` on a temporary file beside ``path``, then rename it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as stream:
            write(stream)
        os.chmod(temporary, 0o644)  # mkstemp creates 0600; data files are meant to be shared
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def atomic_save_npz(path: str | Path, **arrays: np.ndarray) -> None:
    """Write a compressed npz atomically."""
    _atomic_write(path, lambda stream: np.savez_compressed(stream, **arrays))


def atomic_save_json(path: str | Path, payload: dict) -> None:
    """Write indented JSON atomically."""
    _atomic_write(path, lambda stream: stream.write(json.dumps(payload, indent=1).encode()))
