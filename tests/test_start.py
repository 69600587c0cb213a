"""The start of a run: static equilibrium on the irregular rail, moving quasi-statically.

Before (issue 10) a run started from rest: in the first 0.2 ms step of the
paper's D11 case a wheel's contact force jumped by 34 kN (83.0 -> 48.6 kN),
because the wheel had to follow the profile's slope at 83 m/s at once, and the
reported minimum (32.6 kN) was that jump.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from railvti.fem.static import solve_static

from railvti.analysis.transient import moving_start, run
from railvti.config import RunConfig
from railvti.model import build_model


def test_first_steps_show_no_jump():
    r = run(RunConfig())  # D11, 300 km/h
    F = r.contact_force[:12]
    # the largest step-to-step change on a smooth track is the sleeper-passing
    # oscillation, +-5 kN at 139 Hz: 2 pi 139 Hz * 0.2 ms * 5 kN = 0.9 kN per step
    assert np.max(np.abs(np.diff(F, axis=0))) < 2e3
    np.testing.assert_allclose(F[0], r.static_wheel_load, rtol=1e-9)


def test_start_is_in_equilibrium_with_the_irregularity_under_the_wheels():
    m = build_model(RunConfig())
    st = solve_static(m.K, m.load(0.0), m.coupling)
    geom = m.coupling.geometry(0.0)
    z = geom.offset
    assert np.max(np.abs(z)) > 1e-4  # the D11 profile is under the wheels (0.1 mm and more)
    # gap = rail + z - wheel: the static compression carries the static wheel load
    np.testing.assert_allclose(st.coupling_force, m.vehicle.static_wheel_loads, rtol=1e-9)
    v0, a0 = moving_start(m, st.u, m.config.simulation.dt)
    # the wheels start rising with the profile (from rest they would dig into it)
    dt = m.config.simulation.dt
    x0, h = m.coupling.x0, m.coupling.speed * dt
    dz = m.coupling.speed * (m.profile.vertical(x0 + h) - m.profile.vertical(x0 - h)) / (2 * h)
    assert np.max(np.abs(dz)) > 0.1  # m/s: the profile is not flat under the wheels
    v_wheel = v0[m.vehicle.wheel_dofs[:, 0]]
    # the rest is the rail's own motion and the change of its local flexibility under a wheel
    np.testing.assert_allclose(v_wheel, dz, atol=0.1 * np.max(np.abs(dz)))
    assert not np.any(v0[m.sprung_dofs])


def test_smooth_track_daf_does_not_depend_on_the_start():
    """Starting 2 m further along the same (smooth, periodic) track changes nothing."""
    daf = []
    for margin in (12.0, 14.0):
        cfg = RunConfig(irregularity="smooth")
        cfg = cfg.replace(simulation=dataclasses.replace(cfg.simulation, end_margin=margin))
        daf.append(run(cfg).summary()["contact_force_daf_max"])
    # measured 1.0660 / 1.0667; with the start in the statistics the release transient
    # gave 1.0734 (and a 1.074 against 1.028 with discrete ballast)
    assert daf[0] == pytest.approx(daf[1], rel=2e-3)
    assert daf[0] < 1.07
