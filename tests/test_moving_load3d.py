"""The 3D track runs in the one transient driver: a slow moving load gives the static deflection.

A constant axle load (85 kN on each rail) moving at 5 km/h over the ``coarse``
3D track (12 m, infinite elements on all five faces) through
:func:`railvti.analysis.transient.simulate` must deflect the rail at
mid-track as much as the static axle load standing there
(:func:`railvti.analysis.static.static3d`): at 1.4 m/s the inertial and viscous
forces are negligible (the first track resonance is ~70 Hz, the load crosses a
0.6 m bay in 0.43 s), so the two agree to far better than the 1 % asked
(measured 0.002 % with dt = 5 ms; the test takes dt = 10 ms).
"""

from __future__ import annotations

import dataclasses

import meshio
import numpy as np
import pytest
from railvti.mesh.trackmesh import Boundary, MeshPreset

from railvti.analysis.static import static3d
from railvti.analysis.transient import simulate
from railvti.config import ModelKind, RunConfig, Track3DOptions
from railvti.model import MovingLoad, build_model
from railvti.results import Quantity

FACES = tuple(Boundary)


def test_slow_moving_axle_load_gives_the_static_3d_deflection(tmp_path):
    cfg = RunConfig(
        model=ModelKind.THREE_D,
        speed_kmh=5.0,
        irregularity="smooth",
        track3d=Track3DOptions(mesh=MeshPreset.COARSE, infinite_boundaries=FACES),
    )
    # dt = 10 ms: the load moves 14 mm per step, 3 to 9 m in 432 steps (quasi-static:
    # HHT is unconditionally stable and damps the unresolved track modes)
    cfg = cfg.replace(
        simulation=dataclasses.replace(cfg.simulation, dt=1e-2, end_margin=3.0),
        output=dataclasses.replace(cfg.output, vtk_every=216),
    )
    static = static3d(cfg, load=85e3, out_fields=False)
    assert static.load_x == pytest.approx(6.0)
    model = build_model(cfg, loads=(MovingLoad(85e3, 3.0, 0), MovingLoad(85e3, 3.0, 1)))
    result = simulate(model, out=tmp_path)
    s = result.summary()["rail_displacement_m"]
    for rail in ("left", "right"):
        assert -s[rail]["min"] == pytest.approx(static.max_deflection, rel=0.01)
    x = [c.x for c in result.channels if c.quantity is Quantity.RAIL_DISPLACEMENT]
    assert x == [pytest.approx(6.0)] * 2  # measured at the mid-track mid-span, under the load
    assert result.position[-1] == pytest.approx(9.0, abs=0.02)
    # the frames were streamed: the solid mesh and both rails, with fields
    names = sorted(p.name for p in result.files)
    assert names == [
        "probes.npy",
        "track.pvd",
        "track_000000.vtu",
        "track_000001.vtu",
        "track_000002.vtu",
    ]
    # the channels were streamed to disk as the run went
    np.testing.assert_array_equal(np.load(tmp_path / "probes.npy"), result.data)
    frame = meshio.read(tmp_path / "track_000001.vtu")
    assert [c.type for c in frame.cells] == ["hexahedron", "line"]
    d = frame.point_data["displacement_m"]
    assert d.shape == (frame.points.shape[0], 3)
    assert d[:, 1].min() == pytest.approx(-static.max_deflection, rel=0.02)  # load at 6 m
    assert frame.cell_data["stress_Pa"][0].shape[1] == 6
