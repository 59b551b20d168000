"""Shared fixtures: small example solids and the paper wheelset, built once per session."""

from __future__ import annotations

import os

import pytest


def pytest_collection_modifyitems(config, items):
    """Browser tests are slow tests too (``-m "not slow"`` gives the quick tier)."""
    for item in items:
        if item.get_closest_marker("browser"):
            item.add_marker(pytest.mark.slow)


@pytest.fixture(scope="session", autouse=True)
def _isolated_cache(tmp_path_factory):
    """Build models afresh in a session folder: a stale developer cache must not hide a change."""
    os.environ["CORRCORE_CACHE_DIR"] = str(tmp_path_factory.mktemp("corrcore-cache"))
    yield


@pytest.fixture(scope="session")
def paper_model():
    from corrcore.wheelset import load_model
    return load_model("paper")


@pytest.fixture(scope="session")
def small_stepper_factory(paper_model):
    """Steppers of the short coupled case of tests/_simulation_fixtures.py (2 bays, 0.1 m, 142 km/h)."""
    from _simulation_fixtures import stepper_factory
    return stepper_factory(paper_model)


@pytest.fixture(scope="session")
def shaft_model():
    """Free steel shaft, L = 1 m, R = 0.05 m (L/R = 20)."""
    from corrcore.wheelset import Rectangle, SolidGeometry, build_model
    return build_model(SolidGeometry((Rectangle(-0.5, 0.5, 0.0, 0.05),)), 0.025, 4000.0, n_max=2)


@pytest.fixture(scope="session")
def disc_model():
    """Free thin steel disc, radius 0.5 m, thickness 10 mm."""
    from corrcore.wheelset import build_model
    from corrcore.wheelset.presets import thin_disc
    return build_model(thin_disc(), 0.01, 300.0, n_max=3)
