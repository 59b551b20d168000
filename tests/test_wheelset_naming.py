"""Mode names are in one style on every geometry: "<ordinal> <category>", the category one of the
paper's Table 3 words for a wheelset (torsional, bending, umbrella, axial extension, wheel mode with
n nodal diameters) or the same form for a generic solid (torsional, axisymmetric, mode with n nodal
diameters), so the app's mode choices read alike whichever geometry is on show."""

from __future__ import annotations

import re

import pytest

from corrcore.wheelset import build_model
from corrcore.wheelset.presets import ring, slender_shaft, thin_disc

ORDINAL = r"(first|second|third|fourth|fifth|sixth|seventh|eighth|ninth|tenth|\d+(st|nd|rd|th))"
CATEGORY = (r"(torsional|bending|umbrella|axial extension|axisymmetric|"
            r"(wheel )?mode, \w+ nodal diameters?(, (anti)?symmetric)?)")
STYLE = re.compile(rf"^{ORDINAL} {CATEGORY}$")


def _elastic_names(model):
    return [row["name"] for row in model.modes_table() if not row["rigid"]]


def test_the_paper_wheelset_names_follow_the_style(paper_model):
    names = _elastic_names(paper_model)
    assert names and all(STYLE.match(n) for n in names), [n for n in names if not STYLE.match(n)]
    assert "first torsional" in names and "first bending" in names


@pytest.mark.parametrize("geometry", [ring, thin_disc, slender_shaft], ids=["ring", "thin-disc", "slender-shaft"])
def test_a_generic_solid_names_follow_the_same_style(geometry, monkeypatch):
    monkeypatch.setenv("CORRCORE_CACHE_DIR", "off")
    g = geometry()
    size = max(r.r_max - r.r_min for r in g.rectangles) / 3
    model = build_model(g, size, 3000.0, n_max=2)
    names = _elastic_names(model)
    assert names and all(STYLE.match(n) for n in names), [n for n in names if not STYLE.match(n)]
    assert len(names) == len(set(names))
