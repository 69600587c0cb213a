"""The compiled HHT loops against the formulas they fuse, written in numpy."""

import numpy as np
import pytest
import scipy.sparse as sp
from railvti.fem.errors import FemError
from railvti.fem.kernels import (
    BLOCK,
    CHUNK,
    expand_parts,
    gather_rows,
    max_abs_difference,
    rhs_many,
    update_many,
)

# two and a half blocks, so that the last one is partial
N = 2 * BLOCK + BLOCK // 2
C0, DT, H, GA, AL, AR, BR, C1 = 2.6e7, 2e-4, 1.1e-8, 0.55, -0.05, 23.445, 9.95e-5, 1.4e4
COEFS = np.array([C0, DT, H, GA, AL, AR, BR, C1])


def _batch(rng, k):
    """Solved displacements, products, right-hand sides, states and coupling forces."""
    X, B = (np.asfortranarray(rng.standard_normal((N, k))) for _ in range(2))
    MX, R0, R1, R2 = (rng.standard_normal((N, k)) for _ in range(4))  # row-major
    states = [
        tuple(rng.standard_normal(N) for _ in range(3)) + (rng.standard_normal((7, N)),)
        for _ in range(k)
    ]
    return X, MX, (R0, R1, R2), B, states, [rng.standard_normal(N) for _ in range(k)]


def _outputs(k):
    return [(np.empty(N), np.empty(N), np.empty(N), np.empty((7, N))) for _ in range(k)]


def _reference(x, mx, r0, r1, r2, b, u, v, a, P, fc, aR=AR, bR=BR):
    """The update as separate numpy operations, in the order of the module's formulas."""
    a1 = C0 * (((x - u) - DT * v) - H * a)
    v1 = (v + DT * (1 - GA) * a) + GA * DT * a1
    cu = aR * (mx - r0) + r2 - bR * r1
    ku = ((b - C0 * mx) / (1 + AL) - fc - C1 * cu) / (1 + C1 * bR)
    cu = cu + bR * ku
    ma = C0 * (mx - (P[0] + DT * P[1] + H * P[2]))
    ca = C0 * (cu - (P[3] + DT * P[4] + H * P[5]))
    mv = (P[1] + DT * (1 - GA) * P[2]) + GA * DT * ma
    cv = (P[4] + DT * (1 - GA) * P[5]) + GA * DT * ca
    return x, v1, a1, np.stack([mx, mv, ma, cu, cv, ca, ku])


# k = 11: a full chunk of systems and a second one, from column 8 of the blocks
@pytest.mark.parametrize("k", [1, 3, 11])
def test_update_many_is_the_update_formulas_per_system(k):
    X, MX, rest, B, states, fcs = _batch(np.random.default_rng(k), k)
    out = _outputs(k)
    update_many(X, MX, rest, B, states, fcs, out, COEFS)
    assert CHUNK < 11
    for j in range(k):
        ref = _reference(X[:, j], MX[:, j], *(R[:, j] for R in rest), B[:, j], *states[j], fcs[j])
        for got, want in zip(out[j], ref):
            # the same operations on the same operands, but for a product by a
            # reciprocal (1/(1+al)) where numpy divides: an ulp or two of the largest
            # term (c0 |x| ~ 3e7), 1e-14 of the largest entry
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-14 * np.abs(want).max())


@pytest.mark.parametrize("j", [0, 9])
def test_a_system_s_update_does_not_depend_on_its_batch(j):
    # the bits of system j alone and in a batch of eleven (j = 9: in the second chunk):
    # lockstep runs equal separate ones exactly (tests/test_hht.py)
    X, MX, rest, B, states, fcs = _batch(np.random.default_rng(5), 11)
    many, one = _outputs(11), _outputs(1)
    update_many(X, MX, rest, B, states, fcs, many, COEFS)
    col = [np.ascontiguousarray(Y[:, j : j + 1]) for Y in (MX, *rest)]
    update_many(
        np.asfortranarray(X[:, j : j + 1]),
        col[0],
        tuple(col[1:]),
        np.asfortranarray(B[:, j : j + 1]),
        states[j : j + 1],
        fcs[j : j + 1],
        one,
        COEFS,
    )
    for got, want in zip(one[0], many[j]):
        assert np.array_equal(got, want)


def test_without_a_split_k_u_is_the_step_equation_alone_and_c_u_the_product():
    # a plain C: aR = bR = 0, R0 = R1 = 0 and R2 = C u1 (HHT's path without a
    # RayleighSplit): C u1 passes through, K u1 = (b - c0 M u1)/(1+al) - fc - c1 C u1
    X, MX, (_, _, CX), B, states, fcs = _batch(np.random.default_rng(8), 2)
    zero = np.zeros_like(CX)
    out = _outputs(2)
    coefs = COEFS.copy()
    coefs[5:7] = 0.0
    update_many(X, MX, (zero, zero, CX), B, states, fcs, out, coefs)
    for j in range(2):
        ref = _reference(
            X[:, j], MX[:, j], 0.0, 0.0, CX[:, j], B[:, j], *states[j], fcs[j], aR=0.0, bR=0.0
        )
        assert np.array_equal(out[j][3][3], CX[:, j])  # 0 * (..) + R2 - 0 * 0, exactly
        want = ref[3][6]
        np.testing.assert_allclose(out[j][3][6], want, rtol=0, atol=1e-14 * np.abs(want).max())


def test_read_only_inputs_are_taken_and_an_output_that_would_be_copied_is_refused():
    X, MX, rest, B, states, fcs = _batch(np.random.default_rng(6), 2)
    for u in states[1][:3]:
        u.flags.writeable = False  # e.g. a load a caller keeps read-only
    out = _outputs(2)
    update_many(X, MX, rest, B, states, fcs, out, COEFS)
    ref = _reference(X[:, 1], MX[:, 1], *(R[:, 1] for R in rest), B[:, 1], *states[1], fcs[1])
    np.testing.assert_allclose(out[1][1], ref[1], rtol=0, atol=1e-14 * np.abs(ref[1]).max())
    strided = np.empty((7, 2 * N))[:, ::2]  # a view the kernel cannot fill in place
    with pytest.raises(FemError, match=r"out\[1\]\.P1: .* strided"):
        update_many(X, MX, rest, B, states, fcs, [out[0], (*out[1][:3], strided)], COEFS)


def test_rhs_many_is_the_weighted_products_and_loads():
    rng = np.random.default_rng(9)
    k = 2
    coef = rng.standard_normal(7)
    Ps = [rng.standard_normal((7, N)) for _ in range(k)]
    f1s, fcs, fs = ([rng.standard_normal(N) for _ in range(k)] for _ in range(3))
    B = np.empty((N, k), order="F")
    rhs_many(coef, Ps, f1s, fcs, fs, 0.95, -0.05, B)
    for j in range(k):
        want = coef @ Ps[j] + 0.95 * f1s[j] - 0.05 * (fcs[j] - fs[j])
        # seven terms summed in another order than numpy's: a few ulps of the
        # largest (|coef| |P| ~ 10)
        np.testing.assert_allclose(B[:, j], want, rtol=0, atol=1e-13 * np.abs(want).max())


def test_max_abs_difference_is_numpy_s_and_sees_a_nan():
    rng = np.random.default_rng(2)
    x, y = rng.standard_normal((2, N))
    assert max_abs_difference(x, y) == np.max(np.abs(x - y))  # exact: one subtraction each
    x[N // 3] = np.nan
    assert np.isnan(max_abs_difference(x, y))
    with pytest.raises(FemError, match="two vectors of one length"):
        max_abs_difference(x, y[:-1])


def test_an_update_in_place_has_the_bits_of_one_into_new_arrays():
    """The outputs may be the states' own arrays (HHT.step_many(overwrite=True))."""
    rng = np.random.default_rng(7)
    X, MX, rest, B, states, fcs = _batch(rng, CHUNK + 3)  # a second chunk of systems
    out = _outputs(CHUNK + 3)
    update_many(X, MX, rest, B, states, fcs, out, COEFS)
    update_many(X, MX, rest, B, states, fcs, states, COEFS)
    for o, s in zip(out, states):
        for x, y in zip(o, s):
            np.testing.assert_array_equal(x, y)


def _one_per_row(rng, n, m):
    """(col, w) of a matrix (n, m) with at most one nonzero per row (a tenth empty)."""
    col = rng.integers(0, m, n).astype(np.int64)
    w = rng.standard_normal(n)
    w[rng.random(n) < 0.1] = 0.0
    return col, w


@pytest.mark.parametrize(
    "order, k, index", [("C", 5, np.int32), ("F", 5, np.int64), ("F", 1, np.int32)]
)
def test_gather_rows_has_the_bits_of_scipy_s_product(order, k, index):
    rng = np.random.default_rng(8)
    # 2.5 blocks of rows, with two and three entries in some
    T = sp.random(2 * BLOCK + BLOCK // 2, N, density=3 / N, random_state=rng, format="csr")
    T.indices, T.indptr = T.indices.astype(index), T.indptr.astype(index)
    X = np.asarray(rng.standard_normal((N, k)), order=order)
    out = np.empty((T.shape[0], k), order=order)
    assert gather_rows(T, X, out) is out
    # the same sums in the same order (scipy's x86-64 builds do not fuse them to FMAs)
    np.testing.assert_array_equal(out, T @ X)
    with pytest.raises(FemError, match="do not make out = T @ X"):
        gather_rows(T, X[:-1], out)
    with pytest.raises(FemError, match="read-only"):
        gather_rows(T, X, _read_only(out.shape))
    with pytest.raises(FemError, match="CSR matrix, got .*csc"):
        gather_rows(T.tocsc(), X, out)
    with pytest.raises(FemError, match="real arrays, got complex128"):
        gather_rows(T, X + 1j, out)
    with pytest.raises(FemError, match="shares memory with X"):
        square = sp.identity(N, format="csr")
        gather_rows(square, X, X)


def _read_only(shape):
    x = np.empty(shape)
    x.flags.writeable = False
    return x


@pytest.mark.parametrize("order", ["C", "F"])
def test_expand_parts_has_the_bits_of_the_sum_of_scipy_s_products(order):
    rng = np.random.default_rng(9)
    parts = [_one_per_row(rng, N, 700), _one_per_row(rng, N, 600)]
    Ys = [np.asarray(rng.standard_normal((m, 4)), order=order) for m in (700, 600)]
    Ts = [
        sp.csr_matrix((w, (np.arange(N), c)), shape=(N, Y.shape[0])) for (c, w), Y in zip(parts, Ys)
    ]
    out = np.empty((N, 4), order=order)
    assert expand_parts(Ys, parts, out) is out
    np.testing.assert_array_equal(out, Ts[0] @ Ys[0] + Ts[1] @ Ys[1])
    with pytest.raises(FemError, match="do not make out"):
        expand_parts(Ys[:1], parts, out)
    with pytest.raises(FemError, match="read-only"):
        expand_parts(Ys, parts, _read_only((N, 4)))
    with pytest.raises(FemError, match=r"Ys\[1\]: the kernels take real arrays"):
        expand_parts([Ys[0], Ys[1] + 1j], parts, out)
    # an empty row adds nothing, even where its column of Y is not finite
    Ys[0][parts[0][0][parts[0][1] == 0.0]] = np.inf
    expand_parts(Ys, parts, out)
    np.testing.assert_array_equal(out[parts[0][1] == 0.0], (Ts[1] @ Ys[1])[parts[0][1] == 0.0])


def test_an_update_in_place_checks_every_output_before_it_writes_any():
    rng = np.random.default_rng(10)
    X, MX, rest, B, states, fcs = _batch(rng, CHUNK + 2)
    before = [tuple(x.copy() for x in st) for st in states]
    states[-1][3].flags.writeable = False  # the last system's P, in the second chunk
    with pytest.raises(FemError, match=rf"out\[{CHUNK + 1}\]\.P1: .* read-only"):
        update_many(X, MX, rest, B, states, fcs, states, COEFS)
    with pytest.raises(FemError, match=r"states\[0\]\.u: expected shape"):
        update_many(
            X,
            MX,
            rest,
            B,
            [(st[0][:-1], *st[1:]) for st in states],
            fcs,
            _outputs(CHUNK + 2),
            COEFS,
        )
    for st, old in zip(states, before):
        for x, y in zip(st, old):
            np.testing.assert_array_equal(x, y)
