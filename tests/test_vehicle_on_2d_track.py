"""The 27-DOF vehicle on the 2D track (one 2D track under each rail) against the 1/8 cars.

With the same profile under both rails nothing rolls and the left and right
wheels carry the same force. The contact forces are close to the 1/8 cars' but
not equal: a rigid bogie couples its two wheelsets through its pitch, and the
car body enters the bogie at its centre, where the 1/8-car model gives each
wheel an independent quarter bogie and eighth car. Measured (D11 without its
cross-level, 300 km/h): peak forces +0.35 / +1.81 / +0.39 / +1.84 % for wheels
1-4, so 2.5 % is asked here; the issue's 1 % is not met, for this reason.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from railvti.contact.irregularity import profile_from_name

from railvti.analysis.transient import simulate
from railvti.config import ModelKind, RunConfig
from railvti.model import build_model


def test_rigid_vehicle_on_two_2d_tracks_is_close_to_the_eighth_cars():
    base = RunConfig()
    p = profile_from_name("D11", length=base.track.length)
    level = dataclasses.replace(p, cross_level_samples=np.zeros_like(p.cross_level_samples))
    r8 = simulate(build_model(base, profile=level))
    r27 = simulate(build_model(base.replace(vehicle_model=ModelKind.THREE_D), profile=level))
    F = r27.contact_force
    left, right = F[:, 0::2], F[:, 1::2]
    np.testing.assert_allclose(left, right, rtol=1e-9, atol=1e-6)  # N: no roll
    s0 = r8.stats_start
    peak8, peak27 = r8.contact_force[s0:].max(axis=0), left[s0:].max(axis=0)
    np.testing.assert_allclose(peak27, peak8, rtol=0.025)
    assert np.max(np.abs(peak27 / peak8 - 1)) > 1e-3  # the pitch coupling is there
