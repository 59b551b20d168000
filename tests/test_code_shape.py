"""Shape of the code (STYLE rules 7 and 9): no function in corrcore/ or corrcore_app/ takes more than
16 parameters (kernel arguments go in NamedTuples grouped by lifetime, as corrcore.simulation.arrays),
and no module is longer than 450 lines."""

from __future__ import annotations

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
PACKAGES = ("corrcore", "corrcore_app")
MAX_PARAMETERS = 16
MAX_LINES = 450


def _modules():
    return sorted(p for package in PACKAGES for p in (ROOT / package).rglob("*.py"))


def parameter_count(node: ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda) -> int:
    """Every name a call can bind: positional-only, positional, keyword-only, *args and **kwargs."""
    a = node.args
    return (len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs) + (a.vararg is not None)
            + (a.kwarg is not None))


def test_parameter_count_counts_every_kind():
    tree = ast.parse("def f(a, /, b, *c, d, **e): pass")
    assert parameter_count(tree.body[0]) == 5


def test_the_packages_are_found():
    assert any(p.name == "_kernels.py" for p in _modules())
    assert {p.relative_to(ROOT).parts[0] for p in _modules()} == set(PACKAGES)


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_function_takes_more_than_16_parameters(path):
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    wide = [f"{getattr(node, 'name', 'lambda')} (line {node.lineno}): {parameter_count(node)} parameters"
            for node in ast.walk(tree)
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            and parameter_count(node) > MAX_PARAMETERS]
    assert not wide, f"{path.relative_to(ROOT)}: " + "; ".join(wide)


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_module_is_longer_than_450_lines(path):
    lines = len(path.read_text(encoding="utf-8").splitlines())
    assert lines <= MAX_LINES, f"{path.relative_to(ROOT)}: {lines} lines"
