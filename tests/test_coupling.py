"""Unit checks of the point-coupling machinery: InverseColumns, solve_gaps and the
wheel-rail geometry (issue 10: they had no tests of their own)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from railvti.contact.hertz import HertzLaw
from railvti.contact.wheel_rail import WheelRailCoupling
from railvti.fem.coupling import InverseColumns, solve_gaps
from railvti.fem.errors import ConvergenceError, FemError
from railvti.fem.mirror import factorize_mirrored
from railvti.fem.solvers import factorize

from railvti.track.params import UIC60
from railvti.track.rail import TimoshenkoRail


def _spd(n: int, seed: int = 0) -> sp.csc_matrix:
    rng = np.random.default_rng(seed)
    B = sp.random(n, n, density=0.2, random_state=rng)
    return sp.csc_matrix(B @ B.T + n * sp.eye(n))


def test_inverse_columns_block_and_combine_equal_the_dense_inverse():
    A = _spd(80)
    Ainv = np.linalg.inv(A.toarray())
    cache = InverseColumns(factorize(A), max_bytes=0)  # capacity: the 64-column minimum
    rng = np.random.default_rng(1)
    for _ in range(5):
        d = rng.choice(80, size=12, replace=False)
        w = rng.standard_normal(12)
        np.testing.assert_allclose(cache.block(d), Ainv[np.ix_(d, d)], rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(cache.combine(d, w), Ainv[:, d] @ w, rtol=1e-10, atol=1e-14)
    assert cache.capacity == 64
    assert len(cache._cols) <= cache.capacity  # least recently used columns were evicted


def test_inverse_columns_are_solved_once_per_dof():
    A = _spd(40)
    cache = InverseColumns(factorize(A))
    cache.block([3, 7, 9])
    cache.block([7, 9, 11])
    cache.combine([3, 11], [1.0, 2.0])
    assert cache.misses == 4  # 3, 7, 9, then 11 only


def test_solve_gaps_linear_law_is_the_closed_form():
    rng = np.random.default_rng(2)
    M = rng.standard_normal((4, 4))
    W = M @ M.T + 4 * np.eye(4)  # a Schur complement is SPD
    k = np.array([1.0, 2.0, 3.0, 4.0])
    g0 = rng.standard_normal(4)

    def law(g):
        return k * g, k

    g, F, it = solve_gaps(g0, W, 0.95, law, g0, tol=1e-14)
    np.testing.assert_allclose(g, np.linalg.solve(np.eye(4) + 0.95 * W * k, g0), rtol=1e-12)
    np.testing.assert_allclose(F, k * g)
    assert it == 1  # Newton is exact on a linear problem


def test_solve_gaps_hertz_with_loss_of_contact():
    law = HertzLaw(9.351e10)
    W = np.array([[1e-8, 2e-9], [2e-9, 1e-8]])  # m/N
    g0 = np.array([2e-4, -1e-5])  # the second point would lose contact
    g, F, _ = solve_gaps(g0, W, 1.0, law.force, g0, tol=1e-15)
    np.testing.assert_allclose(g - g0 + W @ F, 0.0, atol=1e-15)
    assert F[1] == 0.0 and F[0] > 0.0
    with pytest.raises(ConvergenceError, match="did not converge"):
        solve_gaps(g0, W, 1.0, law.force, np.zeros(2), tol=1e-15, max_iter=1)


def _rail(dof0: int = 0) -> TimoshenkoRail:
    x = np.linspace(0.0, 6.0, 41)  # 0.15 m elements
    v = dof0 + 2 * np.arange(x.size)
    return TimoshenkoRail("rail", x, v, v + 1, UIC60)


def test_wheel_rail_geometry_gap_and_local_flexibility():
    left, right = _rail(0), _rail(82)
    wheel = np.array([[164, 165], [164, 165]])  # a wheelset's (y_w, theta_x)
    coeffs = np.array([[1.0, -0.75], [1.0, 0.75]])  # y_w -/+ l theta_x

    def z(x):
        return 1e-3 * np.sin(x)

    c = WheelRailCoupling(
        rails=(left, right),
        wheel_dofs=wheel,
        wheel_coeffs=coeffs,
        x0=np.array([2.0, 2.0]),
        speed=10.0,
        irregularity=(z, z),
        law=HertzLaw(9.351e10, nominal_load=83e3),
    )
    t = 0.0123  # wheels at 2.123 m, inside an element
    geom = c.geometry(t)
    assert geom.dofs.shape == (2, 6)
    np.testing.assert_array_equal(geom.dofs[:, 4:], wheel)
    np.testing.assert_array_equal(geom.coeffs[:, 4:], -coeffs)
    np.testing.assert_allclose(geom.offset, z(2.123))
    # rails lowered 0.1 mm (rigidly), wheelset 0.3 mm down and rolled 1e-4 rad
    u = np.zeros(166)
    u[left.v_dofs] = u[right.v_dofs] = -1e-4
    u[164], u[165] = -3e-4, 1e-4
    y = np.array([-3e-4 - 0.75e-4, -3e-4 + 0.75e-4])
    np.testing.assert_allclose(geom.gaps(u), -1e-4 + z(2.123) - y, rtol=1e-12)
    # the series compliance is the element's, zero at a node, and can be switched off
    assert c._f[0] == pytest.approx(left.under(2.123)[2][0]) and c._f[0] > 0
    c.geometry((2.1 - 2.0) / 10.0)  # wheels on the node at 2.1 m
    assert np.all(c._f == 0.0)
    c.local_flexibility = False
    c.geometry(t)
    assert np.all(c._f == 0.0)


def _mirror_symmetric(n2: int, seed: int = 3):
    """An SPD matrix invariant under a signed permutation Q (a 'left/right' swap of the
    two halves with a sign on every third DOF, and a self-mirrored last DOF)."""
    n = 2 * n2 + 1
    p = np.concatenate([np.arange(n2, 2 * n2), np.arange(n2), [2 * n2]])
    s = np.ones(n)
    s[::3] = -1.0
    s[2 * n2] = 1.0
    s[p[::3]] = -1.0  # a sign and its image's sign agree (Q is an involution)
    Q = sp.csc_matrix((s, (np.arange(n), p)), shape=(n, n))
    A0 = _spd(n, seed)
    A = sp.csc_matrix(0.5 * (A0 + Q @ A0 @ Q.T))
    return A, p, s


def test_mirror_images_share_the_columns_of_the_halves():
    A, p, s = _mirror_symmetric(30)
    Ainv = np.linalg.inv(A.toarray())
    fac = factorize_mirrored(A, (p, s))
    cache = InverseColumns(fac, max_bytes=0)
    d = np.array([1, 31, 2, 32, 60, 5])  # pairs (1, 31), (2, 32), the self-image 60, then 5
    np.testing.assert_allclose(cache.block(d), Ainv[np.ix_(d, d)], rtol=1e-10, atol=1e-14)
    assert cache.mirrored == 2  # 31 and 32 use the half columns of 1 and 2
    # a pair: one column in each half; the self-image: one column in its half
    assert cache.misses == 3 * 2 + 1
    assert fac.n_solves == 0.5 * (4 + 4)  # blocks of multiples of 4: 3 + 1 padding, 4
    # a DOF whose image is already cached needs no solve
    np.testing.assert_allclose(cache.combine([35], [1.0]), Ainv[:, 35], rtol=1e-10, atol=1e-14)
    assert cache.mirrored == 3 and fac.n_solves == 4.0
    w = np.array([0.5, -1.0, 2.0, 0.25, 3.0, -0.75])
    np.testing.assert_allclose(cache.combine(d, w), Ainv[:, d] @ w, rtol=1e-10, atol=1e-14)


def test_subtract_is_combine_taken_from_a_vector_in_place():
    # the step's correction of its predictor, one pass over u: the same sums as
    # combine's, so the same bits, for a plain factor and for the mirror's halves
    A, p, s = _mirror_symmetric(30)
    d = np.array([1, 31, 2, 32, 60, 5])
    w = np.array([0.5, -1.0, 2.0, 0.25, 3.0, -0.75])
    u = np.random.default_rng(3).standard_normal(A.shape[0])
    for fac in (factorize(A), factorize_mirrored(A, (p, s))):
        cache = InverseColumns(fac)
        got = u.copy()
        cache.subtract(got, d, w, 0.95)
        assert np.array_equal(got, u - 0.95 * cache.combine(d, w))
        cache.subtract(got, np.zeros(0, dtype=np.int64), np.zeros(0), 0.95)  # no points
        assert np.array_equal(got, u - 0.95 * cache.combine(d, w))
        # in place in a view too: a column of a column-major block (as the step's) and a
        # strided row of it
        block = np.asfortranarray(np.stack([u, u], axis=1))
        cache.subtract(block[:, 1], d, w, 0.95)
        assert np.array_equal(block[:, 1], u - 0.95 * cache.combine(d, w))
        view = np.stack([u, u], axis=1)[:, 1]  # stride 16 bytes
        assert not view.flags.c_contiguous
        cache.subtract(view, d, w, 0.95)
        assert np.array_equal(view, u - 0.95 * cache.combine(d, w))


def test_a_mirror_that_is_not_an_involution_is_refused():
    A, p, s = _mirror_symmetric(5)
    q = np.roll(np.arange(A.shape[0]), 1)
    with pytest.raises(FemError, match="involution"):
        factorize_mirrored(A, (q, s))


def test_a_mirror_with_a_zero_sign_is_refused():
    A, p, s = _mirror_symmetric(5)
    s = s.copy()
    s[0] = 0.0  # e.g. Track3D.mirror_map's sign of a vehicle DOF, passed on unfilled
    with pytest.raises(FemError, match="sign"):
        factorize_mirrored(A, (p, s))


def test_patching_one_column_of_z_equals_building_it_anew():
    A = _spd(60, seed=4)
    Ainv = np.linalg.inv(A.toarray())
    cache = InverseColumns(factorize(A))
    d = np.array([3, 4, 5, 6])
    cache.block(d)
    d2 = np.array([3, 4, 5, 7])  # a wheel entering the next element changes one DOF
    np.testing.assert_allclose(cache.block(d2), Ainv[np.ix_(d2, d2)], rtol=1e-10, atol=1e-14)
    w = np.array([1.0, -2.0, 0.5, 3.0])
    np.testing.assert_allclose(cache.combine(d2, w), Ainv[:, d2] @ w, rtol=1e-10, atol=1e-14)


# --------------------------------------------------------------- columns by parts
def test_a_dof_with_a_column_in_one_half_only_and_an_empty_list_are_served():
    A, p, s = _mirror_symmetric(30)
    Ainv = np.linalg.inv(A.toarray())
    fac = factorize_mirrored(A, (p, s))
    # 60 is its own image with sign +1: its column lies in the symmetric half only,
    # so the first matrix of the slot has no antisymmetric column at all
    cache = InverseColumns(fac)
    np.testing.assert_allclose(
        cache.combine([60], [2.0]), 2.0 * Ainv[:, 60], rtol=1e-10, atol=1e-14
    )
    assert cache.misses == 1
    empty = np.zeros(0, dtype=np.int64)
    for c in (InverseColumns(factorize(A)), InverseColumns(fac)):
        assert np.array_equal(c.combine(empty, np.zeros(0)), np.zeros(A.shape[0]))
        assert c.block(empty).shape == (0, 0)


def test_the_budget_holds_and_a_call_keeps_every_column_it_needs():
    A, p, s = _mirror_symmetric(200)
    n = A.shape[0]
    Ainv = np.linalg.inv(A.toarray())
    fac = factorize_mirrored(A, (p, s))
    cache = InverseColumns(fac, max_bytes=0)  # 64 columns of n doubles
    assert cache._budget == 64 * n
    rng = np.random.default_rng(5)
    for _ in range(6):
        d = rng.choice(n, 40, replace=False)
        cache.block(d)
        # a half column holds m_h doubles: the count is of what is stored
        assert cache._stored == sum(y.size for y in cache._cols.values())
        assert cache._stored <= cache._budget
    assert cache.misses > len(cache._cols)  # columns were evicted
    # 150 DOFs of one side (no two share a column) need more than the budget: all
    # their columns are kept for the call
    d = rng.choice(200, 150, replace=False)
    assert not cache.fits(d)
    w = rng.standard_normal(d.size)
    np.testing.assert_allclose(cache.combine(d, w), Ainv[:, d] @ w, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(cache.block(d), Ainv[np.ix_(d, d)], rtol=1e-10, atol=1e-14)


def test_mirror_pairs_beyond_the_capacity_in_dofs_fit_and_are_prefetched():
    A, p, s = _mirror_symmetric(200)
    cache = InverseColumns(factorize_mirrored(A, (p, s)), max_bytes=0)  # 64 columns
    left = np.random.default_rng(8).choice(200, 50, replace=False)
    d = np.concatenate([left, p[left]])  # 100 DOFs, 50 columns of each half
    assert d.size > cache.capacity and cache.fits(d)
    cache.prefetch(d)
    assert cache.has(d) and cache.misses == 100


def _grid_laplacian(m: int) -> sp.csc_matrix:
    """A 3D grid Laplacian plus a mass term: CHOLMOD factorises it supernodally."""
    lap = sp.diags([-1.0, 2.05, -1.0], [-1, 0, 1], shape=(m, m))
    return sp.csc_matrix(sp.kronsum(sp.kronsum(lap, lap), lap))


@pytest.mark.parametrize("matrix", ["simplicial", "supernodal"])
def test_columns_and_their_sums_have_the_same_bits_whatever_came_before(matrix):
    """A run resumed from a checkpoint starts with an empty cache: blocks of other widths
    and other partners, a matrix Z patched in another order, must give the same bits.
    CHOLMOD groups a block's columns in fours on a simplicial factor (a banded
    matrix, far from CHOLMOD's switch to supernodes) and in pairs on a supernodal one
    (the 13 824-DOF grid)."""
    from threadpoolctl import threadpool_limits

    if matrix == "simplicial":
        # B B^T with B random in a band of five: a fill of five per column
        rng = np.random.default_rng(1)
        B = sp.diags([rng.uniform(-1.0, 1.0, 200 - abs(o)) for o in range(-2, 3)], range(-2, 3))
        A = sp.csc_matrix(B @ B.T + 4.0 * sp.eye(200))
    else:
        A = _grid_laplacian(24)
    n = A.shape[0]
    fac = factorize(A)
    rng = np.random.default_rng(6)
    d = rng.choice(n, 11, replace=False)
    later = np.concatenate([d[:7], rng.choice(np.setdiff1d(np.arange(n), d), 4, replace=False)])
    w = rng.standard_normal(later.size)
    with threadpool_limits(limits=1, user_api="blas"):  # as the run's steps
        fresh = InverseColumns(fac)
        ref_sum, ref_block = fresh.combine(later, w), fresh.block(later)
        for trial in range(3):
            cache = InverseColumns(fac)
            for part in np.split(rng.permutation(d), [1 + trial, 5]):  # widths 1-5
                cache.prefetch(part)
            cache.block(d)  # Z holds d's columns, then is patched to later's
            assert np.array_equal(cache.combine(later, w), ref_sum)
            assert np.array_equal(cache.block(later), ref_block)
            for key, y in fresh._cols.items():
                assert np.array_equal(cache._cols[key], y)


def test_the_extent_of_a_train_covers_its_look_ahead_and_the_rail_between_its_wheels():
    left, right = _rail(0), _rail(82)
    wheel = np.array([[164], [165], [164], [165]])
    x0 = np.array([1.0, 1.0, 2.4, 2.4])  # two axles, 1.4 m apart, on both rails
    c = WheelRailCoupling(
        rails=(left, right, left, right),
        wheel_dofs=wheel,
        x0=x0,
        speed=10.0,
        irregularity=(np.zeros_like,) * 4,
        law=HertzLaw(9.351e10, nominal_load=83e3),
        look_ahead=0.6,
    )
    t = 0.01  # wheels at 1.1 and 2.5 m
    ext, ahead = c.extent_dofs(t), c.upcoming_dofs(t)
    assert set(ahead.tolist()) <= set(ext.tolist())
    for rail in (left, right):
        # [1.1, 3.1] m, 0.15 m elements: the nodes from 1.05 to 3.15 m
        inside = (rail.x > 1.05 - 1e-9) & (rail.x < 3.15 + 1e-9)
        assert set(rail.v_dofs[inside].tolist()) <= set(ext.tolist())
        assert set(rail.r_dofs[inside].tolist()) <= set(ext.tolist())
        far = (rail.x < 1.05 - 1e-9) | (rail.x > 3.15 + 1e-9)
        assert not set(rail.v_dofs[far].tolist()) & set(ext.tolist())
    # the look-ahead alone leaves out the rail between the axles' windows
    assert not set(left.v_dofs[(left.x > 1.8) & (left.x < 2.4)].tolist()) & set(ahead.tolist())


def test_warm_cache_skips_couplings_without_an_extent_and_extents_beyond_the_budget():
    from railvti.fem.hht import HHT

    n = 166
    K = sp.csc_matrix(_spd(n, seed=7))
    M = sp.csc_matrix(sp.eye(n))
    integ = HHT(M, 1e-4 * K, K, 1e-3)
    assert integ.warm_cache([None], 0.0) == 0
    left, right = _rail(0), _rail(82)
    c = WheelRailCoupling(
        rails=(left, right),
        wheel_dofs=np.array([[164], [165]]),
        x0=np.array([1.0, 1.0]),
        speed=10.0,
        irregularity=(np.zeros_like,) * 2,
        law=HertzLaw(9.351e10, nominal_load=83e3),
        look_ahead=0.6,
    )
    warmed = integ.warm_cache([c], 0.0)
    assert warmed == c.extent_dofs(0.0).size and integ.cache.misses == warmed
    assert integ.cache.has(c.extent_dofs(0.0))
    small = HHT(M, 1e-4 * K, K, 1e-3, cache_bytes=0)  # 64 columns
    long = WheelRailCoupling(
        rails=(left, right),
        wheel_dofs=np.array([[164], [165]]),
        x0=np.array([0.5, 0.5]),
        speed=10.0,
        irregularity=(np.zeros_like,) * 2,
        law=HertzLaw(9.351e10, nominal_load=83e3),
        look_ahead=5.0,
    )
    assert long.extent_dofs(0.0).size > 64
    assert small.warm_cache([long], 0.0) == 0
