"""Shape of the code (STYLE rules 5, 7 and 9): no function in corrcore/ or corrcore_app/ takes more
than 16 parameters (kernel arguments go in NamedTuples grouped by lifetime, as corrcore.simulation.arrays),
no module is longer than 450 lines, and every numba kernel is cached and releases the GIL
(``@njit(cache=True, nogil=True)``: the app's and the sweeps' worker threads run them in parallel)."""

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


def _njit_decorators(tree):
    """(function name, decorator call) of every ``@njit(...)`` / ``@nb.njit(...)`` / ``@numba.njit(...)``
    and bare ``@njit``."""
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for dec in node.decorator_list:
                target = dec.func if isinstance(dec, ast.Call) else dec
                name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
                if name in ("njit", "jit"):
                    yield node.name, dec


def test_njit_decorators_are_found():
    tree = ast.parse("@nb.njit(cache=True)\ndef f(): pass\n@njit\ndef g(): pass")
    assert [name for name, _ in _njit_decorators(tree)] == ["f", "g"]


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_kernel_is_cached_and_releases_the_gil(path):
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    missing = []
    for name, dec in _njit_decorators(tree):
        options = {k.arg: k.value for k in dec.keywords} if isinstance(dec, ast.Call) else {}
        if not all(isinstance(options.get(k), ast.Constant) and options[k].value is True
                   for k in ("cache", "nogil")):
            missing.append(name)
    assert not missing, f"{path.relative_to(ROOT)}: without cache=True, nogil=True: {', '.join(missing)}"
