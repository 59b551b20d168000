"""Static equilibrium of the coupled system under the Table 2 load, against a hand solution."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))   # test helpers (_simulation_*.py)

import numpy as np
import pytest
from _simulation_fixtures import small_track


@pytest.mark.parametrize("model", ["rigid", "rotating"])
def test_static_load_carried_by_the_contacts(small_stepper_factory, model):
    """Sum of the vertical contact forces = 200 kN (Table 2) to 1e-9; each wheel N = P / (2 n_z)
    (the tilted normals' lateral parts cancel by symmetry); the suspension carries no static force."""
    st = small_stepper_factory(model, amplitude=0.0)
    s = st.system
    qw, N = st.static.qw, st.static.normal_force
    nz = s.frames[0].nz
    assert N.sum() * nz == pytest.approx(200e3, rel=1e-9)
    assert N[0] == pytest.approx(N[1], rel=1e-9)
    u_j = np.einsum("jdk,k->jd", s.Pj, qw)
    np.testing.assert_allclose(u_j, st.static.u_ref, atol=1e-9 * np.abs(u_j).max())
    np.testing.assert_array_equal(st.u_ref, st.static.u_ref)          # the stepper starts from it


def test_static_wheel_drop_equals_rail_deflection_plus_hertz(small_stepper_factory):
    """Hand solution (superposition): the wheel's displacement along the contact normal equals the
    railhead's under the two contact loads (track solved alone, K q = R^T F, plus its residual
    flexibility) minus the Hertz approach (N / c)^(2/3) (contact module, Johnson 1985 eq. 4.22/4.23).
    1e-6 relative; the drop is of the order of 0.7 mm (rail ~0.6 mm + Hertz ~0.1 mm)."""
    from corrcore.contact._kernels import I_CFORCE, hertz_penetration
    st = small_stepper_factory("rigid", amplitude=0.0)
    s = st.system
    track = small_track()
    qw, N = st.static.qw, st.static.normal_force
    forces = []
    for c, fr in enumerate(s.frames):
        F_rail = -N[c] * np.array([fr.ny, fr.nz])                # (F_y, F_z) on the rail
        forces.append((c, 0.0, fr.e, F_rail))
    K, _ = track.matrices
    q_hand = np.linalg.solve(K, track.point_forces(forces))
    for c, fr in enumerate(s.frames):
        n = np.array([fr.ny, fr.nz])
        u_rail = track.rail_displacement(q_hand, c, 0.0, fr.e, force=forces[c][3])
        delta = hertz_penetration(N[c], s.consts[I_CFORCE])
        u_wheel_hand = n @ u_rail - delta
        u_wheel = n @ (s.Pw[c] @ qw)[1:]
        assert u_wheel == pytest.approx(u_wheel_hand, rel=1e-6)
        assert -1.2e-3 < u_wheel < -0.4e-3


def test_the_contact_reads_the_tracks_friction(paper_model):
    """One source for the friction coefficient: the contact of the coupled run takes the track's
    (TrackParameters.friction_coefficient); SimulationParameters.friction is what build() gives a track
    it builds, and a track of another friction is refused, naming both."""
    from corrcore.errors import InputError
    from corrcore.simulation.coupled import assemble
    from corrcore.simulation.parameters import SimulationParameters
    track = small_track(friction=0.2)
    system = assemble(paper_model, track, SimulationParameters(friction=0.2, wheelset_model="rigid"))
    assert system.contact.friction == 0.2
    with pytest.raises(InputError, match=r"friction = 0.3 .* friction_coefficient = 0.2"):
        assemble(paper_model, track, SimulationParameters(wheelset_model="rigid"))
