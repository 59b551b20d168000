"""Track receptance: exactness of the fast method, reciprocity, independent FE tracks, features; the
infinite periodic track (Bloch integral) against the ring, closed forms and its own quadrature."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.signal import find_peaks

from corrcore.errors import InputError
from corrcore.track import (
    build_track,
    pinned_pinned_frequency,
    receptance_direct,
    rigid_sleeper_variant,
    table1,
    track_receptance,
)
from corrcore.track.infinite import BlochCell, Integrand, Points, trapezoid
from corrcore.track.rail import head_coefficients, residual_pairs
from corrcore.track.receptance import _peaks

sys.path.insert(0, str(Path(__file__).parent))
from _track_fe import FETrack  # noqa: E402  (test helper, independent of corrcore.track)

F_GRID = np.geomspace(100.0, 3000.0, 300)      # 1.1 % steps; peaks refined by a parabola


def prominent_peaks(f, H, prominence_db=1.0):
    """Peak frequencies of 20 log10 |H| with at least ``prominence_db`` prominence (parabola-refined)."""
    y = 20 * np.log10(np.abs(H))
    idx, _ = find_peaks(y, prominence=prominence_db)
    refined = _peaks(f, np.abs(H), 0, np.inf)
    return np.array([refined[np.argmin(np.abs(refined - f[i]))] for i in idx])


def match_error(reference_peaks, peaks):
    """Largest relative distance from each reference peak to the nearest peak of the other curve."""
    return max(np.min(np.abs(peaks - p)) / p for p in reference_peaks)


@pytest.fixture(scope="module")
def default_model():
    return build_track(table1())


@pytest.fixture(scope="module")
def long_fe():
    """80 bays of FE track, free ends, force and response at the middle of the middle bay, rail 0."""
    p = table1()
    fe = FETrack(p, n_bays=80, elements_per_bay=10)
    x_mid = 40.5 * p.sleeper.spacing
    v = fe.head_vector(0, x_mid, "vertical")
    l = fe.head_vector(0, x_mid, "lateral")
    U = fe.solve(np.concatenate([[0.0], F_GRID]), np.stack([v, l], axis=1))
    return {"vertical": U[1:, :, 0] @ v, "lateral": U[1:, :, 1] @ l,
            "static": (U[0, :, 0] @ v, U[0, :, 1] @ l)}


@pytest.fixture(scope="module")
def cyclic_fe():
    """The same cyclic track (11 bays, ring) built independently with FE."""
    fe = FETrack(table1(), n_bays=11, elements_per_bay=12, cyclic=True)
    v = fe.head_vector(0, 0.3, "vertical")
    l = fe.head_vector(0, 0.3, "lateral")
    U = fe.solve(F_GRID, np.stack([v, l], axis=1))
    return {"vertical": U[:, :, 0] @ v, "lateral": U[:, :, 1] @ l}


@pytest.mark.parametrize("kwargs", [
    {}, {"position": "sleeper"}, {"direction": "lateral"}, {"position": 0.17, "position_in": 1.9},
    {"direction": "vertical", "direction_in": "lateral", "y_offset": 0.012, "y_offset_in": -0.02},
    {"rail": 1, "rail_in": 0}, {"rail": 1, "rail_in": 0, "direction": "lateral"},
])
def test_fast_receptance_equals_direct_solution(default_model, kwargs):
    # Bloch-wave pad coupling vs dense solve of the assembled modal system: same model, so equal
    # to round-off; tolerance 1e-9 relative
    f = np.array([30.0, 113.0, 480.0, 1035.0, 2200.0])
    fast = track_receptance(default_model, f, **kwargs).H
    slow = receptance_direct(default_model, f, **kwargs)
    assert np.allclose(fast, slow, rtol=1e-9, atol=0)


def test_reciprocity(default_model):
    # Maxwell-Betti: the track is a symmetric system, H_ab = H_ba; tolerance 1e-10 relative
    f = np.array([80.0, 600.0, 1500.0])
    a = track_receptance(default_model, f, position=0.1, direction="lateral", rail=1, y_offset=0.01,
                         position_in=2.2, direction_in="vertical", rail_in=0, y_offset_in=-0.015).H
    b = track_receptance(default_model, f, position=2.2, direction="vertical", rail=0, y_offset=-0.015,
                         position_in=0.1, direction_in="lateral", rail_in=1, y_offset_in=0.01).H
    assert np.allclose(a, b, rtol=1e-10, atol=0)


@pytest.mark.parametrize("direction", ["vertical", "lateral"])
def test_against_independent_cyclic_fe_track(default_model, cyclic_fe, direction):
    # same cyclic structure, independent FE discretisation (tests/_track_fe.py): the issue's
    # tolerances, peak frequencies within 3 %, levels within 20 % from 100 Hz up (3 kHz here)
    H = track_receptance(default_model, F_GRID, direction=direction).H
    ref = cyclic_fe[direction]
    assert match_error(prominent_peaks(F_GRID, ref), prominent_peaks(F_GRID, H)) < 0.03
    assert np.max(np.abs(np.abs(H) - np.abs(ref)) / np.abs(ref)) < 0.20


def test_vertical_against_long_fe_track(long_fe):
    # isolated load on a long (80-bay) FE track vs the cyclic track. With 22 bays (even, so the
    # pinned-pinned Bloch wave of phase pi exists on the ring) the tolerances hold:
    # peaks within 3 %, levels within 20 % over 100 Hz - 3 kHz (measured: 0.1 % and 14 %)
    ref = long_fe["vertical"]
    H = track_receptance(build_track(table1(n_bays=22)), F_GRID).H
    assert match_error(prominent_peaks(F_GRID, ref), prominent_peaks(F_GRID, H)) < 0.03
    assert np.max(np.abs(np.abs(H) - np.abs(ref)) / np.abs(ref)) < 0.20


def test_default_track_pinned_pinned_within_5_percent_of_long_track(default_model, long_fe):
    # issue "Done when": default (11-bay) midspan vertical receptance, pinned-pinned peak within 5 %
    # of the independent long track (measured 1032 vs 1070 Hz, 3.5 %: 11 bays has no Bloch wave of
    # phase exactly pi)
    f_fe = prominent_peaks(F_GRID, long_fe["vertical"])
    f_pp_fe = f_fe[np.argmin(np.abs(f_fe - 1050))]
    f_pp = track_receptance(default_model, F_GRID).peaks(900, 1200)
    assert len(f_pp) == 1
    assert abs(f_pp[0] - f_pp_fe) / f_pp_fe < 0.05


def test_lateral_against_long_fe_track(long_fe):
    # lateral/torsional waves decay slowly along the track (lateral pad damping 7 kN s/m), so the
    # cyclic track (an infinite train of loads) shows weak standing-wave images that an isolated
    # load does not: the main peaks (>= 1.5 dB prominence on the long track) agree within 3 %,
    # the levels in rms within 8 % (max 30 %) with 44 bays (measured: 0.7 %, 5.6 %, 25 %)
    ref = long_fe["lateral"]
    H = track_receptance(build_track(table1(n_bays=44)), F_GRID, direction="lateral").H
    assert match_error(prominent_peaks(F_GRID, ref, 1.5), prominent_peaks(F_GRID, H, 0.1)) < 0.03
    err = np.abs(np.abs(H) - np.abs(ref)) / np.abs(ref)
    assert np.sqrt(np.mean(err**2)) < 0.08 and err.max() < 0.30


def test_convergence_with_number_of_bays(long_fe):
    # rms level error vs the long FE track falls as the cyclic length grows (measured 9.2 %, 2.5 %,
    # 2.2 % for 11, 22, 44 bays): require a factor 3 from 11 to 44 and no increase from 22 to 44
    # beyond 0.5 % points
    ref = long_fe["vertical"]
    rms = []
    for n in (11, 22, 44):
        H = track_receptance(build_track(table1(n_bays=n)), F_GRID).H
        rms.append(np.sqrt(np.mean((np.abs(H) / np.abs(ref) - 1) ** 2)))
    assert rms[2] < rms[0] / 3
    assert rms[2] < rms[1] + 0.005


def test_convergence_with_number_of_rail_modes():
    # max level difference to a 30 kHz-truncated reference over 100 Hz - 3 kHz decreases with the
    # truncation frequency (measured 15.7 %, 7.7 %, 2.1 %, 1.5 % for 4, 6, 8, 12 kHz); the default
    # 6 kHz is within 2.5 % below 1.5 kHz (measured 1.6 %)
    f = np.geomspace(100.0, 3000.0, 200)
    ref = np.abs(track_receptance(build_track(table1(rail_max_frequency_hz=30000)), f).H)
    errs = []
    for fmax in (4000, 6000, 8000, 12000):
        H = np.abs(track_receptance(build_track(table1(rail_max_frequency_hz=fmax)), f).H)
        e = np.abs(H - ref) / ref
        errs.append(e.max())
        if fmax == 6000:
            assert e[f <= 1500].max() < 0.025
    assert all(a > b for a, b in zip(errs[:-1], errs[1:]))
    assert errs[-1] < 0.02


def test_track_resonances(default_model):
    p = table1()
    # pinned-pinned: midspan peak within 5 % of the closed form (Timoshenko span of one spacing,
    # 1068.7 Hz; measured 1032 Hz), with the above-sleeper receptance at least 2x lower there
    # (measured 4.3x: 2.35e-9 vs 5.5e-10 m/N)
    f_pp_closed = pinned_pinned_frequency(p.rail, p.sleeper.spacing)
    f = np.geomspace(800, 1400, 300)
    mid = track_receptance(default_model, f)
    f_pp = mid.peaks(900, 1200)
    assert len(f_pp) == 1 and abs(f_pp[0] / f_pp_closed - 1) < 0.05
    i = np.argmin(np.abs(f - f_pp[0]))
    above = track_receptance(default_model, f, position="sleeper")
    assert np.abs(mid.H[i]) > 2 * np.abs(above.H[i])
    # ... and the above-sleeper antiresonance of the pair within 8 % of the closed form (1120 Hz)
    mins = _peaks(f, np.abs(above.H), 900, 1250, minima=True)
    assert len(mins) >= 1 and np.min(np.abs(mins / f_pp_closed - 1)) < 0.08

    # rail-on-pad resonance, rigid sleepers: rail mass of one bay on one pad,
    # sqrt(k_p / (rho A d)) / 2 pi = 495 Hz (Grassie et al. 1982 classic estimate); within 5 %
    rigid = build_track(rigid_sleeper_variant(p))
    f2 = np.geomspace(200, 900, 300)
    f_pad = np.sqrt(p.pad.stiffness_vertical / (p.rail.density * p.rail.area * p.sleeper.spacing)) / (2 * np.pi)
    res = track_receptance(rigid, f2)
    peaks = res.peaks(300, 800)
    main = peaks[np.argmax(np.interp(peaks, f2, np.abs(res.H)))]          # the highest peak
    assert abs(main / f_pad - 1) < 0.05
    # flexible sleepers split it into peaks between 250 and 550 Hz (sleeper bending modes, measured
    # 282 and 406 Hz); rigid sleepers measured 493 Hz
    flex = track_receptance(default_model, f2).peaks(250, 550)
    assert len(flex) >= 1

    # full-track resonance: rail bay + half sleeper on pad and ballast (2-DOF, exact for the
    # in-phase Bloch wave of the rigid-sleeper track): 112.5 Hz; the undamped track has it to 1 %
    mr, ms = p.rail.density * p.rail.area * p.sleeper.spacing, p.sleeper.mass / 2
    kp, kb = rigid.pad_coefficients()[0][0], p.ballast.stiffness_per_rail_seat
    w2 = np.linalg.eigvals(np.array([[kp / mr, -kp / mr], [-kp / ms, (kp + kb) / ms]]))
    f_track = np.sqrt(np.min(w2.real)) / (2 * np.pi)
    fr, zeta, _ = rigid.undamped_modes()
    j = np.argmin(np.abs(fr - f_track))
    assert abs(fr[j] / f_track - 1) < 0.01
    # the Table 1 ballast damping makes it nearly critically damped (zeta ~ 0.7): no peak, a shoulder
    assert zeta[j] > 0.5
    assert len(track_receptance(rigid, np.geomspace(50, 250, 200)).peaks(60, 200)) == 0
    # with a tenth of the ballast damping the peak appears within 5 % of the 2-DOF value
    light = build_track(rigid_sleeper_variant(p).replace(
        ballast=dataclasses.replace(p.ballast, damping_per_rail_seat=20e3)))
    pk = track_receptance(light, np.geomspace(50, 250, 200)).peaks(60, 200)
    assert np.min(np.abs(pk / f_track - 1)) < 0.05


def test_receptance_static_limit(default_model):
    # at 0 Hz the receptance is the static flexibility K^-1 (+ residual): compare with the static
    # solution of the assembled model; tolerance 1e-9
    H0 = track_receptance(default_model, [0.0]).H[0]
    _, u = default_model.static_deflection(0, 0.3, (0.0, 1.0))
    assert H0.imag == pytest.approx(0.0, abs=1e-20)
    assert H0.real == pytest.approx(u[1], rel=1e-9)


def test_static_deflection_against_long_fe_track(default_model, long_fe):
    # static point flexibility at midspan, isolated load on the long FE track vs the cyclic model
    # (the static basin decays within ~2 m, so the images 6.6 m away do not matter): within 0.5 %
    # (measured: 6.903e-9 vs 6.902e-9 m/N vertical, 5.403e-8 vs 5.398e-8 m/N lateral)
    fe_v, fe_l = (h.real for h in long_fe["static"])
    H = [track_receptance(default_model, [0.0], direction=d).H[0].real for d in ("vertical", "lateral")]
    assert H[0] == pytest.approx(fe_v, rel=0.005)
    assert H[1] == pytest.approx(fe_l, rel=0.005)


# ---- the infinite periodic track (corrcore.track.infinite) ------------------------------------------

def _points(model, position=0.3, direction="vertical", rail=0, y_offset=0.0, position_in=None,
            direction_in=None, rail_in=None, y_offset_in=None):
    sec = model.rail.section
    direction_in = direction if direction_in is None else direction_in
    y_in = y_offset if y_offset_in is None else y_offset_in
    return Points(position, position if position_in is None else position_in,
                  np.array(head_coefficients(sec, direction, y_offset)),
                  np.array(head_coefficients(sec, direction_in, y_in)),
                  rail, rail if rail_in is None else rail_in)


def _ring_cell(model):
    """Bloch cell with the ring's residual (sum over the ring's left-out modes) and pads."""
    cell = BlochCell(model.params, model.sleeper)
    cell.residual = model.residual_motion
    cell.kp, cell.cp = model.pad_coefficients()
    return cell


@pytest.fixture(scope="module")
def infinite_vertical(default_model):
    return track_receptance(default_model, F_GRID, track="infinite")


@pytest.mark.parametrize("n_bays", [11, 12])
@pytest.mark.parametrize("kwargs", [
    {}, {"position": 0.0}, {"position": 0.17, "position_in": 1.9, "direction": "lateral"},
    {"position": 0.1, "direction": "lateral", "rail": 1, "y_offset": 0.01, "position_in": 2.2,
     "direction_in": "vertical", "rail_in": 0, "y_offset_in": -0.015},
])
def test_ring_is_the_trapezoidal_rule_of_the_bloch_integral(n_bays, kwargs):
    # the N-bay ring samples the Bloch phase at 2 pi j / N (corrcore.track.infinite docstring): with
    # the ring's residual in the cell, the N-point trapezoidal rule of eq. (4) with the regular form
    # (6) is the ring's own Bloch-wave solution, to round-off: tolerance 1e-9 (measured 2e-12)
    model = build_track(table1(n_bays=n_bays))
    f = np.array([30.0, 113.0, 480.0, 1035.0, 2200.0])
    ring = track_receptance(model, f, residual=False, **kwargs).H
    H = trapezoid(Integrand(_ring_cell(model), 2 * np.pi * f, _points(model, **({"position": 0.3} | kwargs))), n_bays)
    assert np.allclose(H, ring, rtol=1e-9, atol=0)


def test_infinite_residual_against_quadrature_and_long_ring(default_model):
    # eq. (5): above both cut-offs the left-out branches' static weights add up to the static
    # compliance (1e-12 relative); closed-form tail + Gauss-Legendre band against scipy's adaptive
    # quadrature of the same integrals (geometric panels to 1e5 rad/m): 1e-6 of R(0); and at dx = 0
    # against the ring's residual sum over the left-out modes of a 300 m ring up to 20000 rad/m (a
    # Riemann sum of (5)): 0.5 % (measured 0.10 %, 0.03 %, 0.25 % vertical, lateral, torsion)
    cell = BlochCell(default_model.params, default_model.sleeper)
    dx = np.array([0.0, 0.3, 1.9])
    R = cell.residual(dx)
    for i, (m, cut) in enumerate(zip(cell.motions, cell.cut)):
        k_lo, k_hi = min(cut), max(cut)

        def weights(k, branches, m=m):
            return sum(wt[0] / w2[0] for w2, wt in (m.dispersion(k, b) for b in branches))

        def static(k, m=m):
            return 1 / (m.par[2] * k**2) + (0.0 if m.torsion else 1 / (m.par[1] * k**4))
        for k in (1.01 * k_hi, 3 * k_hi, 40 * k_hi):
            assert weights(k, range(len(cut))) == pytest.approx(static(k), rel=1e-12)
        band = [b for b, kc in enumerate(cut) if kc == k_lo]             # left out on (k_lo, k_hi)
        edges = k_hi * 2.0 ** np.arange(0, 18)
        for j, x in enumerate(dx):
            kw = (({"weight": "cos", "wvar": x} if x else {})
                  | {"epsabs": 1e-9 * abs(R[i, 0]), "epsrel": 1e-9, "limit": 200})
            val = quad(weights, k_lo, k_hi, args=(band,), **kw)[0] if k_hi > k_lo else 0.0
            if x == 0:
                val += quad(static, k_hi, np.inf, **kw)[0]
            else:
                val += sum(quad(static, a, b, **kw)[0] for a, b in zip(edges[:-1], edges[1:]))
            assert R[i, j] == pytest.approx(val / np.pi, abs=1e-6 * abs(R[i, 0]))
        L = 300.0
        _, w = residual_pairs(default_model.params.rail, L, 6000.0, i, n_max=int(20000 * L / (2 * np.pi)))
        assert R[i, 0] == pytest.approx(np.sum(w), rel=0.005)


def test_pinned_pinned_peak_of_the_infinite_track():
    # rigid sleepers (Sleeper.flexible = False, mass on ballast), Table 1 rail. Closed form: the first
    # mode w = sin(pi x / d) of a simply supported Timoshenko span d is the lower root of
    # (kGA k^2 - rho A w^2)(EI k^2 + kGA - rho I w^2) = (kGA k)^2 at k = pi / d  (rail module docstring)
    p = rigid_sleeper_variant(table1())
    s, d = p.rail, p.sleeper.spacing
    k = np.pi / d
    kGA, EI = s.shear_coefficient_vertical * s.shear_modulus * s.area, s.youngs_modulus * s.second_moment_vertical
    rA, rI = s.density * s.area, s.density * s.second_moment_vertical
    b, c = rA * (EI * k**2 + kGA) + rI * kGA * k**2, kGA * EI * k**4
    f_pp = np.sqrt(2 * c / (b + np.sqrt(b * b - 4 * rA * rI * c))) / (2 * np.pi)
    assert f_pp == pytest.approx(1068.7, abs=0.1)
    # the midspan peak of the infinite track within 1 % (measured 1069.1 Hz, 0.04 %), one peak only
    f = np.linspace(1000.0, 1150.0, 301)                                       # 0.5 Hz steps
    res = track_receptance(build_track(p), f, track="infinite")
    peaks = res.peaks(1000.0, 1150.0)
    assert len(peaks) == 1 and abs(peaks[0] / f_pp - 1) < 0.01
    assert res.description["converged"]


@pytest.mark.parametrize("rigid", [True, False])
def test_ring_converges_to_the_infinite_track(rigid):
    # the ring is the N-point trapezoidal rule of (4), so its error falls as N grows. Pinned-pinned
    # peak (the highest midspan peak in 1000-1150 Hz) against the infinite track for 11, 22, 44, 88
    # bays; measured (rigid sleepers) 1024.9, 1070.4, 1069.7, 1068.95 Hz against 1069.1 Hz: each
    # ring nearer than the one before, 44 bays within 0.1 %
    p = rigid_sleeper_variant(table1()) if rigid else table1()
    f = np.linspace(1000.0, 1150.0, 301)

    def pp(res):
        pk = res.peaks(1000.0, 1150.0)
        return pk[np.argmax(np.interp(pk, f, np.abs(res.H)))]
    f_inf = pp(track_receptance(build_track(p), f, track="infinite"))
    err = [abs(pp(track_receptance(build_track(p.replace(n_bays=n)), f)) - f_inf) for n in (11, 22, 44, 88)]
    assert all(a > b for a, b in zip(err[:-1], err[1:]))
    assert err[2] < 0.001 * f_inf


def test_ring_levels_converge_to_the_infinite_track(infinite_vertical):
    # rms level difference to the infinite track over 100 Hz - 3 kHz, vertical midspan: measured
    # 9.3 %, 1.6 %, 0.08 % for 11, 22, 44 bays; 60 bays within 0.5 % everywhere (measured max
    # 0.26 %: the ring's images decay with the waves, exp(-N Im mu))
    ref = infinite_vertical.H
    rms = []
    for n in (11, 22, 44):
        H = track_receptance(build_track(table1(n_bays=n)), F_GRID).H
        rms.append(np.sqrt(np.mean((np.abs(H) / np.abs(ref) - 1) ** 2)))
    assert rms[0] > rms[1] > rms[2] and rms[2] < 0.002
    H60 = track_receptance(build_track(table1(n_bays=60)), F_GRID).H
    assert np.max(np.abs(H60 / ref - 1)) < 0.005


def test_phase_quadrature_is_converged(default_model):
    f = F_GRID[::15]
    a = track_receptance(default_model, f, track="infinite")
    # the fixed composite Gauss-Legendre rule: doubling 256 -> 512 phases changes |H| by < 0.5 %
    # (measured 1e-8: the integrand is analytic on each panel); the adaptive default agrees with
    # it within 0.5 % (measured 4e-7) and with a 1000x tighter tolerance within 1e-5
    g1 = track_receptance(default_model, f, track="infinite", n_phase=256).H
    g2 = track_receptance(default_model, f, track="infinite", n_phase=512).H
    assert np.max(np.abs(np.abs(g1) / np.abs(g2) - 1)) < 0.005
    assert np.max(np.abs(a.H / g2 - 1)) < 0.005
    tight = track_receptance(default_model, f, track="infinite", rtol=1e-7).H
    assert np.max(np.abs(a.H / tight - 1)) < 1e-5
    assert a.description["track"] == "infinite periodic" and a.n_phase.size == f.size
    assert a.description["n_phase_min"] == a.n_phase.min() >= 2 * 7


def test_infinite_static_limit(default_model, long_fe):
    # the regular form (6) holds down to 0 Hz: H(0) real; the static solution K q = F of a 44-bay
    # ring within 0.02 % (measured 0.008 %, the ring's residual sum stops at 20000 harmonics) and the
    # ring's direct solution at 0.05 Hz likewise; the long FE track within 0.5 % (measured 0.01 %
    # vertical, 0.1 % lateral)
    H = track_receptance(default_model, [0.0, 0.05], track="infinite").H
    assert H[0].imag == pytest.approx(0.0, abs=1e-20)
    ring = build_track(table1(n_bays=44))
    assert H[0].real == pytest.approx(ring.static_deflection(0, 0.3, (0.0, 1.0))[1][1], rel=2e-4)
    assert abs(H[1] / track_receptance(ring, [0.05]).H[0] - 1) < 2e-4
    fe_v, fe_l = (h.real for h in long_fe["static"])
    assert H[0].real == pytest.approx(fe_v, rel=0.005)
    lat = track_receptance(default_model, [0.0], direction="lateral", track="infinite").H[0].real
    assert lat == pytest.approx(fe_l, rel=0.005)


def test_infinite_reciprocity_symmetry_periodicity(default_model):
    # Maxwell-Betti, H_ab = H_ba; mirror symmetry about the midspan plane x = d/2; the same point
    # receptance one and three bays further on. The phase-symmetrised integrands are equal point by
    # point, so the adaptive rule samples the same phases: tolerance 1e-9 relative
    f = np.array([80.0, 600.0, 1069.0, 1500.0])

    def H(**kw):
        return track_receptance(default_model, f, track="infinite", **kw).H
    a = H(position=0.1, direction="lateral", rail=1, y_offset=0.01, position_in=2.2, direction_in="vertical",
          rail_in=0, y_offset_in=-0.015)
    b = H(position=2.2, direction="vertical", rail=0, y_offset=-0.015, position_in=0.1, direction_in="lateral",
          rail_in=1, y_offset_in=0.01)
    assert np.allclose(a, b, rtol=1e-9, atol=0)
    assert np.allclose(H(position=0.3 - 0.12), H(position=0.3 + 0.12), rtol=1e-9, atol=0)
    assert np.allclose(H(position=0.3 - 0.12, position_in=0.3 + 0.05), H(position=0.3 + 0.12, position_in=0.3 - 0.05),
                       rtol=1e-9, atol=0)
    assert np.allclose(H(position=0.17), H(position=0.17 + 3 * 0.6), rtol=1e-9, atol=0)


def test_infinite_against_long_fe_track(infinite_vertical, long_fe):
    # independent FE track of 80 bays with free ends: vertical peaks within 3 %, levels within 20 %
    # (measured rms 1.7 %, max 13 %); lateral peaks (>= 1.5 dB on the FE track) within 3 %, rms
    # levels within 8 % (measured 5.5 %; the finite FE track has end reflections)
    ref = long_fe["vertical"]
    H = infinite_vertical.H
    assert match_error(prominent_peaks(F_GRID, ref), prominent_peaks(F_GRID, H)) < 0.03
    assert np.max(np.abs(np.abs(H) - np.abs(ref)) / np.abs(ref)) < 0.20
    lat = track_receptance(build_track(table1()), F_GRID, direction="lateral", track="infinite").H
    assert match_error(prominent_peaks(F_GRID, long_fe["lateral"], 1.5), prominent_peaks(F_GRID, lat, 0.1)) < 0.03
    assert np.sqrt(np.mean((np.abs(lat) / np.abs(long_fe["lateral"]) - 1) ** 2)) < 0.08


def test_track_option_errors(default_model):
    with pytest.raises(InputError, match="track"):
        track_receptance(default_model, [100.0], track="long")
    with pytest.raises(InputError, match="rtol"):
        track_receptance(default_model, [100.0], rtol=1e-3)                 # ring: no quadrature
    with pytest.raises(InputError, match="n_phase"):
        track_receptance(default_model, [100.0], track="infinite", n_phase=2.5)
    with pytest.raises(InputError, match="rtol"):
        track_receptance(default_model, [100.0], track="infinite", rtol=0.5)
