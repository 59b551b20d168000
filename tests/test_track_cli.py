"""``corrcore track-receptance`` driven as a user would (through corrcore.cli.main)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import corrcore.cli as cli
from corrcore.track import build_track, table1, track_receptance


@pytest.fixture
def run_cli(monkeypatch, capsys):
    # only this sub-command is registered, so the test does not depend on the other sub-commands
    monkeypatch.setattr(cli, "COMMAND_MODULES", ["track_receptance"])

    def run(*argv):
        code = cli.main(["track-receptance", *argv])
        out = capsys.readouterr()
        return code, out.out, out.err
    return run


def test_json_answer_matches_library(run_cli):
    # default: the infinite periodic track (Bloch integral), with the phases used per frequency
    code, out, err = run_cli("--position", "midspan", "--direction", "vertical", "--freqs-hz", "100:2000:5", "--json")
    assert code == 0 and err == ""
    data = json.loads(out)
    assert set(data) >= {"frequency_hz", "H_abs", "H_phase_deg", "track", "n_phase"}
    assert data["frequency_hz"] == [100.0, 575.0, 1050.0, 1525.0, 2000.0]
    assert data["track"] == "infinite periodic" and data["n_bays"] is None and data["converged"] is True
    ref = track_receptance(build_track(table1()), data["frequency_hz"], track="infinite")
    # same computation: equal to round-off (1e-12)
    assert np.allclose(data["H_abs"], np.abs(ref.H), rtol=1e-12)
    assert np.allclose(data["H_phase_deg"], np.degrees(np.angle(ref.H)), atol=1e-9)
    assert data["n_phase"] == ref.n_phase.tolist() and min(data["n_phase"]) >= 14


def test_bays_gives_the_ring(run_cli):
    code, out, _ = run_cli("--bays", "11", "--freqs-hz", "100:2000:3", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["track"] == "ring of 11 bays" and data["n_bays"] == 11 and "n_phase" not in data
    ref = track_receptance(build_track(table1()), data["frequency_hz"])          # the ring, round-off
    assert np.allclose(data["H_abs"], np.abs(ref.H), rtol=1e-12)


def test_options(run_cli, tmp_path):
    path = tmp_path / "t.json"
    table1(n_bays=5).save(path)
    code, out, _ = run_cli("--params", str(path), "--bays", "13", "--rigid-sleepers", "--position", "sleeper",
                           "--direction", "lateral", "--freqs-hz", "50:60:2", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["n_bays"] == 13 and data["flexible_sleepers"] is False and data["direction"] == "lateral"
    # the n_bays of a parameter file does not make a ring: only --bays does
    code, out, _ = run_cli("--params", str(path), "--freqs-hz", "50:60:2", "--json")
    assert code == 0 and json.loads(out)["track"] == "infinite periodic"
    # text output without --json: a header line naming the track, a column line, one line per frequency
    code, out, _ = run_cli("--freqs-hz", "100:200:3")
    lines = out.strip().splitlines()
    assert code == 0 and len(lines) == 5 and "infinite periodic track" in lines[0]
    code, out, _ = run_cli("--bays", "22", "--freqs-hz", "100:200:3")
    assert code == 0 and "ring of 22 bays" in out.splitlines()[0]


@pytest.mark.parametrize("argv, word", [
    (["--bays", "1"], "n_bays"),
    (["--freqs-hz", "10:5:3"], "--freqs-hz"),
    (["--freqs-hz=-10:5:3"], "--freqs-hz"),
    (["--params", "/nonexistent/track.json"], "track.json"),
])
def test_bad_input_exits_2_with_one_line(run_cli, argv, word):
    code, out, err = run_cli(*argv, "--json")
    assert code == 2 and out == ""
    assert word in err and len(err.strip().splitlines()) == 1
