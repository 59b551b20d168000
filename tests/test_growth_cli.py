"""``corrcore growth``: JSON shape, the default (converged) ring and its check, one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from corrcore.cli import main


def run_cli(args, capsys):
    code = main(["growth", *args])
    out, err = capsys.readouterr()
    return code, out, err


def test_json_with_bays(capsys):
    code, out, err = run_cli(["--speeds-kmh", "120:160:3", "--wavelengths-m", "0.08:0.16:4", "--bays", "11",
                              "--json"], capsys)
    assert code == 0, err
    d = json.loads(out)
    assert d["speed_kmh"] == pytest.approx([120.0, 140.0, 160.0])
    assert d["wavelength_m"] == pytest.approx([0.08, 0.106667, 0.133333, 0.16], rel=1e-5)
    for key in ("growth_rate_per_passage", "wear_amplitude_per_passage", "wear_phase_deg"):
        assert np.asarray(d[key]).shape == (3, 4)
    g, a, p = (np.asarray(d[k]) for k in ("growth_rate_per_passage", "wear_amplitude_per_passage", "wear_phase_deg"))
    assert np.allclose(g, -a * np.cos(np.radians(p)))
    assert d["track"] == "ring" and d["n_bays"] == 11 and d["default_ring"] is False
    assert np.asarray(d["forces"]["N"]["abs"]).shape == (3, 4)


def test_default_is_a_converged_ring_and_says_so(capsys):
    from corrcore.growth.model import DEFAULT_BAYS
    code, out, err = run_cli(["--speeds-kmh", "140:200:3", "--wavelengths-m", "0.1:0.16:3", "--json"], capsys)
    assert code == 0, err
    d = json.loads(out)
    assert d["n_bays"] == DEFAULT_BAYS and d["default_ring"] is True
    assert "converged" in d["track_description"]
    c = d["convergence"]
    assert c["reference_bays"] == 2 * DEFAULT_BAYS and c["points"] == 9
    assert c["max_change_over_max"] < 0.05


def test_text_output(capsys):
    code, out, err = run_cli(["--speeds-kmh", "142:142:1", "--wavelengths-m", "0.11:0.11:1", "--bays", "11"], capsys)
    assert code == 0, err
    assert "growth map on the ring of 11 sleeper bays" in out and "per passage" in out


@pytest.mark.parametrize("args, words", [
    (["--speeds-kmh", "100:250", "--wavelengths-m", "0.04:0.2:5"], "--speeds-kmh"),
    (["--speeds-kmh", "0:250:5", "--wavelengths-m", "0.04:0.2:5"], "--speeds-kmh"),
    (["--speeds-kmh", "100:250:5", "--wavelengths-m", "0.001:0.2:5"], "--wavelengths-m"),
    (["--speeds-kmh", "100:250:5", "--wavelengths-m", "0.04:0.2:5", "--bays", "3"], "--bays"),
    (["--speeds-kmh", "100:250:5", "--wavelengths-m", "0.04:0.2:5", "--model", "stiff"], "--model"),
    (["--speeds-kmh", "100:250:5", "--wavelengths-m", "0.04:0.2:5", "--sidebands", "9"], "--sidebands"),
    (["--speeds-kmh", "100:250:1000", "--wavelengths-m", "0.04:0.2:2000"], "estimated"),
    (["--speeds-kmh", "100:500:5", "--wavelengths-m", "0.02:0.2:5"], "modal truncation"),
    (["--speeds-kmh", "100:250:5", "--wavelengths-m", "0.04:0.2:5", "--params", "/nonexistent.json"],
     "parameters file"),
    (["--speeds-kmh", "100:250:5", "--wavelengths-m", "0.04:0.2:5", "--geometry", "/nonexistent.json"], "nonexistent"),
])
def test_bad_input_is_one_line_exit_2(args, words, capsys):
    code, out, err = run_cli(args, capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("corrcore growth: error:") and words in lines[0]


def test_help_lists_growth():
    out = subprocess.run([sys.executable, "-m", "corrcore.cli", "--help"], capture_output=True, text=True).stdout
    assert "growth" in out
