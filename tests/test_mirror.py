"""Mirror-symmetric matrices factorised as their two halves (``railvti.fem.mirror``)."""

import numpy as np
import pytest
import scipy.sparse as sp
from hht_loop import advance
from railvti.fem.errors import FemError
from railvti.fem.hht import HHT, HHTParameters
from railvti.fem.mirror import (
    MirrorFactor,
    check_mirror_symmetric,
    factorize_mirrored,
    mirror_bases,
    validate_mirror,
)
from railvti.fem.solvers import factorize


def _mirror(n_pairs: int, n_plus: int, n_minus: int, seed: int = 0):
    """A random mirror: ``n_pairs`` swapped pairs (random signs, equal within a pair),
    and fixed points of sign +1 and -1, in shuffled order."""
    rng = np.random.default_rng(seed)
    n = 2 * n_pairs + n_plus + n_minus
    order = rng.permutation(n)
    a, b = order[:n_pairs], order[n_pairs : 2 * n_pairs]
    p = np.arange(n)
    p[a], p[b] = b, a
    s = np.ones(n)
    flip = rng.random(n_pairs) < 0.5
    s[a[flip]] = s[b[flip]] = -1.0
    s[order[2 * n_pairs + n_plus :]] = -1.0
    return p, s


def _q(p, s):
    n = p.size
    return sp.csr_matrix((s, (np.arange(n), p)), shape=(n, n))


def _symmetric_spd(p, s, seed: int = 1):
    n = p.size
    rng = np.random.default_rng(seed)
    B = sp.random(n, n, density=0.1, random_state=rng)
    A0 = B @ B.T + n * sp.eye(n)
    Q = _q(p, s)
    return sp.csc_matrix(0.5 * (A0 + Q @ A0 @ Q.T))


def test_the_bases_are_orthonormal_and_split_the_space():
    p, s = _mirror(20, 3, 4)
    Ts, Ta = mirror_bases((p, s), p.size)
    assert Ts.shape == (p.size, 23) and Ta.shape == (p.size, 24)
    T = sp.hstack([Ts, Ta]).toarray()
    # [Ts Ta] is orthogonal: round-off of 1/sqrt(2)^2 only
    np.testing.assert_allclose(T.T @ T, np.eye(p.size), atol=1e-15)
    Q = _q(p, s)
    np.testing.assert_allclose((Q @ Ts).toarray(), Ts.toarray(), atol=0)
    np.testing.assert_allclose((Q @ Ta).toarray(), -Ta.toarray(), atol=0)


def test_the_halves_solve_as_the_full_factor():
    p, s = _mirror(40, 5, 6)
    A = _symmetric_spd(p, s)
    full, half = factorize(A), factorize_mirrored(A, (p, s))
    assert isinstance(half, MirrorFactor) and half.n == A.shape[0]
    rng = np.random.default_rng(2)
    b, B = rng.standard_normal(A.shape[0]), rng.standard_normal((A.shape[0], 5))
    # both are backward stable for a matrix of condition ~10: 1e-12 is round-off
    np.testing.assert_allclose(half.solve(b), full.solve(b), rtol=1e-12, atol=0)
    np.testing.assert_allclose(half(B), full(B), rtol=1e-12, atol=0)
    assert half.n_solves == 6  # columns of the full system, not of the halves
    assert half.nnz_factor() == sum(h.nnz_factor() for h in half.halves) > 0
    with pytest.raises(FemError, match="rows"):
        half.solve(b[:-1])


def test_a_matrix_without_the_symmetry_is_refused_by_name():
    p, s = _mirror(10, 2, 2)
    A = _symmetric_spd(p, s).tolil()
    i = int(np.flatnonzero(p != np.arange(p.size))[0])
    A[i, i] *= 1.01  # one diagonal entry no longer equals its image's
    with pytest.raises(FemError, match="the test matrix is not symmetric under the mirror"):
        check_mirror_symmetric(sp.csc_matrix(A), (p, s), "the test matrix")
    with pytest.raises(FemError, match="not symmetric under the mirror"):
        factorize_mirrored(sp.csc_matrix(A), (p, s))


def _first_pair(p):
    return int(np.flatnonzero(p != np.arange(p.size))[0])


@pytest.mark.parametrize(
    "change, match",
    [
        (lambda p, s: (np.roll(p, 1), s), "must be an involution"),
        (
            lambda p, s: (p, np.where(np.arange(p.size) == 0, 2.0, s)),
            "must be \\+1 or -1, got 2 at DOF 0",
        ),
        (
            lambda p, s: (p, np.where(np.arange(p.size) == _first_pair(p), -s, s)),
            "must agree within a pair",
        ),
        (lambda p, s: (p[:-1], s[:-1]), "of shape \\(14,\\)"),
        (lambda p, s: (p.astype(float), s), "integer p"),
    ],
)
def test_what_is_not_a_mirror_is_refused(change, match):
    p, s = _mirror(6, 1, 1)
    with pytest.raises(FemError, match=match):
        validate_mirror(change(p, s), p.size)


def test_hht_on_the_halves_steps_as_on_the_full_factor():
    # a random mirror-symmetric system under a constant load, 100 steps
    p, s = _mirror(30, 4, 4, seed=5)
    K = _symmetric_spd(p, s, seed=6)
    m = np.random.default_rng(10).uniform(0.5, 2.0, p.size) * 1e-3
    M = sp.csc_matrix(sp.diags(0.5 * (m + m[p])))  # a lumped mass with the mirror's symmetry
    C = sp.csc_matrix(1e-4 * K)
    f = np.random.default_rng(7).standard_normal(p.size)
    runs, factors = [], []
    for mirror in (None, (p, s)):
        integ = HHT(M, C, K, 1e-3, HHTParameters(-0.1), mirror=mirror)
        st = integ.initial_state(np.zeros(p.size), load=f)
        runs.append(advance(integ, st, 100, f))
        factors.append(type(integ.factor).__name__)
    assert factors == ["Factor", "MirrorFactor"]
    scale = np.max(np.abs(runs[0].u))
    # 100 steps of a stable scheme, each backward stable: the states agree to ~1e-13
    np.testing.assert_allclose(runs[1].u, runs[0].u, rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(runs[1].a, runs[0].a, rtol=0, atol=1e-11 * np.max(np.abs(runs[0].a)))


def test_hht_refuses_a_mirror_the_matrices_do_not_have():
    p, s = _mirror(8, 1, 1)
    K = _symmetric_spd(p, s).tolil()
    i = int(np.flatnonzero(p != np.arange(p.size))[0])
    K[i, i] *= 2.0
    K = sp.csc_matrix(K)
    with pytest.raises(FemError, match="HHT effective matrix .* not symmetric under the mirror"):
        HHT(sp.eye(p.size, format="csc"), 0 * K, K, 1e-3, mirror=(p, s))


def _unit_dof_choice(p, s):
    """Both DOFs of a pair, a fixed point of each sign, and a repeat."""
    i = _first_pair(p)
    fixed = p == np.arange(p.size)
    plus, minus = np.flatnonzero(fixed & (s > 0))[0], np.flatnonzero(fixed & (s < 0))[0]
    return np.array([i, p[i], plus, minus, i])


def test_unit_columns_of_the_halves_equal_the_full_inverse():
    p, s = _mirror(25, 3, 3, seed=8)
    A = _symmetric_spd(p, s, seed=9)
    Ainv = np.linalg.inv(A.toarray())
    d = _unit_dof_choice(p, s)
    for fac in (factorize(A), factorize_mirrored(A, (p, s))):
        X = fac.unit_columns(d, width=6)
        assert X.shape == (p.size, 6)
        # condition ~10: round-off of the solves
        np.testing.assert_allclose(
            X[:, :5], Ainv[:, d], rtol=1e-12, atol=1e-15 * np.abs(Ainv).max()
        )
        assert np.all(X[:, 5:] == 0.0)  # the padding: zero right-hand sides
        with pytest.raises(FemError, match="width"):
            fac.unit_columns(d, width=3)


def test_a_column_of_the_halves_has_the_same_bits_whatever_is_solved_with_it():
    # what a resumed run relies on (docs/theory.md, checkpoint and restart): a column
    # solved in another block of the same parity, or as its image's, is bit for bit
    # the same; a mesh large enough for CHOLMOD's supernodal solve
    from railvti.fem.coupling import InverseColumns

    nx = 24
    lap = sp.diags([-1.0, 2.05, -1.0], [-1, 0, 1], shape=(nx, nx))
    A = sp.csc_matrix(sp.kronsum(sp.kronsum(lap, lap), lap))  # 3D grid, 13 824 DOFs
    n = A.shape[0]
    idx = np.arange(n).reshape(nx, nx, nx)
    p = idx[:, :, ::-1].ravel()  # the mirror z -> -z of the grid
    s = np.ones(n)
    fac = factorize_mirrored(A, (p, s))
    d = int(idx[3, 5, 2])
    alone = fac.unit_columns([d, int(idx[9, 9, 9])])[:, 0]
    other = fac.unit_columns([int(idx[1, 2, 3]), d, int(idx[20, 1, 7]), int(idx[4, 4, 0])])
    assert np.array_equal(other[:, 1], alone)
    # the cache's columns: a DOF and its image from the same half columns, whichever
    # came first, and the same bits in another cache that solved other ones with them
    cache = InverseColumns(fac)
    col = cache.combine([d], [1.0])
    np.testing.assert_allclose(col, alone, rtol=1e-13, atol=1e-16 * np.abs(alone).max())
    image = cache.combine([int(p[d])], [1.0])
    assert np.array_equal(image, s[p[d]] * s * col[p])
    other = InverseColumns(fac)
    other.prefetch([int(idx[1, 2, 3]), int(p[d]), int(idx[20, 1, 7])])
    assert np.array_equal(other.combine([d], [1.0]), col)


def test_the_threaded_row_halves_give_the_products_bit_for_bit(monkeypatch):
    import railvti.fem.hht as hht

    p, s = _mirror(40, 2, 2, seed=11)
    K = _symmetric_spd(p, s, seed=12)
    M, C = sp.csc_matrix(sp.eye(p.size) * 1e-3), sp.csc_matrix(1e-4 * K)
    rng = np.random.default_rng(13)
    u, v, a = rng.standard_normal((3, p.size))
    serial = HHT(M, C, K, 1e-3).products(u, v, a)
    monkeypatch.setattr(hht, "_THREADED_NNZ", 0)  # every product on two threads
    integ = HHT(M, C, K, 1e-3)
    threaded = integ.products(u, v, a)
    # each row of a CSR product is one serial sum, whichever thread computes it
    assert np.array_equal(threaded, serial)
    r, upper, lower = integ._halves(integ.K)
    assert 0 < r < p.size and upper.nnz + lower.nnz == integ.K.nnz
    # the halves are views of the matrix's arrays, not copies
    assert all(np.shares_memory(h.data, integ.K.data) for h in (upper, lower))


def test_the_halves_solve_with_the_bits_of_the_sparse_products_and_into_out():
    """solve() maps to the halves and back in one pass each way: the bits of
    ``Ts Fs^-1 Ts^T b + Ta Fa^-1 Ta^T b`` with scipy's products, into ``out`` if given."""
    p, s = _mirror(40, 5, 6)
    A = _symmetric_spd(p, s)
    half = factorize_mirrored(A, (p, s))
    (Fs, Fa), (Ts, Ta) = half.halves, half.bases
    rng = np.random.default_rng(3)
    n = A.shape[0]
    for b in (
        rng.standard_normal(n),
        rng.standard_normal((n, 3)),
        np.asfortranarray(rng.standard_normal((n, 3))),
    ):
        ref = Ts @ Fs.solve(Ts.T @ b) + Ta @ Fa.solve(Ta.T @ b)
        # the same sums in the same order (scipy's x86-64 builds do not fuse them to FMAs)
        np.testing.assert_array_equal(half.solve(b), ref)
        for order in "CF":
            out = np.empty(b.shape, order=order)
            assert half.solve(b, out=out) is out
            np.testing.assert_array_equal(out, ref)
    full = factorize(A)
    out = np.empty((n, 3), order="F")
    b = rng.standard_normal((n, 3))
    before = full.n_solves
    assert full.solve(b, out=out) is out
    assert full.n_solves == before + 3
    np.testing.assert_array_equal(out, full.solve(b))
    # a complex b: its real and imaginary parts, counted as the columns asked for
    z = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    before = half.n_solves
    np.testing.assert_allclose(half.solve(z), full.solve(z), rtol=1e-12, atol=0)
    assert half.n_solves == before + 1
    for f in (half, full):
        with pytest.raises(FemError, match="shape"):
            f.solve(b, out=np.empty((n, 2)))
        with pytest.raises(FemError, match="a real right-hand side.* complex128 b"):
            f.solve(z, out=np.empty(n))


@pytest.mark.parametrize("k", [1, 2])
def test_a_half_of_one_dof_solves_as_the_full_factor(k):
    """A (1, k) half is C- and F-contiguous at once; the map back takes it with the
    other half's (2, k) block, read-only or not."""
    p, s = np.array([2, 1, 0]), np.ones(3)
    A = sp.csc_matrix(np.array([[4.0, 1.0, 0.5], [1.0, 5.0, 1.0], [0.5, 1.0, 4.0]]))
    half = factorize_mirrored(A, (p, s))
    assert sorted(h.n for h in half.halves) == [1, 2]
    b = np.arange(1.0, 3 * k + 1).reshape(3, k)
    b.flags.writeable = False
    np.testing.assert_allclose(half.solve(b), np.linalg.solve(A.toarray(), b), rtol=1e-13)
