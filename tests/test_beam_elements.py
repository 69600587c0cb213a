"""Element-level checks of the Timoshenko beams and the discrete elements."""

import numpy as np
import pytest
from railvti.fem.assembly import ElementGroup, Pattern
from railvti.fem.elements import (
    beam3d_frame,
    distributing_spring,
    point_mass,
    spring_dashpot,
    timoshenko2d_mass,
    timoshenko2d_rotation_shape,
    timoshenko2d_shape,
    timoshenko2d_shape_dx,
    timoshenko2d_stiffness,
    timoshenko3d,
    timoshenko3d_shape_global,
    timoshenko_phi,
    winkler2d_stiffness,
)
from railvti.fem.errors import FemError

from railvti.track.params import UIC60

RAIL = dict(E=UIC60.E, G=UIC60.G, A=UIC60.area, I=UIC60.I_vertical, kappa=UIC60.shear_coefficient)
# round-off level for matrices built from O(1e8..1e12) entries
RTOL = 1e-10


def _rand_rotation(seed):
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def _props3d():
    return dict(
        E=2.1e11,
        G=8.1e10,
        A=7.67e-3,
        Iy=5.13e-6,
        Iz=3.055e-5,
        J=2.13e-6,
        kappa_y=0.4,
        kappa_z=0.5,
        rho=7850.0,
    )


# --------------------------------------------------------------------- 2D
@pytest.mark.parametrize("G", [UIC60.G, np.inf])
def test_2d_symmetric_psd_rigid_modes(G):
    L = np.array([0.1, 0.6, 2.0])
    p = dict(RAIL, G=G)
    K = timoshenko2d_stiffness(L=L, **p)
    M = timoshenko2d_mass(UIC60.density, UIC60.area, UIC60.I_vertical, L, timoshenko_phi(L=L, **p))
    for A in (K, M):
        assert np.allclose(A, A.transpose(0, 2, 1), rtol=0, atol=RTOL * np.abs(A).max())
    for e in range(L.size):
        ev = np.linalg.eigvalsh(K[e])
        # eigenvalues scale like the largest one; round-off ~1e-12 of it
        assert ev.min() > -1e-12 * ev.max()
        assert np.sum(ev > 1e-9 * ev.max()) == 2  # rank 2: two rigid-body modes
        assert np.linalg.eigvalsh(M[e]).min() > 0  # consistent mass is positive definite
        # translation and rotation about node 1 (v = x, theta = 1)
        for r in (np.array([1.0, 0, 1, 0]), np.array([0.0, 1, L[e], 1])):
            assert np.abs(K[e] @ r).max() < RTOL * np.abs(K[e]).max()


def test_2d_reduces_to_hermite_at_phi0():
    L, EI = 0.7, 3.0
    K = timoshenko2d_stiffness(1.0, np.inf, 1.0, EI, 1.0, L)[0]
    # classical Euler-Bernoulli element (independent closed form)
    ref = (
        EI
        / L**3
        * np.array(
            [
                [12, 6 * L, -12, 6 * L],
                [6 * L, 4 * L * L, -6 * L, 2 * L * L],
                [-12, -6 * L, 12, -6 * L],
                [6 * L, 2 * L * L, -6 * L, 4 * L * L],
            ]
        )
    )
    assert np.allclose(K, ref, rtol=1e-14, atol=0)  # same formula, round-off only
    M = timoshenko2d_mass(1.0, 1.0, 0.0, L, 0.0)[0]
    refm = (
        L
        / 420
        * np.array(
            [
                [156, 22 * L, 54, -13 * L],
                [22 * L, 4 * L * L, 13 * L, -3 * L * L],
                [54, 13 * L, 156, -22 * L],
                [-13 * L, -3 * L * L, -22 * L, 4 * L * L],
            ]
        )
    )
    assert np.allclose(M, refm, rtol=1e-13, atol=0)  # exact quadrature, round-off only


def test_2d_mass_matches_przemieniecki_closed_form():
    rho, A, I, L, p = 7850.0, 7.67e-3, 3.055e-5, 0.3, 0.9
    M = timoshenko2d_mass(rho, A, I, L, p)[0]
    # Przemieniecki (1968) Eq. 11.116 (translational) and 11.117 (rotary)
    t = np.array(
        [
            [
                13 / 35 + 7 / 10 * p + p * p / 3,
                (11 / 210 + 11 / 120 * p + p * p / 24) * L,
                9 / 70 + 3 / 10 * p + p * p / 6,
                -(13 / 420 + 3 / 40 * p + p * p / 24) * L,
            ],
            [
                0,
                (1 / 105 + p / 60 + p * p / 120) * L * L,
                (13 / 420 + 3 / 40 * p + p * p / 24) * L,
                -(1 / 140 + p / 60 + p * p / 120) * L * L,
            ],
            [0, 0, 13 / 35 + 7 / 10 * p + p * p / 3, -(11 / 210 + 11 / 120 * p + p * p / 24) * L],
            [0, 0, 0, (1 / 105 + p / 60 + p * p / 120) * L * L],
        ]
    )
    r = np.array(
        [
            [6 / 5, (1 / 10 - p / 2) * L, -6 / 5, (1 / 10 - p / 2) * L],
            [
                0,
                (2 / 15 + p / 6 + p * p / 3) * L * L,
                (-1 / 10 + p / 2) * L,
                (-1 / 30 - p / 6 + p * p / 6) * L * L,
            ],
            [0, 0, 6 / 5, (-1 / 10 + p / 2) * L],
            [0, 0, 0, (2 / 15 + p / 6 + p * p / 3) * L * L],
        ]
    )
    t, r = t + np.triu(t, 1).T, r + np.triu(r, 1).T
    ref = rho * A * L / (1 + p) ** 2 * t + rho * I / (L * (1 + p) ** 2) * r
    assert np.allclose(M, ref, rtol=1e-12, atol=0)  # Gauss rule is exact: round-off only


def test_2d_total_mass_and_winkler_resultant():
    L = np.array([0.2, 0.6])
    phi = np.array([0.0, 1.3])
    M = timoshenko2d_mass(7850.0, 7.67e-3, 3.055e-5, L, phi)
    u = np.array([1.0, 0, 1, 0])
    assert np.allclose(u @ M @ u, 7850.0 * 7.67e-3 * L, rtol=1e-13)  # exact: round-off
    Kw = winkler2d_stiffness(5e7, L, phi)
    assert np.allclose(u @ Kw @ u, 5e7 * L, rtol=1e-13)  # uniform settlement: force k L


def test_2d_cantilever_tip_single_element():
    P, Lb = 1.0e4, 1.5
    for G in (UIC60.G, 0.05 * UIC60.G):  # rail, and a shear-dominated variant
        K = timoshenko2d_stiffness(L=Lb, **dict(RAIL, G=G))[0]
        u = np.linalg.solve(K[2:, 2:], [P, 0.0])
        EI, kGA = RAIL["E"] * RAIL["I"], RAIL["kappa"] * G * RAIL["A"]
        exact = P * Lb**3 / (3 * EI) + P * Lb / kGA
        assert abs(u[0] - exact) < 1e-12 * exact  # element is exact for nodal loads
        # tip rotation of the section, exact: P L^2 / (2 EI)
        assert abs(u[1] - P * Lb**2 / (2 * EI)) < 1e-12 * P * Lb**2 / (2 * EI)
        # sanity: the shear part is resolved (changes the result by >> tolerance)
        assert P * Lb / kGA > 1e-3 * exact


def _cantilever(ne, Lb, G, P, Mt):
    """Cantilever of ne elements, tip force P and moment Mt; nodal (v, theta)."""
    le = np.full(ne, Lb / ne)
    K = timoshenko2d_stiffness(L=le, **dict(RAIL, G=G))
    n = 2 * (ne + 1)
    dofs = 2 * np.arange(ne)[:, None] + np.arange(4)
    g = ElementGroup(dofs, "beam")
    A = Pattern(n, [g]).assemble({g: K}).toarray()
    f = np.zeros(n)
    f[-2], f[-1] = P, Mt
    u = np.zeros(n)
    u[2:] = np.linalg.solve(A[2:, 2:], f[2:])
    return u[0::2], u[1::2]


def test_2d_shape_functions_exact_for_end_loaded_span():
    Lb, P, Mt = 2.0, 3e4, 5e3
    G = 0.1 * UIC60.G  # large shear share so that a wrong phi-dependence shows
    v1, t1 = _cantilever(1, Lb, G, P, Mt)
    v8, t8 = _cantilever(8, Lb, G, P, Mt)
    xi = np.linspace(0, 1, 9)
    phi = timoshenko_phi(L=Lb, **dict(RAIL, G=G))
    q = np.array([v1[0], t1[0], v1[1], t1[1]])
    v_int = timoshenko2d_shape(xi, Lb, phi) @ q
    t_int = timoshenko2d_rotation_shape(xi, Lb, phi) @ q
    scale = np.abs(v8).max()
    # both meshes are exact at their nodes; the interpolant is the exact field
    assert np.abs(v_int - v8).max() < 1e-10 * scale
    assert np.abs(t_int - t8).max() < 1e-10 * np.abs(t8).max()
    # and it is the exact Timoshenko cantilever solution
    x = xi * Lb
    EI, kGA = RAIL["E"] * RAIL["I"], RAIL["kappa"] * G * RAIL["A"]
    v_ex = P * x**2 * (3 * Lb - x) / (6 * EI) + P * x / kGA + Mt * x**2 / (2 * EI)
    assert np.abs(v_int - v_ex).max() < 1e-10 * scale  # round-off of the solve
    # Hermite (phi = 0) interpolation of the same nodal values is measurably wrong
    v_h = timoshenko2d_shape(xi, Lb, 0.0) @ q
    assert np.abs(v_h - v_ex).max() > 1e-3 * scale


def test_2d_shape_dx_finite_difference():
    xi = np.linspace(0.05, 0.95, 7)
    L, phi, h = 0.6, 0.8, 1e-6
    fd = (timoshenko2d_shape(xi + h, L, phi) - timoshenko2d_shape(xi - h, L, phi)) / (2 * h * L)
    # central difference of a cubic: truncation ~h^2, round-off ~1e-16/h ~1e-10
    assert np.allclose(timoshenko2d_shape_dx(xi, L, phi), fd, rtol=0, atol=1e-8)
    # partition of unity and node values
    N = timoshenko2d_shape(np.array([0.0, 1.0]), L, phi)
    assert np.allclose(N, [[1, 0, 0, 0], [0, 0, 1, 0]], atol=1e-15)  # exact arithmetic
    Nt = timoshenko2d_rotation_shape(np.array([0.0, 1.0]), L, phi)
    assert np.allclose(Nt, [[0, 1, 0, 0], [0, 0, 0, 1]], atol=1e-15)


def test_2d_shape_broadcasts_over_elements():
    L = np.array([0.5, 1.0, 2.0])
    N = timoshenko2d_shape(np.array([[0.3], [0.7]]), L, 0.2)
    assert N.shape == (2, 3, 4)
    with pytest.raises(FemError):
        timoshenko2d_stiffness(1.0, 1.0, 1.0, 1.0, 1.0, -1.0)


# --------------------------------------------------------------------- 3D
def _rigid_modes_3d(X1, X2):
    """Columns: 3 translations and 3 small rotations about the origin."""
    R = np.zeros((12, 6))
    for a, X in enumerate((X1, X2)):
        R[6 * a : 6 * a + 3, :3] = np.eye(3)
        for j in range(3):
            e = np.eye(3)[j]
            R[6 * a : 6 * a + 3, 3 + j] = np.cross(e, X)
            R[6 * a + 3 : 6 * a + 6, 3 + j] = e
    return R


def test_3d_symmetry_psd_rigid_modes():
    X1 = np.array([[0.0, 0, 0], [1.0, 2.0, -0.5]])
    X2 = np.array([[0.6, 0, 0], [1.3, 1.5, 0.2]])
    K, M = timoshenko3d(X1, X2, [0.1, 1.0, 0.3], **_props3d())
    for e in range(2):
        for A in (K[e], M[e]):
            assert np.allclose(A, A.T, rtol=0, atol=RTOL * np.abs(A).max())
        ev = np.linalg.eigvalsh(K[e])
        assert ev.min() > -1e-12 * ev.max()  # PSD up to round-off
        assert np.sum(ev > 1e-9 * ev.max()) == 6  # exactly 6 rigid-body modes
        assert np.linalg.eigvalsh(M[e]).min() > 0
        Rm = _rigid_modes_3d(X1[e], X2[e])
        assert np.abs(K[e] @ Rm).max() < 1e-9 * np.abs(K[e]).max()  # round-off


def test_3d_rotated_element_equals_rotated_reference():
    p = _props3d()
    X1, X2, n = np.zeros(3), np.array([0.6, 0, 0]), np.array([0, 1.0, 0])
    K0, M0 = timoshenko3d(X1, X2, n, **p)
    for seed in range(3):
        Q = _rand_rotation(seed)
        x0 = np.array([1.0, -2.0, 0.5])
        K, M = timoshenko3d(x0 + Q @ X1, x0 + Q @ X2, Q @ n, **p)
        T = np.kron(np.eye(4), Q)
        assert np.allclose(K[0], T @ K0[0] @ T.T, rtol=0, atol=RTOL * np.abs(K0).max())
        assert np.allclose(M[0], T @ M0[0] @ T.T, rtol=0, atol=RTOL * np.abs(M0).max())


def test_3d_cantilever_axes_convention():
    """Tip loads along x', y', z' and a torque give the exact 1-element answers."""
    p = _props3d()
    Lb = 1.2
    Q = _rand_rotation(7)
    ex, ey = Q[:, 0], Q[:, 1]
    X1 = np.array([0.3, 0.1, -0.2])
    K, _ = timoshenko3d(X1, X1 + Lb * ex, ey + 0.4 * ex, **p)  # tilted n1, same y'
    R, _ = beam3d_frame(X1, X1 + Lb * ex, ey + 0.4 * ex)
    assert np.allclose(R[0], Q.T, atol=1e-14)  # local axes are the columns of Q
    Kf = K[0][6:, 6:]
    E, G, A = p["E"], p["G"], p["A"]
    cases = [
        (0, Lb / (E * A)),
        (1, Lb**3 / (3 * E * p["Iz"]) + Lb / (p["kappa_y"] * G * A)),
        (2, Lb**3 / (3 * E * p["Iy"]) + Lb / (p["kappa_z"] * G * A)),
    ]
    for axis, flex in cases:
        f = np.zeros(6)
        f[:3] = Q[:, axis]
        u = np.linalg.solve(Kf, f)
        assert abs(u[:3] @ Q[:, axis] - flex) < 1e-10 * flex  # exact element; round-off
    f = np.zeros(6)
    f[3:] = ex
    u = np.linalg.solve(Kf, f)
    assert abs(u[3:] @ ex - Lb / (G * p["J"])) < 1e-10 * Lb / (G * p["J"])
    # rotation sign convention: load along +z' turns the tip about -y'
    f = np.zeros(6)
    f[:3] = Q[:, 2]
    u = np.linalg.solve(Kf, f)
    ry = u[3:] @ Q[:, 1]
    assert abs(ry + Lb**2 / (2 * E * p["Iy"])) < 1e-10 * Lb**2 / (2 * E * p["Iy"])


def test_3d_mass_rigid_body_inertia():
    p = _props3d()
    Lb = 0.8
    Q = _rand_rotation(3)
    X1 = np.zeros(3)
    X2 = Lb * Q[:, 0]
    _, M = timoshenko3d(X1, X2, Q[:, 1], **p)
    Rm = _rigid_modes_3d(X1, X2)
    m = p["rho"] * p["A"] * Lb
    # every translation carries the total mass rho A L (round-off tolerance)
    assert np.allclose(np.diag(Rm[:, :3].T @ M[0] @ Rm[:, :3]), m, rtol=1e-12)
    # spin about the beam axis: polar inertia rho (Iy + Iz) L
    r = np.concatenate([np.zeros(3), Q[:, 0], np.zeros(3), Q[:, 0]])
    assert np.isclose(r @ M[0] @ r, p["rho"] * (p["Iy"] + p["Iz"]) * Lb, rtol=1e-12)


def test_3d_shape_global_interpolates_rigid_motion():
    p = _props3d()
    Q = _rand_rotation(11)
    X1 = np.array([0.2, 0.0, 1.0])
    X2 = X1 + 0.9 * Q[:, 0]
    R, L = beam3d_frame(X1, X2, Q[:, 2])
    phy = timoshenko_phi(p["E"], p["G"], p["A"], p["Iz"], p["kappa_y"], L)
    phz = timoshenko_phi(p["E"], p["G"], p["A"], p["Iy"], p["kappa_z"], L)
    Rm = _rigid_modes_3d(X1, X2)
    a = np.array([1e-3, -2e-3, 5e-4, 1e-3, 2e-3, -3e-3])
    for xi in (0.0, 0.37, 1.0):
        N = timoshenko3d_shape_global(np.array([xi]), R, L, phy, phz)[0]
        X = X1 + xi * (X2 - X1)
        exact = a[:3] + np.cross(a[3:], X)
        # rigid motions lie in the span of the interpolation: round-off only
        assert np.allclose(N @ (Rm @ a), exact, rtol=0, atol=1e-14)


# --------------------------------------------------------------- discrete
def test_spring_to_ground_and_point_mass_assembly():
    K, C = spring_dashpot([1e6, 2e6], 1e3)
    assert K.shape == C.shape == (2, 2, 2)
    g = ElementGroup([[0, 1], [1, -1]], "springs")
    mg = ElementGroup([[0], [1]], "mass")
    pat = Pattern(2, [g, mg])
    A = pat.assemble({g: K}).toarray()
    # series chain 0 -(1e6)- 1 -(2e6)- ground: the ground row/column is dropped
    assert np.array_equal(A, [[1e6, -1e6], [-1e6, 3e6]])
    Mm = pat.assemble({mg: point_mass([10.0, 20.0])}).toarray()
    assert np.array_equal(Mm, np.diag([10.0, 20.0]))


def test_distributing_spring_conserves_force_and_work():
    w = np.array([0.1, 0.2, 0.3, 0.4])
    K, C = distributing_spring(4e6, 2e3, w)
    assert K.shape == C.shape == (1, 5, 5)
    u = np.ones(5)  # pad end and all seat nodes move together
    assert np.abs(K[0] @ u).max() < 1e-14 * 4e6  # rigid translation: no force (round-off)
    u = np.array([0.0, 1e-3, 2e-3, 0.0, -1e-3])
    f = K[0] @ u
    du = w @ u[1:] - u[0]
    assert np.isclose(f[0], -4e6 * du, rtol=1e-14)  # force on the single end
    assert np.allclose(f[1:], 4e6 * du * w, rtol=1e-14)  # spread with the weights
    with pytest.raises(FemError):
        distributing_spring(1.0, 0.0, [0.5, 0.6])


def test_local_flexibility_matches_clamped_beam_formulas():
    from railvti.fem.elements.beam2d import timoshenko2d_local_flexibility

    E, nu, A, I, kappa, L = 2.1e11, 0.3, 7.67e-3, 3.055e-5, 0.4, 0.15
    G = E / (2 * (1 + nu))
    xi = np.array([0.0, 0.2, 0.5, 0.7, 1.0])
    a, b = xi * L, (1 - xi) * L
    # Euler-Bernoulli: clamped-clamped point-load deflection a^3 b^3 / (3 E I L^3)
    f_eb = timoshenko2d_local_flexibility(xi, L, E, np.inf, A, I, kappa)
    np.testing.assert_allclose(f_eb, a**3 * b**3 / (3 * E * I * L**3), rtol=1e-10, atol=1e-25)
    # Timoshenko at mid-span: symmetry makes bending and shear additive,
    # L^3 / (192 E I) + L / (4 kappa G A)
    f_mid = timoshenko2d_local_flexibility(0.5, L, E, G, A, I, kappa)[0]
    assert f_mid == pytest.approx(L**3 / (192 * E * I) + L / (4 * kappa * G * A), rel=1e-10)
    # zero at the nodes, where the nodal interpolation is already exact
    f = timoshenko2d_local_flexibility(xi, L, E, G, A, I, kappa)
    assert f[0] == 0.0 and f[-1] == 0.0


def test_local_flexibility_completes_the_interpolated_deflection():
    # a simply supported span of 8 elements; load inside element 3 at xi = 0.37:
    # interpolated FE deflection + local flexibility * P = deflection of a mesh
    # that has a node at the load point (exact for end-loaded Timoshenko elements)
    from railvti.fem.assembly import ElementGroup, Pattern
    from railvti.fem.constraints import Elimination
    from railvti.fem.elements.beam2d import (
        timoshenko2d_local_flexibility,
        timoshenko2d_shape,
        timoshenko2d_stiffness,
        timoshenko_phi,
    )
    from railvti.fem.solvers import factorize

    E, G, A, I, kappa, span = 2.1e11, 8.08e10, 7.67e-3, 3.055e-5, 0.4, 1.2

    def solve(x_nodes, load_node=None, load_e=None, xi=None):
        n = x_nodes.size
        Le = np.diff(x_nodes)
        dofs = np.stack(
            [
                2 * np.arange(n - 1),
                2 * np.arange(n - 1) + 1,
                2 * np.arange(1, n),
                2 * np.arange(1, n) + 1,
            ],
            axis=1,
        )
        g = ElementGroup(dofs)
        K = Pattern(2 * n, [g]).assemble({g: timoshenko2d_stiffness(E, G, A, I, kappa, Le)})
        f = np.zeros(2 * n)
        if load_node is not None:
            f[2 * load_node] = -1.0
        else:
            phi = timoshenko_phi(E, G, A, I, kappa, Le[load_e])
            f[dofs[load_e]] -= timoshenko2d_shape(xi, Le[load_e], phi)[0]
        el = Elimination(2 * n, [0, 2 * (n - 1)])
        return el.expand(factorize(el.matrix(K)).solve(el.rhs(K, f))), dofs, Le

    x = np.linspace(0, span, 9)
    e, xi = 3, 0.37
    u, dofs, Le = solve(x, load_e=e, xi=xi)
    phi = timoshenko_phi(E, G, A, I, kappa, Le[e])
    w_interp = timoshenko2d_shape(xi, Le[e], phi)[0] @ u[dofs[e]]
    w_corrected = w_interp - timoshenko2d_local_flexibility(xi, Le[e], E, G, A, I, kappa)[0]
    xp = x[e] + xi * Le[e]
    x_ref = np.sort(np.r_[x, xp])
    u_ref, _, _ = solve(x_ref, load_node=int(np.searchsorted(x_ref, xp)))
    w_ref = u_ref[2 * int(np.searchsorted(x_ref, xp))]
    # exact to round-off: both are exact Timoshenko solutions of the same problem
    assert w_corrected == pytest.approx(w_ref, rel=1e-9)
    # and the correction matters: the interpolation alone misses > 1 % here
    assert abs(w_interp / w_ref - 1) > 1e-2
