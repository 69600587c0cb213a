"""3D receptance on a short track of the ``default`` mesh density: reduced model vs direct
solves and the resonances of Fig. 5 (slow; the measured 90 m results are in
docs/receptance3d.md)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as spla
from railvti.mesh.trackmesh import Boundary, MeshPreset

from railvti.analysis.receptance import receptance3d
from railvti.analysis.static import LoadPoint, axle_load
from railvti.config import RunConfig, Track3DOptions
from railvti.track.params import TrackParams

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def short_default():
    # 12 m of the default cross-section and density, infinite elements on all five faces
    freqs = np.concatenate([np.arange(1.0, 501.0, 1.0), np.arange(502.0, 2001.0, 2.0)])
    cfg = RunConfig(
        track=TrackParams(length=12.0), track3d=Track3DOptions(infinite_boundaries=tuple(Boundary))
    )
    return receptance3d(cfg, frequencies=freqs, tol=2e-3)


def test_reduced_matches_full_direct_solves(short_default):
    res = short_default
    tr = res.track_model
    f, _, d = axle_load(tr, LoadPoint.MIDSPAN, -1.0)
    freqs = [20.0, 74.0, 238.0, 600.0, 1050.0]
    Hr = res.reduced.response(freqs, d)
    for fr, h in zip(freqs, Hr, strict=True):
        w = 2 * np.pi * fr
        A = (tr.K - w * w * tr.M + 1j * w * tr.C).tocsc()
        lu = spla.splu(
            A, permc_spec="MMD_AT_PLUS_A", options={"SymmetricMode": True}, diag_pivot_thresh=0.0
        )
        # independent reference: full system (no symmetry reduction, no projection)
        href = lu.solve(f.astype(complex))[d]
        err = abs(h - href) / abs(href)
        print(f"{fr:7.1f} Hz |H| = {abs(href):.4e} m/N, error {err:.2e}")
        # the target: within 1 % of the direct complex solve
        assert err < 1e-2


def test_pinned_pinned_and_sleeper_resonances(short_default):
    p = np.asarray(short_default.peaks_hz)
    print("peaks (12 m, default density):", p)
    # paper Fig. 5: pinned-pinned resonance at 1050 Hz (rail bending between sleepers,
    # lambda = 2 x 0.6 m): a model property, +-10 % band
    assert np.any(np.abs(p - 1050.0) < 105.0)
    # paper Fig. 5: 273 Hz (rail-on-pads / sleeper mode); the 3D model puts it lower,
    # measured 246 Hz on the 90 m model: +-20 % band around the paper's value
    assert np.any(np.abs(p - 273.0) < 0.2 * 273.0)


def test_static_deflection_converges_from_default_to_fine():
    # What a user reads from `railvti static --model 3d` must converge under refinement:
    # `fine` splits every `default` element in two (nested), so the track can only get
    # softer (measured on 6 m with infinite elements on all faces: 1.2714 -> 1.2849 mm,
    # +1.06 %; on 12 m +1.1 %). 2 % is the convergence criterion.
    from railvti.analysis.static import static3d

    out = []
    for mesh in (MeshPreset.DEFAULT, MeshPreset.FINE):
        cfg = RunConfig(
            track=TrackParams(length=6.0),
            track3d=Track3DOptions(mesh=mesh, infinite_boundaries=tuple(Boundary)),
        )
        out.append(static3d(cfg).max_deflection)
    assert out[0] < out[1] < 1.02 * out[0]
