"""Sparse assembly against scipy's COO summation, for both scatter plans."""

import numpy as np
import scipy.sparse as sp
from railvti.fem.assembly import ElementGroup, Pattern, _DofPlan, _NodePlan, _plan


def _coo(n, dofs, Ke):
    r = np.repeat(dofs[:, :, None], dofs.shape[1], axis=2)
    c = np.repeat(dofs[:, None, :], dofs.shape[1], axis=1)
    ok = (r >= 0) & (c >= 0)
    return sp.coo_matrix((Ke[ok], (r[ok], c[ok])), shape=(n, n)).tocsc()


def test_node_block_and_entrywise_plans_assemble_the_same_matrix():
    rng = np.random.default_rng(3)
    n_nodes, nc, E = 400, 3, 3000
    nodes = rng.integers(0, n_nodes, (E, 8))
    hex_dofs = (nodes[:, :, None] * nc + np.arange(nc)).reshape(E, 8 * nc)
    springs = np.stack([rng.integers(0, n_nodes * nc, 50), np.full(50, -1)], axis=1)
    n = n_nodes * nc + 5
    g1, g2 = ElementGroup(hex_dofs, "hex"), ElementGroup(springs, "ground")
    assert isinstance(_plan(g1, n), _NodePlan)  # large and node-blocked
    assert isinstance(_plan(g2, n), _DofPlan)
    K1 = rng.standard_normal((E, 24, 24))
    K2 = rng.standard_normal((50, 2, 2))
    pat = Pattern(n, [g1, g2])
    A = pat.assemble({g1: K1, g2: K2})
    ref = _coo(n, hex_dofs, K1) + _coo(n, springs, K2)
    # same sums in a different order: round-off only
    assert abs(A - ref).max() < 1e-12
    # the diagonal is always in the pattern, even for DOFs no element touches
    assert np.all(np.diff(A.indptr) >= 1)
    # refilling reuses the pattern: doubling the data doubles the matrix
    B = pat.assemble({g1: 2 * K1, g2: 2 * K2})
    assert np.array_equal(B.indptr, A.indptr) and abs(B - 2 * A).max() < 1e-12
