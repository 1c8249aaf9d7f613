"""Write requirements/<group>.lock from the installed venv: every package each dependency group of
pyproject.toml pulls in, pinned at its installed version, listed in the first group that needs it.

    .venv/bin/python scripts/lock_groups.py      # after installing a new or upgraded dependency

Groups install in order (serve, then train, eval, dev), so a later lock holds only what the earlier
ones lack: the service image installs serve.lock alone.
"""

from __future__ import annotations

import functools
import importlib.metadata as metadata
import os
import tempfile
import tomllib
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[1]
GROUPS = ("serve", "train", "eval", "dev")
PROJECT = "sscl-grasp"


def closure(requirements: list[str]) -> dict[str, str]:
    """{canonical name: installed 'Name==version'} of the requirements and everything they need."""
    found: dict[str, str] = {}
    pending = [Requirement(text) for text in requirements]
    while pending:
        requirement = pending.pop()
        name = canonicalize_name(requirement.name)
        if name == PROJECT:  # a self-reference such as sscl-grasp[train]
            pending += [Requirement(text) for text in extra_requirements(requirement.extras)]
            continue
        if name in found:
            continue
        distribution = metadata.distribution(requirement.name)
        found[name] = (
            f"{distribution.metadata['Name']}=={distribution.version.split('+')[0]}"  # no local tag: torch's +cpu comes from the index
        )
        for text in distribution.requires or []:
            dependency = Requirement(text)
            active = dependency.marker is None or any(dependency.marker.evaluate({"extra": extra}) for extra in (requirement.extras | {""}))
            if active:
                pending.append(dependency)
    return found


@functools.cache
def project_table() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]


def extra_requirements(extras: set[str]) -> list[str]:
    optional = project_table()["optional-dependencies"]
    return [text for extra in extras for text in optional[extra]]


def main() -> None:
    project = project_table()
    direct = {"serve": project["dependencies"], **{group: extra_requirements({group}) for group in GROUPS[1:]}}
    if (ROOT / "requirements" / "eval-imports.txt").exists():  # what the --no-deps packages import
        direct["eval"] = direct["eval"] + [
            line.split("==")[0]
            for line in (ROOT / "requirements" / "eval-imports.txt").read_text().splitlines()
            if line and not line.startswith("#")
        ]
    seen: set[str] = set()
    for group in GROUPS:
        pins = {name: pin for name, pin in closure(direct[group]).items() if name not in seen}
        seen |= set(pins)
        target = ROOT / "requirements" / f"{group}.lock"
        text = f"# {group}: written by scripts/lock_groups.py; install after the groups before it.\n"
        text += "".join(f"{pins[name]}\n" for name in sorted(pins))
        with tempfile.NamedTemporaryFile("w", dir=target.parent, delete=False) as temporary:
            temporary.write(text)
        os.replace(temporary.name, target)
        print(f"{target.relative_to(ROOT)}: {len(pins)} packages")


if __name__ == "__main__":
    main()
