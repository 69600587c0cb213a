"""railvti.fem.reduction on a small synthetic damped system: a 200-DOF spring-mass chain
against direct complex solves (fast)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from railvti.fem.errors import FemError
from railvti.fem.frequency import frequency_response
from railvti.fem.reduction import ReducedModel, SchurSweep, rational_krylov_model

N = 200


@pytest.fixture(scope="module")
def chain():
    """Fixed-free chain of 200 masses (1 kg) and springs (1e6 N/m, +-30 % random), Rayleigh
    damping plus one discrete dashpot (non-proportional): 41 modes below 100 Hz."""
    rng = np.random.default_rng(1)
    k = 1e6 * (1.0 + 0.3 * rng.uniform(-1.0, 1.0, N))  # spring i joins mass i-1 (ground) to i
    m = 1.0 + 0.2 * rng.uniform(-1.0, 1.0, N)
    main = k + np.append(k[1:], 0.0)
    K = sp.diags([main, -k[1:], -k[1:]], [0, 1, -1], format="csc")
    M = sp.diags(m, format="csc")
    C = (2.0 * M + 2e-5 * K).tolil()
    C[N // 3, N // 3] += 50.0  # a dashpot to ground
    C = C.tocsc()
    f = np.zeros(N)
    f[N - 1] = 1.0  # tip load
    c = np.zeros(N)
    c[N // 2] = 1.0  # output inside the chain (not collocated)
    return K, M, C, f, c


def test_reduced_matches_direct_solves(chain):
    K, M, C, f, c = chain
    tol = 1e-4
    red = rational_krylov_model(
        K, M, C, f, c, fmin=1.0, fmax=100.0, n_initial=6, n_moments=4, tol=tol
    )
    assert red.stats.converged and red.stats.max_error < tol, red.stats
    assert red.stats.reduced_dofs == N and red.stats.shifts <= 80
    # a real orthonormal basis (round-off of the twice-repeated Gram-Schmidt)
    assert np.isrealobj(red.V)
    assert abs(red.V.T @ red.V - np.eye(red.basis_size)).max() < 1e-12
    assert red.basis_size < N  # an actual reduction
    # independent reference: one direct complex solve per frequency, on a grid that
    # is not the shifts (every 0.37 Hz, through the ~40 resonances of the band)
    freqs = np.arange(1.05, 100.0, 0.37)
    href = frequency_response(M, C, K, f, freqs, [N // 2])[:, 0]
    hr = red.response(freqs, N // 2)
    err = np.abs(hr - href) / np.abs(href)
    # tol bounds the checked midpoints only; on this grid the measured maximum is 3.7e-8
    # (15 shifts, basis 76)
    assert err.max() < tol, (freqs[np.argmax(err)], err.max())
    # the full field: every DOF, as the direct solve gives it, at a resonance-rich 61.3 Hz
    u = red.field(red.solve(61.3))
    w = 2 * np.pi * 61.3
    ue = spla.spsolve((K - w * w * M + 1j * w * C).tocsc(), f.astype(complex))
    # measured 2e-13 (the field converges with the output here)
    assert np.linalg.norm(u - ue) < tol * np.linalg.norm(ue)


def _error_near_shift(red, K, M, C, f, d, df):
    fr = red.stats.shift_hz[0] + df
    h = red.response([fr], d)[0]
    href = frequency_response(M, C, K, f, [fr], [d])[0, 0]
    return abs(h - href) / abs(href)


def test_hermite_interpolation_at_the_shifts(chain):
    """With ``q = n_moments = 2`` the model matches ``u`` and ``du/dw`` at each shift: the
    output error is round-off at a shift and O(df^q) next to it, O(df^2q) when the output
    is collocated with the load (the variational case of the module docstring)."""
    K, M, C, f, c = chain
    errs = {}
    for name, out, d, dfs in (
        ("apart", c, N // 2, (0.05, 0.025)),
        ("collocated", f, N - 1, (0.2, 0.1)),
    ):
        red = rational_krylov_model(
            K, M, C, f, out, fmin=10.0, fmax=20.0, n_initial=2, n_moments=2, tol=1.0
        )
        # shifts 10 and 20 Hz, and the midpoint checked (and added) once
        assert red.stats.shifts == 3 and red.stats.shift_hz[0] == pytest.approx(10.0)
        assert _error_near_shift(red, K, M, C, f, d, 0.0) < 1e-10
        errs[name] = [_error_near_shift(red, K, M, C, f, d, df) for df in dfs]
    # halving df: measured ratios 3.7 (2^q = 4) and 12 (2^2q = 16; the error, 1e-8 at
    # df = 0.1 Hz, nears the 1e-10 round-off floor of the basis there)
    r = {k: e[0] / e[1] for k, e in errs.items()}
    assert 3.0 < r["apart"] < 5.0, errs
    assert r["collocated"] > 10.0, errs


def test_schur_sweep_equals_dense_solves(chain):
    K, M, C, f, c = chain
    red = rational_krylov_model(
        K, M, C, f, c, fmin=1.0, fmax=50.0, n_initial=4, n_moments=3, tol=1e-2
    )
    cr = red.output(c)
    freqs = [3.3, 17.0, 42.5]
    hs = SchurSweep(red.Kr, red.Mr, red.Cr, red.fr).output(cr, freqs)
    hd = [cr @ red.solve(fr) for fr in freqs]
    # the Schur form and k x k dense solves agree to round-off
    np.testing.assert_allclose(hs, hd, rtol=1e-9)
    np.testing.assert_allclose(red.response(freqs, N // 2), hs, rtol=1e-12)


def test_embedding_rows_fields_outputs():
    """``T`` kept sparse: ``row``, ``field`` and ``output`` equal the dense ``T V`` products."""
    rng = np.random.default_rng(2)
    n, m, k = 60, 25, 7
    T = sp.random(n, m, density=0.1, random_state=3, format="csc")
    V = np.linalg.qr(rng.standard_normal((m, k)))[0]
    eye = np.eye(k)
    red = ReducedModel(V, eye, eye, eye, np.ones(k), stats=None, T=T)
    TV = T @ V
    assert red.basis_size == k and red.n_dofs == n
    for d in (0, 17, n - 1):
        np.testing.assert_allclose(red.row(d), TV[d], rtol=1e-14, atol=1e-15)
    y = rng.standard_normal(k) + 1j * rng.standard_normal(k)
    np.testing.assert_allclose(red.field(y), TV @ y, rtol=1e-13, atol=1e-15)
    cvec = rng.standard_normal(n)
    np.testing.assert_allclose(red.output(cvec) @ y, cvec @ (TV @ y), rtol=1e-12)
    with pytest.raises(FemError):
        red.row(n)
    with pytest.raises(FemError):
        red.output(np.ones(m))


def test_shift_budget_and_input_errors(chain):
    K, M, C, f, c = chain
    # 3 shifts over 1-100 Hz leave both intervals above tol; a budget of 4 checks one
    red = rational_krylov_model(
        K, M, C, f, c, fmin=1.0, fmax=100.0, n_initial=3, n_moments=2, tol=1e-6, max_shifts=4
    )
    assert red.stats.shifts == 4 and len(red.stats.midpoint_errors) == 1
    assert not red.stats.converged and red.stats.max_error is None
    with pytest.raises(FemError):
        rational_krylov_model(K, M, C, f[:-1], c)
    with pytest.raises(FemError):
        rational_krylov_model(K, M, C, f, c, fmin=0.0)
    with pytest.raises(FemError):
        rational_krylov_model(K, M, C, f, c, n_initial=1)
