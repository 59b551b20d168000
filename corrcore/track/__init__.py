"""Cyclic track model (paper section 2.1): two cyclic Timoshenko rails (vertical, lateral, torsion),
discrete railpads, flexible (or rigid) sleepers on ballast, all as modal substructures.

Main entry points:
    TrackParameters, table1()          parameters (Table 1 preset), JSON I/O
    build_track(params) -> TrackModel  modal model: K, C (unit mass), rows at railhead points
    track_receptance(model, f, ...)    frequency-domain receptance, TrackReceptance result:
                                       track='ring' (the model's N bays) or 'infinite' (the infinite
                                       periodic track, Bloch integral, corrcore.track.infinite)
    NewmarkStepper, run_moving_load    time domain; track_arrays() for numba kernels

Axes: x along the track, y lateral (rail 0 at y = +a), z vertical up. SI units.

For a coupled wheelset-track integrator (ordering of q documented in corrcore.track.model):
    model = build_track(params);  K, C = model.matrices          # q'' + C q' + K q = Q
    R = model.head_rows_local(x_c, e)[0]    # (2, n_rail): (u_y, u_z) rows, block model.rail_block(r)
    Q = model.point_forces([(rail, x_c, e, (F_y, F_z)), ...])
    u = R @ q[blk] + model.residual_flexibility(e, e) @ F;   u' = R @ q'[blk]
    NewmarkStepper(model, dt).step(Q)  or the numba kernels on track_arrays(model)
"""

from corrcore.track.model import TrackModel, build_track
from corrcore.track.moving_load import (
    MovingLoadResult,
    NewmarkStepper,
    TrackArrays,
    quasi_static_deflection,
    run_moving_load,
    track_arrays,
)
from corrcore.track.parameters import (
    Ballast,
    RailPad,
    RailSection,
    Sleeper,
    TrackParameters,
    rigid_sleeper_variant,
    table1,
)
from corrcore.track.rail import pinned_pinned_frequency
from corrcore.track.receptance import TrackReceptance, receptance_direct, track_receptance

__all__ = ["TrackModel", "build_track", "MovingLoadResult", "NewmarkStepper", "TrackArrays",
           "quasi_static_deflection", "run_moving_load", "track_arrays", "Ballast", "RailPad", "RailSection",
           "Sleeper", "TrackParameters", "rigid_sleeper_variant", "table1", "pinned_pinned_frequency",
           "TrackReceptance", "receptance_direct", "track_receptance"]
