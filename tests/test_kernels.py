"""The compiled HHT loops against the formulas they fuse, written in numpy."""

import numpy as np
import pytest
from railvti.fem.kernels import BLOCK, max_abs_difference, rhs_many, update_many

# two and a half blocks, so that the last one is partial
N = 2 * BLOCK + BLOCK // 2
C0, DT, H, GA, AL, AR, BR, C1 = 2.6e7, 2e-4, 1.1e-8, 0.55, -0.05, 23.445, 9.95e-5, 1.4e4
COEFS = np.array([C0, DT, H, GA, AL, AR, BR, C1])


def _batch(rng, k):
    """Solved displacements, products, right-hand sides, states and coupling forces."""
    X, B = (np.asfortranarray(rng.standard_normal((N, k))) for _ in range(2))
    MX, R0, R1, R2 = (rng.standard_normal((N, k)) for _ in range(4))  # row-major
    states = [tuple(rng.standard_normal(N) for _ in range(3)) + (rng.standard_normal((7, N)),)
              for _ in range(k)]  # fmt: skip
    return X, MX, (R0, R1, R2), B, states, [rng.standard_normal(N) for _ in range(k)]


def _outputs(k):
    return [(np.empty(N), np.empty(N), np.empty(N), np.empty((7, N))) for _ in range(k)]


def _reference(x, mx, r0, r1, r2, b, u, v, a, P, fc):
    """The update as separate numpy operations, in the order of the module's formulas."""
    a1 = C0 * (x - (u + DT * v + H * a))
    v1 = (v + DT * (1 - GA) * a) + GA * DT * a1
    cu = AR * (mx - r0) + r2 - BR * r1
    ku = ((b - C0 * mx) / (1 + AL) - fc - C1 * cu) / (1 + C1 * BR)
    cu = cu + BR * ku
    ma = C0 * (mx - (P[0] + DT * P[1] + H * P[2]))
    ca = C0 * (cu - (P[3] + DT * P[4] + H * P[5]))
    mv = (P[1] + DT * (1 - GA) * P[2]) + GA * DT * ma
    cv = (P[4] + DT * (1 - GA) * P[5]) + GA * DT * ca
    return x, v1, a1, np.stack([mx, mv, ma, cu, cv, ca, ku])


@pytest.mark.parametrize("k", [1, 3])
def test_update_many_is_the_update_formulas_per_system(k):
    X, MX, rest, B, states, fcs = _batch(np.random.default_rng(k), k)
    out = _outputs(k)
    update_many(X, MX, rest, B, states, fcs, out, COEFS)
    for j in range(k):
        ref = _reference(X[:, j], MX[:, j], *(R[:, j] for R in rest), B[:, j], *states[j],
                         fcs[j])  # fmt: skip
        for got, want in zip(out[j], ref):
            # the same operations on the same operands, but for a product by a
            # reciprocal (1/(1+al)) where numpy divides: an ulp or two of the largest
            # term (c0 |x| ~ 3e7), 1e-14 of the largest entry
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-14 * np.abs(want).max())


def test_a_system_s_update_does_not_depend_on_its_batch():
    # the bits of system 0 alone and in a batch of three: lockstep runs equal separate
    # ones exactly (tests/test_hht.py), whatever the other columns of the blocks
    X, MX, rest, B, states, fcs = _batch(np.random.default_rng(5), 3)
    many, one = _outputs(3), _outputs(1)
    update_many(X, MX, rest, B, states, fcs, many, COEFS)
    first = [np.ascontiguousarray(Y[:, :1]) for Y in (MX, *rest)]
    update_many(np.asfortranarray(X[:, :1]), first[0], tuple(first[1:]),
                np.asfortranarray(B[:, :1]), states[:1], fcs[:1], one, COEFS)  # fmt: skip
    for got, want in zip(one[0], many[0]):
        assert np.array_equal(got, want)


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
    with pytest.raises(ValueError, match="two vectors of one length"):
        max_abs_difference(x, y[:-1])
