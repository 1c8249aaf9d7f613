"""Atomic file writes: a crash or a kill never leaves a half-written file under its final name."""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np


@contextlib.contextmanager
def atomic_target(path: str | Path) -> Iterator[str]:
    """Yield a temporary path beside ``path``; on success it is renamed onto ``path``, else removed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(handle)
    try:
        yield temporary
        os.chmod(temporary, 0o644)  # mkstemp creates 0600; data files are meant to be shared
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def atomic_save_npz(path: str | Path, **arrays: np.ndarray) -> None:
    """Write a compressed npz atomically."""
    with atomic_target(path) as temporary, open(temporary, "wb") as stream:
        np.savez_compressed(stream, **arrays)


def atomic_write_bytes(path: str | Path, payload: bytes) -> None:
    """Write bytes atomically."""
    with atomic_target(path) as temporary:
        Path(temporary).write_bytes(payload)


def atomic_save_json(path: str | Path, payload: dict) -> None:
    """Write indented JSON atomically."""
    with atomic_target(path) as temporary:
        Path(temporary).write_text(json.dumps(payload, indent=1))
