"""``corrcore contact``: JSON answer and one-line errors (exit 2), driven as a user would."""

import json

import pytest

from corrcore.cli import main
from corrcore.contact import fastsim, hertz_contact

KEYS = {"a_m", "b_m", "approach_m", "p0_Pa", "Fx_N", "Fy_N", "Mz_Nm"}


def run_cli(capsys, *argv):
    code = main(["contact", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_json_answer_matches_the_library(capsys):
    code, out, err = run_cli(capsys, "--normal-force", "100e3", "--creepages", "1e-3,-5e-4,0.1", "--json")
    assert code == 0 and err == ""
    result = json.loads(out)
    assert set(result) == KEYS
    c = hertz_contact(1e5)
    r = fastsim(c, 1e-3, -5e-4, 0.1)
    # Same computation: equal to rounding (1e-12).
    assert result["a_m"] == pytest.approx(c.a, rel=1e-12)
    assert result["p0_Pa"] == pytest.approx(c.p0, rel=1e-12)
    assert result["Fx_N"] == pytest.approx(r.fx, rel=1e-12)
    assert result["Fy_N"] == pytest.approx(r.fy, rel=1e-12)
    assert result["Fx_N"] < 0 < result["Fy_N"]     # forces on the wheel oppose the creepage


def test_options_change_the_answer(capsys):
    # Circular contact (R_w = 0.5, R_wt = R_rail = 1 m): a = b = (3 N R / 4 E*)^(1/3), R = 0.5 m
    # (Johnson 1985 eq. 4.22); tolerance 1e-12. Default creepages are zero -> zero forces.
    code, out, _ = run_cli(capsys, "--normal-force", "1e5", "--wheel-transverse-radius", "1",
                           "--rail-crown-radius", "1", "--poisson-ratio", "0.3", "--friction", "0.2",
                           "--grid", "20,10", "--json")
    assert code == 0
    r = json.loads(out)
    e_star = 2.1e11 / (2 * (1 - 0.09))
    assert r["a_m"] == pytest.approx((3 * 1e5 * 0.5 / (4 * e_star)) ** (1 / 3), rel=1e-12)
    assert r["b_m"] == pytest.approx(r["a_m"], rel=1e-12)
    assert (r["Fx_N"], r["Fy_N"], r["Mz_Nm"]) == (0.0, 0.0, 0.0)
    code, out, _ = run_cli(capsys, "--normal-force", "1e5", "--creepages", "0.5,0,0", "--friction", "0.2", "--json")
    assert -json.loads(out)["Fx_N"] == pytest.approx(0.2 * 1e5, rel=5e-3)   # saturation mu N (0.2 % grid)


def test_text_output_matches_the_json_answer(capsys):
    """What a user reads without --json carries the same numbers as the JSON answer (exactly)."""
    code, out, _ = run_cli(capsys, "--normal-force", "5e4")
    _, js, _ = run_cli(capsys, "--normal-force", "5e4", "--json")
    assert code == 0 and json.loads(out) == json.loads(js) and json.loads(js)["a_m"] > 0


@pytest.mark.parametrize("argv, words", [
    (["--normal-force", "-1"], ["--normal-force", "-1", "[0, 1e+07]"]),
    (["--normal-force", "nan"], ["--normal-force", "nan"]),
    (["--normal-force", "1e5", "--rail-crown-radius", "0"], ["--rail-crown-radius", "0", "[0.001, 1e+06]"]),
    (["--normal-force", "1e5", "--wheel-transverse-radius", "-0.2"], ["--wheel-transverse-radius", "-0.2"]),
    (["--normal-force", "1e5", "--wheel-rolling-radius", "inf"], ["--wheel-rolling-radius", "inf"]),
    (["--normal-force", "1e5", "--poisson-ratio", "0.7"], ["--poisson-ratio", "0.7", "[0, 0.5]"]),
    (["--normal-force", "1e5", "--friction", "-0.1"], ["--friction", "-0.1", "[0, 2]"]),
    (["--normal-force", "1e5", "--creepages", "1e-3,0"], ["--creepages", "'1e-3,0'", "3"]),
    (["--normal-force", "1e5", "--creepages", "a,b,c"], ["--creepages", "'a,b,c'"]),
    (["--normal-force", "1e5", "--grid", "10"], ["--grid", "'10'"]),
    (["--normal-force", "1e5", "--grid", "0,10"], ["--grid NX", "0", "[1, 2000]"]),
    (["--normal-force", "1e5", "--grid", "2.5,10"], ["--grid", "integers"]),
])
def test_bad_input_is_one_line_exit_2(capsys, argv, words):
    code, out, err = run_cli(capsys, *argv, "--json")
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    for w in words:
        assert w in err


def test_unparsable_number_is_argparse_error(capsys):
    # argparse's usage error: exit code 2 and one line naming the option, returned by main()
    assert main(["contact", "--normal-force", "abc"]) == 2
    err = capsys.readouterr().err
    assert "--normal-force" in err and len(err.strip().splitlines()) == 1
