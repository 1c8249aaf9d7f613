"""Append-only CSV logs, as VGN keeps its experiments: one row per event, written as it happens.

A run resumes by reading what its CSV already holds. Each row is written with one ``write`` and
flushed, so a killed run loses at most the row in flight; a torn last line is skipped on reading.
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path


class CsvLog:
    def __init__(self, path: str | Path, columns: list[str]):
        self.path, self.columns = Path(path), list(columns)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            # Exclusive creation: runs sharing an output folder (one per method) never truncate each other.
            with open(self.path, "x", newline="") as stream:
                stream.write(",".join(self.columns) + "\n")
        except FileExistsError:
            with open(self.path, newline="") as stream:
                header = next(csv.reader(stream), [])
            if header != self.columns:
                raise ValueError(f"{self.path}: columns {header} differ from {self.columns}; use another output folder") from None

    def rows(self) -> list[dict[str, str]]:
        with open(self.path, newline="") as stream:
            return [row for row in csv.DictReader(stream) if None not in row.values() and len(row) == len(self.columns)]

    def append(self, **values) -> None:
        missing, unknown = set(self.columns) - set(values), set(values) - set(self.columns)
        if missing or unknown:
            raise ValueError(f"{self.path}: row lacks {sorted(missing)} / has columns the log does not: {sorted(unknown)}")
        line = ",".join(_cell(values[column]) for column in self.columns) + "\n"
        with open(self.path, "a", newline="") as stream:
            stream.write(line)
            stream.flush()
            os.fsync(stream.fileno())


def _cell(value) -> str:
    text = f"{value:.6g}" if isinstance(value, float) else str(value)
    if any(character in text for character in ',"\n'):
        raise ValueError(f"CSV value {text!r} holds a separator")
    return text


def append_json_line(path: str | Path, record: dict) -> None:
    """One JSON object per line, appended with one write (for records whose values hold commas)."""
    with open(path, "a") as stream:
        stream.write(json.dumps(record, sort_keys=True) + "\n")
        stream.flush()
        os.fsync(stream.fileno())


def read_json_lines(path: str | Path) -> list[dict]:
    """The records of ``append_json_line``; a torn last line is skipped."""
    if not Path(path).exists():
        return []
    records = []
    for line in Path(path).read_text().splitlines():
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return records
