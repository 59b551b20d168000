"""Contact benchmarks: FASTSIM call, Hertz fast path, wear mapping per step, JIT cold compile.

Cold compile is measured in a fresh interpreter with numba's cache disabled (NUMBA_DISABLE_JIT is
not used; the kernels are compiled from scratch into a temporary cache directory).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import textwrap

import numpy as np
from _timing import best_of

_COLD = textwrap.dedent("""
    import time
    t0 = time.perf_counter()
    from corrcore.contact import WheelRailContact, RailWearMesh
    from corrcore.contact._kernels import RailMesh, contact_step, archard_deposit
    import numpy as np
    m = WheelRailContact(); c = m.constants(); f = m.allocate()
    t1 = time.perf_counter()
    contact_step(m.law.penetration(1e5), 1e-3, 5e-4, 0.1, c, *f)
    t2 = time.perf_counter()
    mesh = RailWearMesh(np.arange(6600) * 1e-3, np.linspace(-0.02, 0.02, 41), periodic_length=6.6)
    archard_deposit(RailMesh(mesh.depth, 0.0, 1e-3, -0.02, 1e-3, 6.6, 3.4e-14), 1.0, 0.0, 0.005, f, 40.0, 1e-5)
    t3 = time.perf_counter()
    print(t1 - t0, t2 - t1, t3 - t2)
""")


def _numba_loop():
    """An @njit loop calling contact_step as the integrator will (no Python dispatch per call)."""
    import numba as nb

    from corrcore.contact._kernels import contact_step

    @nb.njit
    def loop(n, delta, consts, x, y, area, px, py, pz, sx, sy):
        acc = 0.0
        for k in range(n):
            xi = 1e-3 * (1.0 + 1e-3 * (k % 7))          # vary the input a little every call
            out = contact_step(delta, xi, 5e-4, 0.1, consts, x, y, area, px, py, pz, sx, sy)
            acc += out[3]
        return acc
    return loop


def _per_call(func, calls: int) -> float:
    def loop():
        for _ in range(calls):
            func()
    return best_of(loop, repeat=5) / calls


def run():
    from corrcore.contact import RailWearMesh, WheelRailContact
    from corrcore.contact._kernels import (
        Patch,
        PatchFields,
        RailMesh,
        TractionBound,
        archard_deposit,
        contact_step,
        fastsim_kernel,
        flexibilities,
        hertz_normal_force,
        hertz_semi_axes,
    )

    model = WheelRailContact()
    consts = model.constants()
    fields = model.allocate()
    x, y, area, px, py, pz, sx, sy = fields
    delta = model.law.penetration(1e5)
    c = model.law.contact(1e5)
    l1, l2, l3 = flexibilities(c.a, c.b, *model.creep_coefficients, model.material.shear_modulus)
    nx, ny = model.grid
    patch = Patch(float(c.a), float(c.b), 1e5, l1, l2, l3)
    bound = TractionBound(0.3, False)
    contact_step(delta, 1e-3, 5e-4, 0.1, consts, *fields)          # warm-up (JIT or cache load)

    for label, creep in (("partial slip (1e-3, 5e-4, 0.1)", (1e-3, 5e-4, 0.1)),
                         ("near-linear (1e-5, 0, 0.01)", (1e-5, 0.0, 0.01))):
        t = _per_call(lambda creep=creep: fastsim_kernel(patch, *creep, bound, fields), 2000)
        yield f"FASTSIM kernel, grid {nx}x{ny}, {label}", t * 1e6, "us/call"
    t = _per_call(lambda: contact_step(delta, 1e-3, 5e-4, 0.1, consts, *fields), 2000)
    yield f"contact_step (Hertz + FASTSIM), grid {nx}x{ny}", t * 1e6, "us/call"
    loop = _numba_loop()
    loop(10, delta, consts, *fields)
    t = best_of(lambda: loop(2000, delta, consts, *fields), repeat=5) / 2000
    yield f"contact_step inside an @njit loop, grid {nx}x{ny}", t * 1e6, "us/call"
    yield "contact_step x 2 wheels x 1e5 steps (inside numba)", 2 * 1e5 * t, "s"

    cf, ca, cb = consts[0], consts[1], consts[2]

    def hertz():
        n = hertz_normal_force(delta, cf)
        hertz_semi_axes(n, ca, cb)
    hertz()
    yield "Hertz fast path N(delta), a(N), b(N) from Python", _per_call(hertz, 20000) * 1e6, "us/call"

    mesh = RailWearMesh(np.arange(6600) * 1e-3, np.linspace(-0.02, 0.02, 41), periodic_length=6.6)
    r = model.evaluate(delta, 1e-3, 5e-4, 0.1, speed=40.0)
    rail = RailMesh(mesh.depth, float(mesh.x_nodes[0]), mesh.hx, float(mesh.y_nodes[0]), mesh.hy, mesh.period, 3.4e-14)
    patch_fields = PatchFields(r.x, r.y, r.area, r.px, r.py, r.pz, r.sx, r.sy)
    archard_deposit(rail, 1.0, 0.0, r.b, patch_fields, 40.0, 1e-5)
    t = _per_call(lambda: archard_deposit(rail, 1.0, 0.0, r.b, patch_fields, 40.0, 1e-5), 2000)
    yield f"wear mapping per step (partial slip, {100 * r.slip_fraction:.0f} % of elements slip, 1 mm mesh)", \
        t * 1e6, "us/call"

    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=tmp)
        out = subprocess.run([sys.executable, "-c", _COLD], env=env, capture_output=True, text=True, check=True)
    imp, comp_step, comp_wear = (float(v) for v in out.stdout.split())
    yield "import + WheelRailContact setup (cold interpreter)", imp, "s"
    yield "JIT cold compile: contact_step (Hertz + FASTSIM)", comp_step, "s"
    yield "JIT cold compile: archard_deposit", comp_wear, "s"
