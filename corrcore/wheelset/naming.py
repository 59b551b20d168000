"""Mode names: the paper's Table 3 words for a wheelset, neutral words for a generic solid.

Following the paper, every elastic n = 1 mode of a wheelset is a bending mode (its third bending
mode, 357 Hz, already bends the webs more than the axle); n = 0 torsion modes are torsional;
n = 0 axisymmetric modes are umbrella modes when most of their strain energy is in the wheels
(elements outside the largest radius of the rectangles that touch the axis: hubs, webs, rims) and
axial extension otherwise; n >= 2 modes are wheel modes with n nodal diameters. Symmetric / antisymmetric
refers to the mirror plane y = 0 (between the wheels). A generic solid's modes take the same form:
"first torsional", "first axisymmetric" (n = 0), "first mode, two nodal diameters" (n >= 1).
"""

from __future__ import annotations

import numpy as np

from corrcore.wheelset.modes import HarmonicModes

_ORDINALS = ["first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth", "ninth", "tenth"]
_NUMBERS = ["zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten"]


def ordinal(k: int) -> str:
    """1 -> 'first', ..., 11 -> '11th'."""
    if 1 <= k <= len(_ORDINALS):
        return _ORDINALS[k - 1]
    suffix = "th" if 10 <= k % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(k % 10, "th")
    return f"{k}{suffix}"


def _count_word(n: int) -> str:
    return _NUMBERS[n] if n < len(_NUMBERS) else str(n)


def _wheel_strain_fraction(fe, hm: HarmonicModes) -> np.ndarray:
    mesh = fe.mesh
    r_axle = max((rc.r_max for rc in mesh.geometry.rectangles if rc.r_min == 0.0), default=0.0)
    r0, r1, _, _ = mesh.element_bounds()
    wheel = 0.5 * (r0 + r1) > r_axle
    energy = fe.strain_energy_by_element(hm.harmonic, hm.shapes)
    total = energy.sum(axis=0)
    return np.divide(energy[wheel].sum(axis=0), total, out=np.zeros_like(total), where=total > 0)


def _mirror_nodes(mesh) -> np.ndarray | None:
    """Index of each node's mirror image in y = 0, None if the mesh is not mirror-symmetric."""
    key = {(round(r, 9), round(y, 9)): i for i, (r, y) in enumerate(mesh.nodes)}
    mirror = np.array([key.get((round(r, 9), round(-y, 9)), -1) for r, y in mesh.nodes])
    return None if np.any(mirror < 0) else mirror


def _mirror_parity(mesh, mirror, shapes) -> np.ndarray | None:
    """+1 symmetric, -1 antisymmetric about y = 0, None if the mesh is not mirror-symmetric."""
    if mirror is None:
        return None
    sign = np.array([1.0, 1.0, -1.0])  # U_y changes sign under y -> -y
    u = shapes.reshape(mesh.n_nodes, 3, -1)
    um = u[mirror] * sign[None, :, None]
    return np.sign(np.einsum("ica,ica->a", u, um))


def name_modes(fe, harmonics: list[HarmonicModes]) -> list[tuple[str, ...]]:
    """Names for every mode of every HarmonicModes (same order)."""
    mesh = fe.mesh
    wheelset = mesh.geometry.kind == "wheelset"
    mirror = _mirror_nodes(mesh)
    out = []
    counters: dict[str, int] = {}

    def next_name(category: str) -> str:
        counters[category] = counters.get(category, 0) + 1
        return f"{ordinal(counters[category])} {category}"

    for hm in harmonics:
        n, names = hm.harmonic, []
        frac = _wheel_strain_fraction(fe, hm) if wheelset else None
        parity = _mirror_parity(mesh, mirror, hm.shapes)
        for k in range(len(hm.omega)):
            if hm.rigid[k]:
                names.append(_rigid_name(n, hm.family, k, wheelset))
                continue
            if not wheelset:
                names.append(next_name(_solid_category(n, hm.family)))
                continue
            in_wheels = frac[k] > 0.5
            if n == 0 and hm.family == "torsion":
                names.append(next_name("torsional"))
            elif n == 0:
                names.append(next_name("umbrella" if in_wheels else "axial extension"))
            elif n == 1:
                names.append(next_name("bending"))
            else:
                side = "" if parity is None else (", symmetric" if parity[k] > 0 else ", antisymmetric")
                nd = f"{_count_word(n)} nodal diameter{'s' if n > 1 else ''}"
                names.append(next_name(f"wheel mode, {nd}{side}"))
        out.append(tuple(names))
    return out


def _solid_category(n: int, family: str) -> str:
    """A generic solid's mode category, in the wheelset's style ("first torsional", "second axisymmetric",
    "first mode, two nodal diameters")."""
    if n == 0:
        return "torsional" if family == "torsion" else "axisymmetric"
    return f"mode, {_count_word(n)} nodal diameter{'s' if n > 1 else ''}"


def _rigid_name(n: int, family: str, k: int, wheelset: bool) -> str:
    if n == 0 and family == "axial":
        return "rigid lateral translation" if wheelset else "rigid axial translation"
    if n == 0:
        return "rigid rotation about the axle" if wheelset else "rigid rotation about the axis"
    return ("rigid translation (vertical, longitudinal)" if k == 0 else
            "rigid rotation (roll, yaw)") if wheelset else (
            "rigid transverse translation" if k == 0 else "rigid tilt")
