"""What the app shows, computed from the solver core: no Panel, Bokeh or viser import here.

Every function takes plain values in the units of the user interface (km/h, cm, Hz, MN/m ...),
converts them to SI at this edge and calls :mod:`corrcore`. Results are small dicts of numpy arrays
ready for a plot; the expensive ones are memoised by their parameters (models, track models,
Campbell diagrams) so that a slider only recomputes what depends on it.

Conventions: V = Omega r0 (r0 the rolling radius of the geometry), excitation frequency of a
roughness of wavelength lambda at speed V: f = V / lambda (paper section 4).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from fractions import Fraction

import numpy as np

from corrcore.errors import InputError
from corrcore.simulation.roughness import MIN_BAYS as CORE_MIN_BAYS
from corrcore.track import table1 as _table1

KMH = 1 / 3.6                      # m/s per km/h
SPEED_RANGE_KMH = (0.0, 300.0)
CAMPBELL_SPEEDS = 151              # points of the live Campbell diagram over SPEED_RANGE_KMH
CAMPBELL_F_MAX_HZ = 450.0          # branches kept: zero-speed frequency below this (paper Fig. 5)
RECEPTANCE_FREQS_HZ = np.linspace(5.0, 500.0, 1200)
TRACK_FREQS_HZ = np.geomspace(20.0, 3000.0, 400)
TABLE1 = _table1()
MAX_BAYS = 30                      # largest cyclic track the app builds (0.6 m bays: 18 m)
MIN_BAYS = CORE_MIN_BAYS           # shortest one (corrcore.simulation.roughness.MIN_BAYS: ring-length convergence)
MODEL_KINDS = {"rotating flexible": "rotating", "flexible non-rotating": "nonrotating",
               "rigid": "rigid"}
PRESETS = ("paper", "thin-disc", "slender-shaft", "ring")


# --- wheelset -----------------------------------------------------------------------------------

@functools.lru_cache(maxsize=8)
def _model_from_key(key: str):
    from corrcore_app.builds import model_for
    return model_for(geometry_of_key(key))


def geometry_of_key(key: str):
    """The SolidGeometry of a geometry key (a preset name or uploaded JSON); InputError if invalid."""
    from corrcore.wheelset import geometry_from_dict, preset_geometry
    return preset_geometry(key) if key in PRESETS else geometry_from_dict(json.loads(key))


def geometry_key(preset: str, uploaded: dict | None = None) -> str:
    """Hashable key of a geometry: a preset name, or the uploaded JSON text (sorted keys)."""
    if preset == "uploaded":
        if uploaded is None:
            raise InputError("geometry = 'uploaded': upload a JSON geometry file first")
        return json.dumps(uploaded, sort_keys=True)
    if preset not in PRESETS:
        raise InputError(f"geometry = {preset!r} is unknown; choose one of {', '.join(PRESETS)} or upload one")
    return preset


def parse_geometry(text: str | bytes | None) -> dict:
    """Parse and validate an uploaded geometry file (format in :mod:`corrcore.wheelset.geometry`).

    InputError for an empty or oversized file, non-UTF-8 bytes, nested or malformed JSON, strings or
    booleans where numbers belong (:func:`corrcore.wheelset.geometry.geometry_from_text`)."""
    from corrcore.errors import parse_json_text
    from corrcore.wheelset.geometry import geometry_from_text
    what = "the uploaded geometry"
    geometry_from_text(text, what)
    return parse_json_text(text, what)


def wheelset_model(key: str):
    """The rotating model of a geometry key: in memory, else from the model cache, else built as a
    task on the app's Dask client with memory and time limits (:mod:`corrcore_app.builds`; seconds when new).

    InputError for the user's geometry and the app's limits; anything else is a bug and propagates."""
    return _model_from_key(key)


def rolling_radius(model) -> float:
    return float(model.geometry.contact_points()[0][0])


def spin_rad_s(model, speed_kmh: float) -> float:
    """Omega = V / r0 (rad/s) for a travelling speed in km/h."""
    return speed_kmh * KMH / rolling_radius(model)


def _kind(model_kind: str) -> str:
    if model_kind not in MODEL_KINDS:
        raise InputError(f"wheelset model = {model_kind!r}; choose one of {', '.join(MODEL_KINDS)}")
    return MODEL_KINDS[model_kind]


@functools.lru_cache(maxsize=16)
def speed_top_kmh(key: str) -> float:
    """Top of the speed range for a geometry (km/h): SPEED_RANGE_KMH's 300 km/h, or, where the thin-disc
    estimate of the lowest critical speed (a backward n >= 2 wave standing still in the fixed frame,
    Omega_c = omega_0 / n at rest) is below 500 km/h, twice that estimate (the centrifugal stiffening
    raises the real one: thin disc 302 km/h estimated, 471 km/h on its Campbell diagram), rounded up to
    50 km/h and at most the model's rim speed limit (docs/limits.md)."""
    from corrcore.cli._wheelset_args import max_speed_kmh
    model = wheelset_model(key)
    r0 = rolling_radius(model)
    rates = [2 * math.pi * row["frequency_hz"] / row["harmonic"] for row in model.modes_table()
             if not row["rigid"] and row["harmonic"] >= 2]
    critical = min(rates, default=math.inf) * r0 / KMH
    if critical >= 500.0:
        return SPEED_RANGE_KMH[1]
    return float(min(max_speed_kmh(model.geometry), 50.0 * math.ceil(2 * critical / 50.0)))


@functools.lru_cache(maxsize=32)
def campbell_diagram(key: str, model_kind: str = "rotating flexible", stress_stiffening: bool = True,
                     n_speeds: int = CAMPBELL_SPEEDS, speed_max_kmh: float | None = None):
    """CampbellResult over 0 .. speed_max_kmh (default speed_top_kmh(key)) for a geometry key (memoised)."""
    from corrcore.wheelset import campbell
    model = wheelset_model(key)
    top = speed_top_kmh(key) if speed_max_kmh is None else speed_max_kmh
    speeds = np.linspace(0.0, top, int(n_speeds)) * KMH / rolling_radius(model)
    return campbell(model, speeds, f_max_hz=CAMPBELL_F_MAX_HZ, stress_stiffening=stress_stiffening,
                    model_kind=_kind(model_kind))


def branch_labels(result) -> list[str]:
    """Unique display labels of the branches (a repeated label gets a number)."""
    seen: dict[str, int] = {}
    out = []
    for b in result.branches:
        seen[b.label] = seen.get(b.label, 0) + 1
        out.append(b.label if seen[b.label] == 1 else f"{b.label} #{seen[b.label]}")
    return out


def mode_names(result) -> list[str]:
    """A name per branch for the mode choice, with its harmonic: "n=2: first wheel mode ... (backward)"
    (unique: branch_labels)."""
    return [f"n={b.harmonic}: {label}" for label, b in zip(branch_labels(result), result.branches)]


def mode_choices(result) -> list[str]:
    """The mode names of the flexible branches (every branch if none is), ordered by harmonic n, then
    frequency at rest, then backward before forward."""
    names = mode_names(result)
    order = {"backward": 0, "single": 1, "forward": 2}
    keep = [i for i, b in enumerate(result.branches) if not b.rigid] or list(range(len(names)))
    keep.sort(key=lambda i: (result.branches[i].harmonic, round(float(result.branches[i].frequency_hz[0]), 6),
                             order.get(result.branches[i].direction, 1)))
    return [names[i] for i in keep]


def default_mode(result, choices: list[str]) -> str:
    """The mode shown first: the backward branch of the diagram's first crossing (the paper's B-F for the
    paper wheelset), else the first choice of the lowest harmonic above 1 (the first split pair)."""
    names = mode_names(result)
    by_label = dict(zip(branch_labels(result), names))
    for crossing in result.crossings:
        for label in crossing.branches:
            if by_label.get(label) in choices and "(backward)" in label:
                return by_label[label]
    split = [c for c, i in ((c, names.index(c)) for c in choices) if result.branches[i].harmonic >= 2]
    return (split or choices)[0]


def split_readout(result, index: int, speed_kmh: float, r0: float) -> dict | None:
    """The forward - backward split of the pair of Campbell branch ``index`` at ``speed_kmh`` (Hz,
    interpolated on the diagram's speeds) against the thin-disc value 2 n Omega / (2 pi) (an out-of-plane
    field of a thin disc splits exactly +- n Omega in the fixed frame; docs/theory.md); None for a single
    (n = 0) mode or one without its partner. ``r0``: rolling radius (m), V = Omega r0."""
    b = result.branches[index]
    labels = branch_labels(result)
    mine = labels[index]
    if b.direction not in ("forward", "backward"):
        return None
    other = mine.replace("(backward)", "(forward)") if b.direction == "backward" else \
        mine.replace("(forward)", "(backward)")
    if other not in labels:
        return None
    pair = {b.direction: b, result.branches[labels.index(other)].direction: result.branches[labels.index(other)]}
    if set(pair) != {"forward", "backward"}:
        return None
    v = np.asarray(result.speed_kmh, float)
    f_f = float(np.interp(speed_kmh, v, pair["forward"].frequency_hz))
    f_b = float(np.interp(speed_kmh, v, pair["backward"].frequency_hz))
    omega = speed_kmh * KMH / r0
    thin = 2 * b.harmonic * omega / (2 * np.pi)
    return {"harmonic": b.harmonic, "forward_hz": f_f, "backward_hz": f_b, "split_hz": f_f - f_b,
            "thin_disc_hz": thin, "ratio": (f_f - f_b) / thin if thin > 0 else float("nan")}


def split_text(result, index: int | None, speed_kmh: float, r0: float) -> str:
    """One Markdown line on the selected pair's split (split_readout), '' without a mode."""
    if result is None or index is None:
        return ""
    r = split_readout(result, index, speed_kmh, r0)
    if r is None:
        return "A single mode (n = 0, or without a travelling partner): it does not split."
    return (f"**Split of the n = {r['harmonic']} pair** at {speed_kmh:.0f} km/h: forward - backward = "
            f"{r['split_hz']:.2f} Hz ({r['forward_hz']:.1f} - {r['backward_hz']:.1f} Hz); thin disc 2 n Omega / 2 pi "
            f"= {r['thin_disc_hz']:.2f} Hz (measured / thin disc = {r['ratio']:.2f}).")


def campbell_lines(result) -> dict:
    """Columns for one Bokeh multi_line: xs (km/h), ys (Hz), label, direction, harmonic."""
    labels = branch_labels(result)
    v = result.speed_kmh
    return {"xs": [v for _ in result.branches], "ys": [b.frequency_hz for b in result.branches],
            "label": labels, "direction": [b.direction for b in result.branches],
            "harmonic": [b.harmonic for b in result.branches],
            "f0_hz": [float(b.frequency_hz[0]) for b in result.branches]}


def crossing_points(result) -> dict:
    """Crossings of the diagram, the repeats of a double mode's two families merged (0.5 km/h, 0.5 Hz)."""
    kept = []
    for c in result.crossings:
        if any(abs(c.speed_kmh - k.speed_kmh) < 0.5 and abs(c.frequency_hz - k.frequency_hz) < 0.5 for k in kept):
            continue
        kept.append(c)
    return {"speed_kmh": [c.speed_kmh for c in kept], "frequency_hz": [c.frequency_hz for c in kept],
            "name": [crossing_name(c) for c in kept],
            "branches": [" x ".join(c.branches) for c in kept]}


def crossing_name(crossing) -> str:
    """Short name in the paper's style: B-F = a backward branch crossing a forward one."""
    letters = sorted("B" if "(backward)" in b else "F" if "(forward)" in b else "S" for b in crossing.branches)
    return "-".join(letters)


def excitation_line(wavelength_cm: float, speeds_kmh=SPEED_RANGE_KMH) -> dict:
    """f = V / lambda (Hz) at the ends of the speed range: a straight line through the origin."""
    lam = check_wavelength(wavelength_cm)
    v = np.asarray(speeds_kmh, float)
    return {"x": v, "y": v * KMH / lam}


def excitation_hz(speed_kmh: float, wavelength_cm: float) -> float:
    return speed_kmh * KMH / check_wavelength(wavelength_cm)


def check_wavelength(wavelength_cm: float) -> float:
    from corrcore.errors import check_range
    return check_range("roughness wavelength", wavelength_cm, 2.0, 30.0, unit="cm") / 100.0


def wheel_receptance(key: str, speed_kmh: float, model_kind: str = "rotating flexible",
                     stress_stiffening: bool = True, damping_percent: float = 1.0,
                     freqs_hz=RECEPTANCE_FREQS_HZ) -> dict:
    """|Hzz| and |Hxz| (m/N) at the contact point at ``speed_kmh``: arrays f, zz, xz."""
    from corrcore.errors import check_range
    from corrcore.wheelset import receptance
    check_range("modal damping", damping_percent, 0.0, 20.0, unit="%")
    model = wheelset_model(key)
    h = receptance(model, spin_rad_s(model, speed_kmh), freqs_hz, damping_ratio=damping_percent / 100.0,
                   stress_stiffening=stress_stiffening, model_kind=_kind(model_kind))
    floor = 1e-16  # |Hxz| is exactly 0 at rest: keep the log axis finite
    return {"f": np.asarray(freqs_hz, float), "zz": np.maximum(np.abs(h.H["Hzz"]), floor),
            "xz": np.maximum(np.abs(h.H["Hxz"]), floor)}


# --- track --------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class TrackInputs:
    """Track sliders in the app's units (MN/m, kN s/m, m, kg); ``si()`` gives TrackParameters."""

    pad_stiffness_MN_m: float = 350.0
    pad_damping_kNs_m: float = 50.0
    ballast_stiffness_MN_m: float = 100.0
    ballast_damping_kNs_m: float = 200.0
    sleeper_spacing_m: float = TABLE1.sleeper.spacing
    sleeper_mass_kg: float = 324.0
    n_bays: int = 11

    def si(self):
        from corrcore.track import table1
        p = table1(n_bays=self.n_bays)
        k_ratio = self.pad_stiffness_MN_m * 1e6 / p.pad.stiffness_vertical
        c_ratio = self.pad_damping_kNs_m * 1e3 / max(p.pad.damping_vertical, 1e-30)
        # the lateral and rotational pad terms follow the vertical ones (same pad, see RailPad)
        pad = dataclasses.replace(p.pad, stiffness_vertical=p.pad.stiffness_vertical * k_ratio,
                                  stiffness_lateral=p.pad.stiffness_lateral * k_ratio,
                                  stiffness_rotational=p.pad.stiffness_rotational * k_ratio,
                                  damping_vertical=p.pad.damping_vertical * c_ratio,
                                  damping_lateral=p.pad.damping_lateral * c_ratio,
                                  damping_rotational=p.pad.damping_rotational * c_ratio)
        ballast = dataclasses.replace(p.ballast, stiffness_per_rail_seat=self.ballast_stiffness_MN_m * 1e6,
                                      damping_per_rail_seat=self.ballast_damping_kNs_m * 1e3)
        sleeper = dataclasses.replace(p.sleeper, spacing=self.sleeper_spacing_m, mass=self.sleeper_mass_kg)
        return p.replace(pad=pad, ballast=ballast, sleeper=sleeper)


def periodic_bays(wavelength_cm: float, spacing_m: float, max_bays: int = MAX_BAYS,
                  min_bays: int = MIN_BAYS) -> tuple[int, int]:
    """Smallest number of bays N (>= min_bays) whose cyclic length N d holds a whole number k of
    wavelengths (paper section 4: 11 x 0.6 m = 60 x 0.11 m); returns (N, k).
    A multiple of the smallest such N is taken when that is below ``min_bays``.

    Lengths are compared on a 0.1 mm grid (the resolution of the sliders)."""
    lam = check_wavelength(wavelength_cm)
    d_grid, lam_grid = round(spacing_m * 1e4), round(lam * 1e4)
    if d_grid <= 0:
        raise InputError(f"sleeper spacing = {spacing_m:g} m must be positive")
    ratio = Fraction(d_grid, lam_grid)          # wavelengths per bay
    n = ratio.denominator
    n_bays = n * math.ceil(min_bays / n)
    if n_bays > max_bays:
        near = [w for w in _periodic_wavelengths_cm(spacing_m, max_bays) if abs(w - wavelength_cm) < 2.0]
        near.sort(key=lambda w: abs(w - wavelength_cm))
        hint = ", ".join(f"{w:.1f}" for w in sorted(near[:4])) or "another value"
        raise InputError(f"roughness wavelength = {wavelength_cm:g} cm cannot be made periodic on a cyclic "
                         f"track of at most {max_bays} bays of {spacing_m:g} m (it needs {n} bays); "
                         f"choose e.g. {hint} cm")
    return n_bays, int(ratio * n_bays)


def nearest_periodic(wavelength_cm: float, spacing_m: float, max_bays: int = MAX_BAYS) -> tuple[float, int]:
    """(wavelength_cm, n_bays) of the wear run for a roughness of ``wavelength_cm``: the wavelength itself
    when the cyclic track of at most ``max_bays`` bays holds it a whole number of times (periodic_bays),
    else the nearest wavelength on the slider's 1 mm grid that it holds (ties: the longer one)."""
    try:
        return float(wavelength_cm), periodic_bays(wavelength_cm, spacing_m, max_bays)[0]
    except InputError:
        check_wavelength(wavelength_cm)
        fits = _periodic_wavelengths_cm(spacing_m, max_bays)
        if not fits:
            raise
        near = min(fits, key=lambda w: (abs(w - wavelength_cm), -w))
        return near, periodic_bays(near, spacing_m, max_bays)[0]


def _periodic_wavelengths_cm(spacing_m: float, max_bays: int) -> list[float]:
    """Wavelengths on the slider's 1 mm grid that fit a cyclic track of at most ``max_bays`` bays."""
    d = round(spacing_m * 1e4)
    return [mm / 10 for mm in range(20, 301) if Fraction(d, mm * 10).denominator <= max_bays]


@functools.lru_cache(maxsize=16)
def track_model(inputs: TrackInputs):
    from corrcore.track import build_track
    return build_track(inputs.si())


def track_receptance_curves(inputs: TrackInputs, freqs_hz: tuple | None = None) -> dict:
    """Vertical point receptance |H| (m/N) of the railhead at midspan and above a sleeper of the
    infinite periodic track (Bloch-wave integral, corrcore.track.infinite): the real track, so the
    number of bays of the app's cyclic track (the ring of the wear run) does not enter."""
    return _infinite_track_curves(dataclasses.replace(inputs, n_bays=TrackInputs.n_bays), freqs_hz)


@functools.lru_cache(maxsize=16)
def _infinite_track_curves(inputs: TrackInputs, freqs_hz: tuple | None) -> dict:
    from corrcore.track import track_receptance
    f = TRACK_FREQS_HZ if freqs_hz is None else np.asarray(freqs_hz, float)
    model = track_model(inputs)
    mid = track_receptance(model, f, position="midspan", direction="vertical", track="infinite")
    above = track_receptance(model, f, position="sleeper", direction="vertical", track="infinite")
    return {"f": f, "midspan": np.abs(mid.H), "sleeper": np.abs(above.H)}


TRACK_STUDY_PARAMETERS = {
    "railpad stiffness (MN/m)": "pad_stiffness_MN_m",
    "railpad damping (kN s/m)": "pad_damping_kNs_m",
    "ballast stiffness (MN/m)": "ballast_stiffness_MN_m",
    "ballast damping (kN s/m)": "ballast_damping_kNs_m",
    "sleeper mass (kg)": "sleeper_mass_kg",
}


def track_study_steps(base: TrackInputs, parameter: str, factors, freqs_hz=None):
    """What-if study: the midspan track receptance for ``parameter`` scaled by each factor.

    A generator: yields one ``{"value", "f", "midspan", "sleeper"}`` per factor (each builds a
    track model, about a second). Used by the app's background runner and by notebook (c)."""
    if parameter not in TRACK_STUDY_PARAMETERS:
        raise InputError(f"study parameter = {parameter!r}; choose one of {', '.join(TRACK_STUDY_PARAMETERS)}")
    field = TRACK_STUDY_PARAMETERS[parameter]
    for factor in factors:
        value = getattr(base, field) * float(factor)
        inputs = dataclasses.replace(base, **{field: value})
        curves = track_receptance_curves(inputs, None if freqs_hz is None else tuple(freqs_hz))
        yield {"value": value, **curves}
