"""Fit the parametric wheelset to the paper's modal data (Table 3 and the two Campbell crossings).

Targets: the seven Table 3 frequencies and the crossings of the backward wheel mode (n = 2) with
the forward third bending (B-F: 142 km/h, 360.8 Hz) and the backward third bending
(B-B: 198 km/h, 352.5 Hz). Modes are identified by harmonic and order, not by name: torsion = the
first elastic n = 0 torsion mode, umbrella = the first two elastic n = 0 axisymmetric modes,
bending = the first three elastic n = 1 modes, wheel = the mean of the two lowest n = 2 modes
(one per wheel pattern, symmetric and antisymmetric).

Run ``python -m corrcore.wheelset.calibration`` to refit and rewrite ``corrcore/data/paper_wheelset.json``.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
import sys
import time

import numpy as np
from scipy.optimize import least_squares

from corrcore.errors import InputError
from corrcore.wheelset.build import build_model
from corrcore.wheelset.campbell import KMH
from corrcore.wheelset.geometry import WheelsetGeometry
from corrcore.wheelset.spectrum import block_roots

TABLE3_HZ = {"first torsional": 81.5, "first bending": 102.0, "second bending": 179.0,
             "first umbrella": 298.0, "third bending": 357.0,
             "wheel mode, two nodal diameters": 383.0, "second umbrella": 436.0}
CROSSINGS = {"B-F": (142.0, 360.8), "B-B": (198.0, 352.5)}   # (km/h, Hz), paper section 3

FREE = ("axle_radius", "hub_radius", "hub_width", "web_thickness", "web_offset",
        "rim_inner_radius", "rim_width")
BOUNDS = {"axle_radius": (0.07, 0.12), "hub_radius": (0.14, 0.22), "hub_width": (0.10, 0.20),
          "web_thickness": (0.015, 0.07), "web_offset": (-0.06, 0.03),
          "rim_inner_radius": (0.40, 0.475), "rim_width": (0.12, 0.145)}


def modal_targets(model, speeds_kmh=np.linspace(0, 300, 601)) -> dict:
    """Table 3 frequencies (Hz) and the B-F / B-B crossings (km/h, Hz) of a built wheelset model."""
    system = model.system("rotating", damping_ratio=0.0)
    coords = system.coords
    out = {}

    def elastic(n, fam):
        sel = (coords.harmonic == n) & (coords.family == fam) & ~coords.rigid
        return np.sort(coords.omega[sel]) / (2 * np.pi)

    tors, axial, bend, wheel = elastic(0, "torsion"), elastic(0, "axial"), elastic(1, "c"), elastic(2, "c")
    if len(tors) < 1 or len(axial) < 2 or len(bend) < 3 or len(wheel) < 2:
        raise InputError("the model has too few modes below its f_max to identify Table 3")
    out.update({"first torsional": tors[0], "first bending": bend[0], "second bending": bend[1],
                "third bending": bend[2], "first umbrella": axial[0], "second umbrella": axial[1],
                "wheel mode, two nodal diameters": 0.5 * (wheel[0] + wheel[1])})
    r0 = model.geometry.contact_points()[0][0]
    spins = speeds_kmh * KMH / r0
    blocks = {int(coords.harmonic[i]): b for b, (i, _) in enumerate(system.blocks)}
    roots1 = np.sort(block_roots(system, blocks[1], spins)[0].real, axis=1) / (2 * np.pi)
    roots2 = np.sort(block_roots(system, blocks[2], spins)[0].real, axis=1) / (2 * np.pi)
    m1, m2 = roots1.shape[1] // 2, roots2.shape[1] // 2
    n_rigid = int(np.sum(coords.rigid & (coords.harmonic == 1) & (coords.family == "c")))
    third_fwd = roots1[:, m1 + n_rigid + 2]                 # forward: [rigid..., bend1, bend2, bend3]
    third_bwd = -roots1[:, m1 - n_rigid - 3]                # backward mirror image
    wheel_bwd = -0.5 * (roots2[:, m2 - 1] + roots2[:, m2 - 2])
    for key, other in (("B-F", third_fwd), ("B-B", third_bwd)):
        out[key] = _crossing(speeds_kmh, wheel_bwd, other)
    return out


def _crossing(speeds, a, b):
    """(speed, frequency) where curves a and b cross; extrapolated linearly if they do not within
    ``speeds`` (so the fit still sees how far away the crossing is)."""
    d = a - b
    k = np.flatnonzero(d[:-1] * d[1:] <= 0)
    if len(k):
        k = k[0]
        t = d[k] / (d[k] - d[k + 1])
        return (speeds[k] + t * (speeds[k + 1] - speeds[k]), b[k] + t * (b[k + 1] - b[k]))
    slope, icpt = np.polyfit(speeds, d, 1)
    fb, fb0 = np.polyfit(speeds, b, 1)
    v = -icpt / slope if slope != 0 else np.inf
    return (v, fb * v + fb0)


TABLE3_SCALE = 0.005
"""Relative Table 3 error that weighs as much as CROSSING_SPEED_SCALE_KMH or CROSSING_FREQUENCY_SCALE_HZ."""
CROSSING_SPEED_SCALE_KMH = 1.0
CROSSING_FREQUENCY_SCALE_HZ = 0.25


def residuals(values: dict) -> np.ndarray:
    """Scaled misfits: Table 3 relative errors / TABLE3_SCALE, crossing speed errors / 1 km/h and
    crossing frequency errors / 0.25 Hz. The crossings weigh this much because they are what the
    coupled simulation excites (paper section 4): the B-F and B-B cases are defined by them."""
    res = [(values[k] / f - 1) / TABLE3_SCALE for k, f in TABLE3_HZ.items()]
    for key, (v, f) in CROSSINGS.items():
        vv, ff = values[key]
        if not np.isfinite(vv):
            vv, ff = 1000.0, 0.0
        res += [(vv - v) / CROSSING_SPEED_SCALE_KMH, (ff - f) / CROSSING_FREQUENCY_SCALE_HZ]
    return np.array(res)


def _geometry(x, base: WheelsetGeometry) -> WheelsetGeometry:
    """Geometry of the free parameters x; the wheel seat ends with the hub, and the web offset is
    clipped to keep the web inside both hub and rim (so every x in BOUNDS is a valid wheelset)."""
    p = dict(zip(FREE, map(float, x)))
    hub_lo = base.hub_centre - p["hub_width"] / 2
    hub_hi = base.hub_centre + p["hub_width"] / 2
    rim_lo, rim_hi = base.rim_inner_y, base.rim_inner_y + p["rim_width"]
    half = p["web_thickness"] / 2
    lo = max(hub_lo, rim_lo) + half - base.hub_centre
    hi = min(hub_hi, rim_hi) - half - base.hub_centre
    p["web_offset"] = float(np.clip(p["web_offset"], lo, hi))
    return dataclasses.replace(base, seat_outer_y=hub_hi, **p)


def fit(base: WheelsetGeometry | None = None, element_size: float = 0.03, f_max_hz: float = 1200.0,
        max_nfev: int = 60, verbose: bool = True) -> WheelsetGeometry:
    """Least-squares fit of the free parameters (``FREE``) within ``BOUNDS``."""
    base = base or WheelsetGeometry()
    x0 = np.array([getattr(base, k) for k in FREE])
    lo = np.array([BOUNDS[k][0] for k in FREE])
    hi = np.array([BOUNDS[k][1] for k in FREE])

    def fun(z):  # z in [0, 1]: the free parameters scaled to their bounds
        x = lo + z * (hi - lo)
        try:
            geom = _geometry(x, base)
            vals = modal_targets(build_model(geom.to_solid(), element_size, f_max_hz, n_max=2))
        except InputError:
            return np.full(len(TABLE3_HZ) + 2 * len(CROSSINGS), 1.0)
        r = residuals(vals)
        if verbose:
            print(f"  cost {0.5 * r @ r:.3e}  max |df/f| {TABLE3_SCALE * np.max(np.abs(r[:7])):.4f}  "
                  f"B-F {vals['B-F'][0]:.2f} km/h {vals['B-F'][1]:.2f} Hz  "
                  f"B-B {vals['B-B'][0]:.2f} km/h {vals['B-B'][1]:.2f} Hz", flush=True)
        return r

    z0 = np.clip((x0 - lo) / (hi - lo), 0, 1)
    sol = least_squares(fun, z0, bounds=(0, 1), diff_step=0.02, max_nfev=max_nfev)
    if verbose:
        print(f"  least_squares: {sol.message} ({sol.nfev} evaluations)")
    return _geometry(lo + sol.x * (hi - lo), base)


def calibration_record(geom: WheelsetGeometry, element_size: float, f_max_hz: float) -> dict:
    vals = modal_targets(build_model(geom.to_solid(), element_size, f_max_hz))
    table = {k: {"target_hz": f, "model_hz": vals[k], "error_percent": 100 * (vals[k] / f - 1)}
             for k, f in TABLE3_HZ.items()}
    cross = {k: {"target_kmh": v, "target_hz": f, "model_kmh": vals[k][0], "model_hz": vals[k][1],
                 "error_kmh": vals[k][0] - v, "error_percent": 100 * (vals[k][1] / f - 1)}
             for k, (v, f) in CROSSINGS.items()}
    return {"parameters": geom.to_dict(), "element_size_m": element_size, "f_max_hz": f_max_hz,
            "table3": table, "crossings": cross,
            "note": "fitted by corrcore.wheelset.calibration.fit; regenerate with "
                    "python -m corrcore.wheelset.calibration"}


def main(argv=None) -> int:
    """Fit and rewrite the stored record. ``--from-scratch``: coarse then fine fit from a plausible
    start; default: refine the stored parameters on the production mesh (h = 0.02 m, 2 kHz)."""
    argv = sys.argv[1:] if argv is None else argv
    t0 = time.time()
    if "--from-scratch" in argv:
        # A plausible start (heavier axle and web than the class defaults), then coarse and fine fits.
        start = dataclasses.replace(WheelsetGeometry(), axle_radius=0.10, seat_radius=0.11, hub_radius=0.18,
                                    web_thickness=0.05, rim_inner_radius=0.43)
        coarse = fit(start, element_size=0.03, f_max_hz=1200.0, max_nfev=150)
    else:
        from corrcore.wheelset.presets import paper_wheelset
        coarse = paper_wheelset()
    fine = fit(coarse, element_size=0.02, f_max_hz=2000.0, max_nfev=40)
    record = calibration_record(fine, 0.02, 2000.0)
    path = pathlib.Path(__file__).resolve().parents[1] / "data" / "paper_wheelset.json"
    path.write_text(json.dumps(record, indent=2) + "\n")
    print(json.dumps(record["table3"], indent=1), json.dumps(record["crossings"], indent=1))
    print(f"written {path} in {time.time() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
