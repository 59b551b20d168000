"""Track parameters: Table 1 preset, JSON round trip, errors a user can act on."""

from __future__ import annotations

import dataclasses
import json

import pytest

from corrcore.errors import InputError
from corrcore.track import Ballast, RailPad, Sleeper, TrackParameters, table1


def test_table1_values():
    # source: paper Table 1 (paper Table 1); exact equality, the preset stores them verbatim
    p = table1()
    r = p.rail
    assert (r.density, r.youngs_modulus, r.shear_modulus, r.area) == (7850, 2.1e11, 0.81e11, 7.69e-3)
    assert (r.second_moment_vertical, r.shear_coefficient_vertical) == (30.55e-6, 0.4)
    assert (p.pad.stiffness_vertical, p.pad.damping_vertical) == (3.5e8, 50e3)
    assert (p.sleeper.mass, p.sleeper.spacing) == (324, 0.6)
    assert (p.ballast.stiffness_per_rail_seat, p.ballast.damping_per_rail_seat) == (100e6, 200e3)
    assert p.friction_coefficient == 0.3
    assert p.n_bays == 11 and p.cyclic_length == pytest.approx(6.6, abs=1e-12)   # 11 x 0.6 m = 60 x 0.11 m


def test_documented_completions_are_consistent():
    # the equivalent concrete rectangle weighs the Table 1 mass: 0.25 x 0.20 x 2.6 m at 2490 kg/m^3,
    # and its EI = E b h^3 / 12; tolerance 1 % (density rounded)
    s = Sleeper()
    assert 2490 * 0.25 * 0.20 * s.length == pytest.approx(s.mass, rel=0.01)
    assert s.bending_stiffness == pytest.approx(38e9 * 0.25 * 0.2**3 / 12, rel=1e-12)
    # rotational pad stiffness = k_z b^2 / 12 for the 150 mm foot (exact by construction)
    assert RailPad().stiffness_rotational == pytest.approx(3.5e8 * 0.15**2 / 12, rel=1e-12)


def test_json_round_trip(tmp_path):
    p = table1(n_bays=13).replace(pad=dataclasses.replace(RailPad(), stiffness_lateral=4e7))
    path = tmp_path / "track.json"
    p.save(path)
    assert TrackParameters.load(path) == p                     # exact: JSON keeps float64 repr
    # a partial file keeps the Table 1 defaults for the rest
    path.write_text(json.dumps({"n_bays": 5, "sleeper": {"flexible": False}}))
    q = TrackParameters.load(path)
    assert q.n_bays == 5 and q.sleeper.flexible is False and q.rail == table1().rail


@pytest.mark.parametrize("build, name", [
    (lambda: RailPad(stiffness_vertical=-1.0), "RailPad.stiffness_vertical"),
    (lambda: Ballast(stiffness_per_rail_seat=-5e6), "Ballast.stiffness_per_rail_seat"),
    (lambda: Sleeper(spacing=0.0), "Sleeper.spacing"),
    (lambda: Sleeper(spacing=-0.6), "Sleeper.spacing"),
    (lambda: TrackParameters(n_bays=1), "TrackParameters.n_bays"),
    (lambda: TrackParameters(n_bays=2.5), "TrackParameters.n_bays"),
    (lambda: TrackParameters.from_dict({"rail": {"densty": 7850}}), "densty"),
    (lambda: TrackParameters.from_dict({"bays": 3}), "bays"),
])
def test_bad_parameters_raise_clear_errors(build, name):
    with pytest.raises(InputError) as exc:
        build()
    assert name in str(exc.value)


def test_error_message_states_range():
    with pytest.raises(InputError, match=r"n_bays = 1 is outside the valid range \[2, 1000\]"):
        TrackParameters(n_bays=1)
