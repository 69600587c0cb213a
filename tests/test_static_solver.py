"""StaticSolver: static equilibria at other coupling positions on one factor (Woodbury).

A chain of springs on an elastic foundation carries a mass that rests on it
through a Hertz contact at a moving point (linear interpolation between two
nodes). The mass is held only by the contact, so ``K`` alone is singular, as
for a vehicle on a track.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from railvti.fem.coupling import CouplingGeometry
from railvti.fem.errors import FemError
from railvti.fem.static import StaticSolver, solve_static

N, H = 40, 0.25  # chain nodes, spacing (m)


def _chain():
    k, kf = 5e8, 2e7  # N/m: springs between nodes, foundation per node
    main = np.full(N, 2 * k + kf)
    main[[0, -1]] = k + kf
    Kc = sp.diags([main, -k * np.ones(N - 1), -k * np.ones(N - 1)], [0, 1, -1])
    K = sp.block_diag([Kc, sp.csc_matrix((1, 1))]).tocsc()  # the mass: DOF N, free
    f = np.zeros(N + 1)
    f[N] = -8.3e4
    return K, f


class MovingContact:
    """Hertz contact of the mass (DOF N) on the chain at x = x0 + v t, on a bump r(x)."""

    def __init__(self, v, x0=3.0, C_H=9.351e10):
        self.v, self.x0, self.C_H = v, x0, C_H

    def geometry(self, t):
        x = self.x0 + self.v * t
        i = int(x // H)
        s = x / H - i
        dofs = np.array([[i, i + 1, N]])
        # gap = rail (upward positive displacement) + profile - wheel
        coeffs = np.array([[1 - s, s, -1.0]])
        return CouplingGeometry(dofs, coeffs, np.array([1e-4 * np.sin(x)]))

    def force(self, g):
        gp = np.maximum(g, 0.0)
        return self.C_H * gp**1.5, 1.5 * self.C_H * np.sqrt(gp)

    def reference_stiffness(self):
        return np.array([1.5e9])


@pytest.mark.parametrize("v", [20.0, 83.3])
def test_equilibria_at_other_instants_equal_fresh_solves(v):
    K, f = _chain()
    cp = MovingContact(v)
    solver = StaticSolver(K, cp, 0.0)
    other = MovingContact(1.5 * v)  # another case of the same kind on the same factor
    for c in (cp, other):
        for t in (-2e-4, 0.0, 2e-4, 0.01, 0.05):
            ref = solve_static(K, f, c, t)
            got = solver.solve(f, c, t)
            # the Woodbury update against a fresh factorisation: round-off only (2e-15 of
            # the largest displacement measured; 1e-12 asked)
            np.testing.assert_allclose(got.u, ref.u, rtol=0, atol=1e-12 * np.abs(ref.u).max())
            assert got.coupling_force[0] == pytest.approx(ref.coupling_force[0], rel=1e-10)
            assert got.coupling_force[0] == pytest.approx(8.3e4, rel=1e-12)  # equilibrium


def test_moving_start_differences_are_accurate():
    """The moving start takes second differences of equilibria dt apart, which magnify
    their errors by 1/dt^2 = 2.5e7 s^-2: the Woodbury solutions must agree with fresh
    ones to far below the acceleration a user reads."""
    K, f = _chain()
    cp, dt = MovingContact(83.3), 2e-4
    solver = StaticSolver(K, cp, 0.0)
    fresh = [solve_static(K, f, cp, t).u for t in (-dt, 0.0, dt)]
    upd = [solver.solve(f, cp, t).u for t in (-dt, 0.0, dt)]
    a_fresh = (fresh[2] - 2 * fresh[1] + fresh[0]) / dt**2
    a_upd = (upd[2] - 2 * upd[1] + upd[0]) / dt**2
    # measured 2e-11 m/s^2 against accelerations up to 464 m/s^2 here; 1e-8 asked
    np.testing.assert_allclose(a_upd, a_fresh, rtol=0, atol=1e-8)


def test_a_solver_built_with_a_coupling_needs_one():
    K, f = _chain()
    solver = StaticSolver(K, MovingContact(20.0))
    with pytest.raises(FemError, match="exactly when"):
        solver.solve(f)
