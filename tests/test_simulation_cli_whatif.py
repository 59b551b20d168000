"""``corrcore simulate`` / ``corrcore evolve`` with ``--params FILE`` (track) and ``--geometry FILE``.

References: a file holding the defaults (Table 1, the paper wheelset) gives the default run bit for
bit (the same inputs, so the same arithmetic); a railpad of 1000 MN/m instead of 350 changes the
contact forces (a what-if must reach the model: more than 0.1 % of the force amplitude); a bad file is
refused in one line with exit code 2 (the CLI's contract, corrcore/cli/__init__.py).
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from corrcore.cli import main

CASE = ["--speed-kmh", "142", "--wavelength-m", "0.1", "--amplitude-m", "1e-5", "--bays", "8", "--lead-in", "1",
        "--json"]


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, (json.loads(out) if code == 0 else None), err


@pytest.fixture(scope="module")
def default(paper_model):
    import contextlib
    import io
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["simulate", *CASE]) == 0
    return json.loads(buf.getvalue())


def test_defaults_in_files_give_the_default_run(capsys, tmp_path, default):
    from corrcore.track import TrackParameters
    from corrcore.wheelset.presets import preset_geometry
    TrackParameters().save(tmp_path / "track.json")
    preset_geometry("paper").save(tmp_path / "paper.json")
    code, out, err = run(capsys, "simulate", *CASE, "--params", str(tmp_path / "track.json"),
                         "--geometry", str(tmp_path / "paper.json"))
    assert code == 0, err
    assert out["force_vertical_N"] == default["force_vertical_N"]
    assert out["wear_depth_m"] == default["wear_depth_m"]


def test_a_stiffer_railpad_changes_the_run(capsys, tmp_path, default):
    from corrcore.track import TrackParameters
    p = TrackParameters()
    p = p.replace(pad=dataclasses.replace(p.pad, stiffness_vertical=1000e6))
    p.save(tmp_path / "stiff.json")
    code, out, err = run(capsys, "simulate", *CASE, "--params", str(tmp_path / "stiff.json"))
    assert code == 0, err
    a, b = np.asarray(out["force_vertical_N"]), np.asarray(default["force_vertical_N"])
    assert np.abs(a - b).max() > 1e-3 * np.ptp(b)


def test_evolve_takes_the_files_too(capsys, tmp_path):
    from corrcore.track import TrackParameters
    TrackParameters().save(tmp_path / "track.json")
    code, out, err = run(capsys, "evolve", *CASE, "--simulations", "1", "--factor", "10",
                         "--params", str(tmp_path / "track.json"))
    assert code == 0, err
    assert "growth" in out


@pytest.mark.parametrize("option", ["--params", "--geometry"])
def test_a_bad_file_is_one_line_and_exit_2(capsys, tmp_path, option):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    code, _, err = run(capsys, "simulate", *CASE, option, str(bad))
    assert code == 2 and len(err.strip().splitlines()) == 1 and "JSON" in err and "Traceback" not in err
