"""The house's import rules, read from the source (no import runs):

* model/ is the core: it imports nothing from the wire's edge (service/, clients/) or from tools/;
* service/ never imports tools/ (research code stays out of the image);
* packaged code (model/, service/, clients/) never opens a path under tests/: sample data is package
  data (``model.SAMPLE_VIEWS``) or a CLI argument.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FORBIDDEN_IMPORTS = {"model": {"service", "clients", "tools"}, "service": {"tools"}, "clients": {"model", "service", "tools"}}


def _sources(package: str) -> list[Path]:
    return [path for path in sorted((ROOT / package).rglob("*.py")) if "grpc_gen" not in path.parts]


def _imported_packages(tree: ast.AST) -> set[str]:
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def _docstrings(tree: ast.AST) -> set[int]:
    """ids of the string nodes that are docstrings (they may name test files; code may not open them)."""
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
                found.add(id(first.value))
    return found


def _test_paths(tree: ast.AST) -> list[str]:
    docstrings = _docstrings(tree)
    return [
        node.value
        for node in ast.walk(tree)
        if isinstance(node, ast.Constant)
        and isinstance(node.value, str)
        and id(node) not in docstrings
        and (node.value == "tests" or node.value.startswith(("tests/", "./tests/")))
    ]


@pytest.mark.parametrize("package", sorted(FORBIDDEN_IMPORTS))
def test_a_package_imports_nothing_above_its_layer(package):
    offenders = {
        str(path.relative_to(ROOT)): sorted(_imported_packages(ast.parse(path.read_text())) & FORBIDDEN_IMPORTS[package])
        for path in _sources(package)
    }
    assert not {path: names for path, names in offenders.items() if names}


@pytest.mark.parametrize("package", ["model", "service", "clients"])
def test_packaged_code_opens_no_path_under_tests(package):
    offenders = {str(path.relative_to(ROOT)): _test_paths(ast.parse(path.read_text())) for path in _sources(package)}
    assert not {path: strings for path, strings in offenders.items() if strings}


def test_the_rules_catch_an_offender():
    """The checks above can fail: a core module that imports the client and reads tests/."""
    tree = ast.parse('"""Doc naming tests/x.py."""\nfrom clients.schemas import GraspOut\nimport service.app\nSAMPLE = "tests/data"\n')
    assert _imported_packages(tree) & FORBIDDEN_IMPORTS["model"] == {"clients", "service"}
    assert _test_paths(tree) == ["tests/data"]
