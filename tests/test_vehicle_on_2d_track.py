"""The 27-DOF vehicle on the 2D track (one 2D track under each rail) against the 1/8 cars.

With the same profile under both rails nothing rolls and the left and right
wheels carry the same force. The contact forces are close to the 1/8 cars' but
not equal: a rigid body couples its ends through its pitch inertia, and the car
body enters the bogie at its centre, where the 1/8-car model gives each wheel
an independent quarter bogie and eighth car. Measured (D11 without its
cross-level, 300 km/h), peak forces of wheels 1-4 against the 1/8 cars':

* Table 3's inertias: +0.35 / +1.81 / +0.39 / +1.84 %;
* pitch inertias of dynamic index one (J_z = M (L/2)^2 for the car body and
  each bogie, the condition under which a rigid body's two ends move as two
  independent masses M/2, so that the 1/8-car idealisation is exact for the
  pitch): -0.21 / +0.47 / -0.31 / +0.55 %. What remains is the secondary
  suspension acting at the bogie centre.

So the issue's 1 % holds where the 1/8 car is the same model, and Table 3's
vehicle differs from it by its pitch coupling (< 2.5 % asked).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from railvti.contact.irregularity import profile_from_name

from railvti.analysis.transient import simulate
from railvti.config import ModelKind, RunConfig
from railvti.model import build_model, track_length


def _pitch_index_one(v):
    """Table 3's vehicle with the car's and the bogies' pitch inertias J_z = M (L/2)^2."""
    jc, jb = v.car_inertia, v.bogie_inertia
    return dataclasses.replace(
        v,
        car_inertia=(jc[0], jc[1], v.car_mass * (v.bogie_distance / 2) ** 2),
        bogie_inertia=(jb[0], jb[1], v.bogie_mass * (v.wheelset_distance / 2) ** 2),
    )


@pytest.mark.parametrize(
    ("pitch", "rtol"),
    [
        # measured 1.84 %: Table 3's car body has dynamic index J / (M L^2) = 0.42, its
        # bogies 0.51
        pytest.param("table3", 0.025, id="table3"),
        # measured 0.55 %: the 1 %, where the 1/8 car is the same idealisation
        pytest.param("index_one", 0.01, id="dynamic-index-one"),
    ],
)
def test_rigid_vehicle_on_two_2d_tracks_is_close_to_the_eighth_cars(pitch, rtol):
    base = RunConfig()
    p = profile_from_name("D11", length=track_length(base))
    level = dataclasses.replace(p, cross_level_samples=np.zeros_like(p.cross_level_samples))
    r8 = simulate(build_model(base, profile=level))
    cfg = base.replace(vehicle_model=ModelKind.THREE_D)
    if pitch == "index_one":
        cfg = dataclasses.replace(cfg, vehicle=_pitch_index_one(cfg.vehicle))
    r27 = simulate(build_model(cfg, profile=level))
    F = r27.contact_force
    left, right = F[:, 0::2], F[:, 1::2]
    np.testing.assert_allclose(left, right, rtol=1e-9, atol=1e-6)  # N: no roll
    s0 = r8.stats_start
    peak8, peak27 = r8.contact_force[s0:].max(axis=0), left[s0:].max(axis=0)
    np.testing.assert_allclose(peak27, peak8, rtol=rtol)
    assert np.max(np.abs(peak27 / peak8 - 1)) > 1e-3  # the bogie-centre coupling is there


def test_passage_frames_show_the_track_and_the_moving_bodies(tmp_path):
    import meshio

    cfg = RunConfig(speed_kmh=300.0, vehicle_model=ModelKind.THREE_D)
    cfg = cfg.replace(output=dataclasses.replace(cfg.output, vtk_every=1000))
    model = build_model(cfg)
    r = simulate(model, out=tmp_path)
    names = {p.name for p in r.files}
    assert {"track.pvd", "vehicle.pvd", "vehicle_000002.vtu", "track_000002.vtu"} <= names
    veh = meshio.read(tmp_path / "vehicle_000002.vtu")  # t = 0.4 s
    assert [c.type for c in veh.cells] == ["hexahedron"] and len(veh.cells[0].data) == 7
    d = veh.point_data["displacement_m"]
    # the boxes travel with the vehicle: V t along x, plus a small rigid motion
    np.testing.assert_allclose(d[:, 0], cfg.speed * 0.4, atol=5e-3)
    # the car box moves vertically with the car (its 8 corners first): bounce + pitch + roll
    car_y = r.channel("car_displacement_m")[2000]
    assert np.mean(d[:8, 1]) == pytest.approx(car_y, abs=1e-6)
    track = meshio.read(tmp_path / "track_000002.vtu")
    z = track.points[:, 2]
    assert set(np.round(z, 3)) == {-0.75, 0.75}  # one 2D track under each rail
    # one frame of the passage, rendered off screen (needs pyvista, the 'viz' extra)
    pytest.importorskip("pyvista")
    import matplotlib.image as mpimg

    img = mpimg.imread(tmp_path / "passage.png")
    colours = np.unique((img[..., :3] * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    assert colours.shape[0] > 10  # a blank or failed render is one colour
