"""Dirichlet elimination against a hand-solvable spring chain."""

import numpy as np
import pytest
import scipy.sparse as sp
from railvti.fem.assembly import ElementGroup, Pattern
from railvti.fem.constraints import Elimination
from railvti.fem.elements.discrete import spring_dashpot
from railvti.fem.errors import FemError
from railvti.fem.solvers import factorize


def test_spring_chain_with_prescribed_end_displacements():
    # 5 nodes, 4 equal springs, u0 = 0 and u4 = 0.04: the exact solution is linear
    k = 1e6
    dofs = np.stack([np.arange(4), np.arange(1, 5)], axis=1)
    g = ElementGroup(dofs, "springs")
    K = Pattern(5, [g]).assemble({g: spring_dashpot(np.full(4, k), 0.0)[0]})
    el = Elimination(5, [0, 4], [0.0, 0.04])
    uf = factorize(el.matrix(K)).solve(el.rhs(K, np.zeros(5)))
    u = el.expand(uf)
    # exact to round-off: a linear field is in the span of the chain's solution
    np.testing.assert_allclose(u, np.linspace(0, 0.04, 5), atol=1e-15)
    # the reaction at the fixed end balances the spring force k * du
    reaction = (K @ u)[0]
    assert reaction == pytest.approx(-k * 0.01, rel=1e-12)


def test_bad_fixed_dofs_rejected():
    with pytest.raises(FemError, match="fixed DOFs"):
        Elimination(3, [3])
    with pytest.raises(FemError, match="prescribed values"):
        Elimination(3, [0, 1], [0.0])


def test_expand_multi_column():
    el = Elimination(4, [1])
    X = np.arange(6.0).reshape(3, 2)
    full = el.expand(X)
    assert full.shape == (4, 2)
    np.testing.assert_array_equal(full[1], 0.0)
    np.testing.assert_array_equal(el.reduce(full), X)
    assert sp.issparse(el.matrix(sp.identity(4)))


def test_rhs_keeps_the_phase_of_a_complex_load():
    # a harmonic load of phase 90 deg on the free end of a fixed-free chain of 2 springs:
    # the reduced load must be the complex amplitude, not its real part (which is 0)
    # and the real factor (CHOLMOD when installed) solves for it
    k = 1e6
    K = sp.csc_matrix(np.array([[k, -k, 0.0], [-k, 2 * k, -k], [0.0, -k, k]]))
    el = Elimination(3, [0])
    b = np.array([0.0, 0.0, 1j * 1e3])
    rhs = el.rhs(K, b)
    np.testing.assert_array_equal(rhs, [0.0, 1j * 1e3])
    u = el.expand(factorize(el.matrix(K)).solve(rhs))
    # static flexibility of two springs in series at the tip: 2 / k, times the load
    assert u[2] == pytest.approx(2e-3j, rel=1e-12)
