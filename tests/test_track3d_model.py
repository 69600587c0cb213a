"""3D track model (coarse mesh): matrix properties, static deflection vs 2D, reduced receptance."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from railvti.fem.solvers import Backend, factorize
from railvti.mesh.trackmesh import MeshPreset, Rail, Region

from railvti.analysis.receptance import reduced_model
from railvti.analysis.static import LoadPoint, axle_load, build_track3d_model, static3d
from railvti.config import RunConfig, Track3DOptions
from railvti.signals import detect_peaks

COARSE = RunConfig(track3d=Track3DOptions(mesh=MeshPreset.COARSE))

#: 3D/2D static deflection ratio on the 90 m ``default`` mesh (1.18816 / 1.05465 mm, measured;
#: railvti.analysis.receptance)
RATIO_DEFAULT = 1.1266


@pytest.fixture(scope="module")
def track():
    return build_track3d_model(COARSE)


def test_matrices_symmetric(track):
    for A in (track.M, track.C, track.K):
        # round-off of the symmetrised element matrices only
        assert abs(A - A.T).max() <= 1e-12 * abs(A).max()


def test_stiffness_positive_definite(track):
    # CHOLMOD raises SolverError if K is not positive definite
    F = factorize(track.K, Backend.CHOLMOD)
    u = F.solve(np.ones(track.n_dofs))
    assert np.all(np.isfinite(u))


def test_rail_interpolation_reproduces_nodes(track):
    u = np.random.default_rng(0).standard_normal(track.n_dofs)
    t3 = track.track  # the Track3D of the assembled model
    x = t3.rail_x[1:-1]
    dofs, N = t3.rail(Rail.LEFT).interpolation(x)
    # shape functions are interpolating at nodes: exact up to round-off
    np.testing.assert_allclose(
        np.einsum("mk,mk->m", N, u[dofs]),
        t3.rail_vertical(u, Rail.LEFT)[1:-1],
        rtol=1e-12,
        atol=1e-12,
    )


def test_static_deflection_close_to_2d():
    res = static3d(COARSE, load=85e3, point=LoadPoint.MIDSPAN, out_fields=False)
    ratio = res.max_deflection / res.extra["deflection_2d_m"]
    print(
        f"3D {res.max_deflection * 1e3:.4f} mm, 2D {res.extra['deflection_2d_m'] * 1e3:.4f} mm,"
        f" ratio {ratio:.4f}"
    )
    # paper: 2D and 3D "very close"; the 3D continuum is 13 % softer than the 2D springs.
    # Reference: the ratio computed on the finer 90 m default mesh; the 12 m coarse mesh
    # differs from it by its discretisation (and length) error, measured +1.2 % (1.2028
    # against 1.1882 mm): 2 % (the mesh-convergence criterion) covers it and
    # still catches any change of the model's stiffness above that size
    assert ratio == pytest.approx(RATIO_DEFAULT, rel=2e-2)
    # symmetric axle load: both rails deflect equally (round-off of the direct solve)
    assert res.extra["deflection_right_rail_m"] == pytest.approx(res.max_deflection, rel=1e-8)
    # vertical equilibrium: the pads carry the wheel load (pads' share, 1e-6 round-off)
    assert res.pad_forces.sum() == pytest.approx(85e3, rel=1e-6)


def _direct(track, f, d, fr):
    """Independent reference: SuperLU on the full complex dynamic stiffness."""
    w = 2 * np.pi * fr
    A = (track.K - w * w * track.M + 1j * w * track.C).tocsc()
    lu = spla.splu(
        A, permc_spec="MMD_AT_PLUS_A", options={"SymmetricMode": True}, diag_pivot_thresh=0.0
    )
    return lu.solve(f.astype(complex))[d]


# slow on a busy machine: 20 s measured with other jobs on the 2 cores (2.5 s with
# OPENBLAS_NUM_THREADS=1: SuperLU's BLAS threads contend with the other jobs)
@pytest.mark.slow
def test_symmetric_subspace_is_exact(track):
    T = track.track.symmetric_basis()
    # orthonormal columns, up to round-off
    assert abs(T.T @ T - sp.eye(T.shape[1])).max() < 1e-12
    # both mirror planes: about a quarter of the DOFs
    assert 0.2 < T.shape[1] / track.n_dofs < 0.3
    f, _, d = axle_load(track, LoadPoint.MIDSPAN, -1.0)
    # the centred axle load is symmetric: T T^T f = f (round-off)
    np.testing.assert_allclose(T @ (T.T @ f), f, atol=1e-14)
    w = 2 * np.pi * 273.0
    A = (track.K - w * w * track.M + 1j * w * track.C).tocsc()
    us = T @ spla.spsolve((T.T @ A @ T).tocsc(), T.T @ f.astype(complex))
    # an exact restriction for a symmetric load: only round-off of two direct solves
    assert abs(us[d] - _direct(track, f, d, 273.0)) < 1e-9 * abs(us[d])


@pytest.mark.slow
def test_reduced_receptance_vs_direct(track):
    f, _, d = axle_load(track, LoadPoint.MIDSPAN, -1.0)
    red = reduced_model(track, f, output_dof=d)
    freqs = [10.0, 74.0, 273.0, 500.0, 1050.0, 2000.0]
    Hr = red.response(freqs, d)
    for fr, h in zip(freqs, Hr, strict=True):
        href = _direct(track, f, d, fr)
        err = abs(h - href) / abs(href)
        print(f"{fr:7.1f} Hz |H| = {abs(href):.4e} m/N, reduced-model error {err:.2e}")
        # the brief's target: the reduced model reproduces the full model within 1 %
        assert err < 1e-2
    # the refinement ended on its own test, within the default budget of 80 shifts
    assert red.stats.converged and red.stats.max_error < 1e-3, red.stats
    assert red.stats.shifts <= 80
    sweep = np.concatenate([np.arange(1.0, 501.0, 2.0), np.arange(502.0, 2001.0, 4.0)])
    peaks = detect_peaks(sweep, np.abs(red.response(sweep, d)))
    print("3D receptance peaks (coarse):", peaks, "Hz; paper 74/273/1050 Hz")
    assert peaks.size > 0


def test_static_stress_field_carries_the_axle_load(tmp_path):
    # the stress written to static.vtu: every horizontal subgrade layer carries the axle
    # (2 x 85 kN); the side infinite elements take a little by shear
    res = static3d(COARSE, load=85e3)
    tr, m = res.track, res.track.mesh
    s = tr.cell_stress(res.u)
    assert s.shape == (m.n_cells, 6)
    X = m.points[m.cells]
    yc = X[:, :, 1].mean(axis=1)
    layers = np.unique(np.round(yc[m.region == Region.SUBGRADE], 9))
    for y in layers[-2:]:  # the two layers under the formation
        sel = np.abs(yc - y) < 1e-9
        area = np.ptp(X[sel][:, :, 0], axis=1) * np.ptp(X[sel][:, :, 2], axis=1)
        F = float(np.sum(s[sel, 1] * area))
        # centre-point rule on cells whose stress varies linearly across them: 2 %
        assert F == pytest.approx(-2 * 85e3, rel=2e-2)
    path = res.write_static_vtu(tmp_path / "static.vtu")
    import meshio

    back = meshio.read(path)
    key = next(k for k in back.cell_data if "stress" in k)
    np.testing.assert_allclose(back.cell_data[key][0], s, rtol=1e-6, atol=1e-3)


# slow on a busy machine: 56 s measured with other jobs on the 2 cores (1.2 s with
# OPENBLAS_NUM_THREADS=1), six complex factorisations
@pytest.mark.slow
def test_reduced_model_keeps_to_its_shift_budget(track):
    """``max_shifts`` bounds the factorisations even when a refinement round would
    double them; the model then says it did not converge (``max_error`` None, which
    JSON can hold) instead of reporting an error it never measured."""
    f, _, d = axle_load(track, LoadPoint.MIDSPAN, -1.0)
    # 4 shifts over 1-2000 Hz leave every interval above tol = 1e-3, so 3 midpoints are
    # asked for; a budget of 6 allows 2 of them
    red = reduced_model(track, f, output_dof=d, n_initial=4, max_shifts=6)
    assert red.stats.shifts == 6, red.stats.shift_hz
    assert not red.stats.converged and red.stats.max_error is None
    assert len(red.stats.midpoint_errors) == 2
    # the model keeps the basis of the symmetric part and the sparse T, not the dense T V
    assert red.V.shape == (red.stats.reduced_dofs, red.basis_size)
    assert red.n_dofs == track.n_dofs and red.stats.reduced_dofs < track.n_dofs / 3
    y = red.solve(273.0)
    u = red.field(y)
    assert u.shape == (track.n_dofs,) and np.iscomplexobj(u)
    # the full field at the output DOF is its row of T V times y (round-off)
    assert red.row(d) @ y == pytest.approx(u[d], rel=1e-12)
    assert red.response([273.0], d)[0] == pytest.approx(u[d], rel=1e-9)
