"""examples/second_peak_sensitivity.py and the options it needs in build_track3d
(``materials``, ``pad_footprint``): defaults preserved, and a small study."""

from __future__ import annotations

import json

import numpy as np
import pytest
from railvti.fem.dofs import DofMap
from railvti.fem.errors import FemError
from railvti.mesh.trackmesh import Boundary, MeshPreset

from examples import second_peak_sensitivity as sps
from railvti.analysis.static import build_track3d_model
from railvti.config import RunConfig, Track3DOptions
from railvti.track.materials import Materials
from railvti.track.params import TrackParams
from railvti.track.track3d import build_track3d

_T3 = Track3DOptions(mesh=MeshPreset.COARSE, infinite_boundaries=tuple(Boundary))
_CONFIG = RunConfig(track=TrackParams(length=3.0), track3d=_T3)


def _pad_uy_group(track):
    return next(g for g in track.parts if g.group.name == "pad_uy_left")


def test_baseline_variant_is_the_run_config_track():
    # the example builds its own model; its baseline must be the RunConfig() track exactly
    ref = build_track3d_model(_CONFIG)
    got = sps.build_variant_model(sps.BASELINE, _T3.mesh, 3.0, _CONFIG)
    for a, b in ((ref.K, got.K), (ref.M, got.M), (ref.C, got.C)):
        assert abs(a - b).max() == 0.0


def test_pad_footprint_defaults_and_point():
    p = _CONFIG.track
    mesh = _T3.build_mesh(p)
    seat = (mesh.geometry.sleeper_width, mesh.geometry.rail_seat_width)
    tracks = {}
    for key, fp in (("default", None), ("seat", seat), ("point", (0.0, 0.0))):
        tracks[key] = build_track3d(
            DofMap(), mesh, p, boundaries=_T3.infinite_boundaries, pad_footprint=fp
        )
    # a footprint of the whole seat is the default spread, matrix for matrix
    a, b = _pad_uy_group(tracks["default"]), _pad_uy_group(tracks["seat"])
    assert np.array_equal(a.group.dofs, b.group.dofs) and np.array_equal(a.K, b.K)
    # (0, 0): one seat node per pad, the one under the rail centre line at the sleeper centre
    pt = _pad_uy_group(tracks["point"])
    assert pt.group.dofs.shape[1] == 2
    node = (pt.group.dofs[:, 1] - tracks["point"].soil.offset) // 3
    xyz = mesh.points[node]
    assert np.allclose(xyz[:, 0], mesh.sleeper_x) and np.allclose(xyz[:, 1], 0.0)
    assert np.allclose(xyz[:, 2], mesh.rail_z[0])
    # the spring is k_p between the rail node and that node: k B^T B with B = [-1, 1]
    assert np.allclose(pt.K[0], p.pad_stiffness * np.array([[1, -1], [-1, 1]]))
    # the pad-force operator follows: compression = seat node - rail node
    assert np.array_equal(tracks["point"].pads[0].coeffs, np.tile([-1.0, 1.0], (node.size, 1)))
    assert tracks["default"].pads[0].coeffs.shape[1] == 1 + 9  # 3 x 3 seat nodes (coarse)
    with pytest.raises(FemError):
        build_track3d(DofMap(), mesh, p, pad_footprint=(-0.1, 0.1))


def test_variant_materials_and_params():
    p = RunConfig().track
    v = sps.VARIANTS["ballast_nu_0.3"]
    m = v.materials(v.params(p))
    nus = {t.name: t.solid.nu for t in m.table.values()}
    assert nus == {"sleeper": 0.2, "ballast": 0.3, "subgrade": 0.3}
    # the default Poisson ratios of the example are those of Materials.from_params
    base = {t.name: t.solid.nu for t in Materials.from_params(p).table.values()}
    assert {t.name: t.solid.nu for t in sps.BASELINE.materials(p).table.values()} == base
    assert sps.VARIANTS["sleeper_E_x2"].params(p).sleeper_modulus == 2 * p.sleeper_modulus
    # the tall sleeper keeps Table 3's mass: 0.22 m x 0.3 m x 2.6 m x rho = 2 m_t
    rho = sps.VARIANTS["sleeper_h_0.22"].params(p).sleeper_density
    assert 0.22 * 0.3 * 2.6 * rho == pytest.approx(2 * p.half_sleeper_mass)
    with pytest.raises(ValueError, match="unknown variants"):
        sps.run_study(["no_such_variant"])


@pytest.mark.slow
def test_main_small_study(tmp_path):
    # coarse 12 m track (the coarse preset's length; 6 m is so short that the reflections
    # of the free rail ends make the 150-400 Hz hump lumpy), 150-450 Hz in 2 Hz steps, the
    # baseline and two variants: 16-19 s with one BLAS thread beside another job (slow:
    # close to 20 s on the shared machine)
    out = tmp_path / "sps"
    res = sps.main(
        [
            "--mesh",
            "coarse",
            "--length",
            "12",
            "--fmin",
            "150",
            "--fmax",
            "450",
            "--df",
            "2",
            "--variants",
            "pad_k_x1.3",
            "sleeper_E_x2",
            "--out",
            str(out),
        ]
    )
    assert list(res["variants"]) == ["baseline", "pad_k_x1.3", "sleeper_E_x2"]
    data = json.loads((out / "second_peak_sensitivity.json").read_text())
    table = (out / "second_peak_sensitivity.md").read_text().splitlines()
    assert len(table) == 2 + 3 and table[2].startswith("| `baseline` |")
    assert (out / "second_peak_sensitivity.csv").read_text().startswith("frequency_hz,baseline_")
    v = data["variants"]
    second = {k: r["peaks_hz"]["second"] for k, r in v.items()}
    # the band excludes 40-150 Hz: no first peak, reported as null
    assert all(r["peaks_hz"]["first"] is None for r in v.values())
    # baseline: 244.3 Hz measured on this mesh (90 m default 238.7 Hz); +-15 % leaves room
    # for the coarse mesh, not for another resonance
    assert 210.0 < second["baseline"] < 280.0
    # a 30 % stiffer pad raises the rail-on-pad resonance: sqrt(1.3) - 1 = +14 % for a mass
    # on the pad spring; measured +28 % (the hump's upper part takes over). The reduced
    # model's error (1e-3) and the parabola on 2 Hz samples move a maximum by < 0.5 %.
    assert 0.05 < v["pad_k_x1.3"]["change"]["second"] < 0.40
    # a stiffer sleeper stiffens the pad's support: measured +2.1 %; > +1 % fails if the
    # modulus did not reach the sleeper cells (then the change is 0 to the last digit)
    assert 0.01 < v["sleeper_E_x2"]["change"]["second"] < 0.10
    assert v["baseline"]["change"]["second"] == 0.0


def test_hump_range():
    f = np.arange(200.0, 300.0, 1.0)
    h = 1.0 / (1.0 + ((f - 250.0) / 20.0) ** 2)  # 95 % at |f - 250| = 20 sqrt(1/0.95 - 1)
    lo, hi = sps.hump_range(f, h, 250.3)
    assert (lo, hi) == (246.0, 254.0)  # 4.59 Hz either side, on the 1 Hz grid
    assert all(np.isnan(sps.hump_range(f, h, float("nan"))))
