"""Verification of the 8-node brick (fem.elements.hex8) against analytic references."""

import numpy as np
import pytest
import scipy.sparse.linalg as spla
from boxmesh import box_mesh
from railvti.fem.assembly import ElementGroup, Pattern
from railvti.fem.elements.hex8 import (
    HEX8_FACES,
    HEX8_NODES_REF,
    Hex8Formulation,
    hex8_boundary_faces,
    hex8_mass,
    hex8_stiffness,
    hex8_strain_matrix,
    hex8_stress,
    hex8_volume,
)
from railvti.fem.materials import isotropic_D
from railvti.fem.quadrature import hex_gauss

FORMS = list(Hex8Formulation)


def assemble(nodes, conn, Ke):
    dofs = (3 * conn[:, :, None] + np.arange(3)).reshape(len(conn), 24)
    g = ElementGroup(dofs, "hex")
    return Pattern(3 * len(nodes), [g]).assemble({g: Ke}), dofs


def distorted_element(seed=1):
    rng = np.random.default_rng(seed)
    return (0.5 * HEX8_NODES_REF + 0.12 * rng.uniform(-1, 1, (8, 3)))[None]


def rigid_modes(X):
    """The 6 rigid-body displacement vectors of nodes X (8,3), shape (24, 6)."""
    R = np.zeros((8, 3, 6))
    for i in range(3):
        R[:, i, i] = 1.0
    for k, (a, b) in enumerate([(1, 2), (2, 0), (0, 1)]):  # rotations about x, y, z
        R[:, a, 3 + k] = -X[:, b]
        R[:, b, 3 + k] = X[:, a]
    return R.reshape(24, 6)


D_ISO = isotropic_D(210e9, 0.3)


@pytest.mark.parametrize("form", FORMS)
def test_patch_test_distorted(form):
    # 2x2x2 patch of the unit cube; interior, face and edge nodes moved (within their
    # faces/edges, so the patch stays a cube) -> all 8 elements are distorted.
    nodes, conn = box_mesh(2, 2, 2, 1.0, 1.0, 1.0)
    rng = np.random.default_rng(7)
    on = [np.isclose(nodes[:, d], 0) | np.isclose(nodes[:, d], 1) for d in range(3)]
    for d in range(3):
        move = ~on[d]
        nodes[move, d] += rng.uniform(-0.15, 0.15, move.sum())
    interior = ~(on[0] | on[1] | on[2])
    assert interior.sum() == 1
    D = isotropic_D(1.0, 0.3)
    K, _ = assemble(nodes, conn, hex8_stiffness(nodes[conn], D, form))
    A = np.array([[1.0, 0.3, -0.2], [0.1, -0.5, 0.4], [0.25, -0.15, 0.8]]) * 1e-3
    u_exact = (nodes @ A.T + np.array([1e-3, -2e-3, 3e-3])).ravel()
    free = np.repeat(interior, 3)
    u = u_exact.copy()
    u[free] = 0.0
    Kd = K.tocsc()
    rhs = -(Kd[free][:, ~free] @ u_exact[~free])
    u[free] = spla.spsolve(Kd[free][:, free], rhs)
    # 1e-12 relative: a passed patch test is exact up to round-off of O(1) matrices
    np.testing.assert_allclose(u[free], u_exact[free], rtol=0, atol=1e-12 * np.abs(u).max())
    eps = np.array(
        [A[0, 0], A[1, 1], A[2, 2], A[1, 2] + A[2, 1], A[0, 2] + A[2, 0], A[0, 1] + A[1, 0]]
    )
    sig = hex8_stress(nodes[conn], D, u[(3 * conn[:, :, None] + np.arange(3)).reshape(-1, 24)])
    # same round-off argument for the constant stress in every element
    np.testing.assert_allclose(sig, np.tile(D @ eps, (8, 1)), atol=1e-12 * np.abs(D @ eps).max())


@pytest.mark.parametrize("form", FORMS)
def test_rigid_body_modes_and_symmetry(form):
    X = distorted_element()
    K = hex8_stiffness(X, D_ISO, form)[0]
    scale = np.abs(K).max()
    # symmetry to round-off (1e-13 of the largest entry; condensation symmetrised)
    np.testing.assert_allclose(K, K.T, atol=1e-13 * scale)
    ev = np.linalg.eigvalsh(K)
    # exactly six zero eigenvalues: zero means < 1e-10 of the largest (round-off
    # level), and the seventh must be a genuine deformation mode (> 1e-4)
    assert np.sum(np.abs(ev) < 1e-10 * ev.max()) == 6
    assert ev[6] > 1e-4 * ev.max()
    assert ev.min() > -1e-10 * ev.max()
    # the null space is spanned by translations and rotations
    R = rigid_modes(X[0])
    np.testing.assert_allclose(K @ R, 0.0, atol=1e-10 * scale * np.abs(R).max())


def test_full_stiffness_is_energy_gradient():
    """K u equals the finite-difference gradient of an independently integrated energy."""
    X = distorted_element(3)
    D = isotropic_D(1.0, 0.25)
    K = hex8_stiffness(X, D, Hex8Formulation.FULL)[0]
    pts, w = hex_gauss(2)
    B, det = hex8_strain_matrix(X, pts)

    def energy(u):
        eps = B[0] @ u  # (Q, 6)
        return 0.5 * np.sum(w * det[0] * np.einsum("qi,ij,qj->q", eps, D, eps))

    u = np.random.default_rng(5).normal(size=24)
    h = 1e-6
    grad = np.array([(energy(u + h * e) - energy(u - h * e)) / (2 * h) for e in np.eye(24)])
    # central difference of a quadratic is exact; 1e-7 relative covers round-off / h
    np.testing.assert_allclose(grad, K @ u, rtol=0, atol=1e-7 * np.abs(K @ u).max())


def test_incompatible_is_softer_but_same_on_linear_fields():
    X = distorted_element(4)
    KF = hex8_stiffness(X, D_ISO, Hex8Formulation.FULL)[0]
    KI = hex8_stiffness(X, D_ISO, Hex8Formulation.INCOMPATIBLE)[0]
    # condensation removes energy: KF - KI is positive semi-definite (round-off 1e-10)
    ev = np.linalg.eigvalsh(KF - KI)
    assert ev.min() > -1e-10 * np.abs(KF).max()
    assert ev.max() > 1e-3 * np.abs(KF).max()  # and genuinely softer in bending
    # for a linear field the incompatible modes stay inactive: same energy (round-off)
    A = np.random.default_rng(2).normal(size=(3, 3))
    u = (X[0] @ A.T).ravel()
    assert u @ KI @ u == pytest.approx(u @ KF @ u, rel=1e-10)


def test_mass_totals():
    # frustum with square sections, planar faces: exactly represented by the trilinear map
    a, b, h = 0.6, 1.0, 0.8
    Xr = HEX8_NODES_REF
    X = np.empty((8, 3))
    side = np.where(Xr[:, 2] > 0, a, b) / 2
    X[:, 0] = Xr[:, 0] * side
    X[:, 1] = Xr[:, 1] * side
    X[:, 2] = (Xr[:, 2] + 1) * h / 2
    V_exact = h / 3 * (a * a + a * b + b * b)
    rng = np.random.default_rng(0)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))  # rotated + shifted: same volume
    Xe = np.stack([X, X @ Q.T + 2.0])
    rho = np.array([2000.0, 1500.0])
    # volumes: 2x2x2 Gauss integrates the trilinear Jacobian exactly (round-off 1e-12)
    np.testing.assert_allclose(hex8_volume(Xe), V_exact, rtol=1e-12)
    for lumped in (False, True):
        M = hex8_mass(Xe, rho, lumped=lumped)
        np.testing.assert_allclose(M, np.swapaxes(M, 1, 2), atol=1e-12 * M.max())
        for d in range(3):  # total mass per translation direction, exact to round-off
            np.testing.assert_allclose(M[:, d::3, d::3].sum(axis=(1, 2)), rho * V_exact, rtol=1e-12)
        # no coupling between directions
        assert np.all(M[:, 0::3, 1::3] == 0.0)
        if lumped:
            assert np.all(np.diagonal(M, axis1=1, axis2=2) > 0)
            assert np.count_nonzero(M) == 2 * 24
    # consistent mass: a rigid translation has kinetic energy m v^2 / 2 (round-off)
    M = hex8_mass(Xe[:1], 1.0)[0]
    t = np.tile([0.0, 0.0, 1.0], 8)
    assert t @ M @ t == pytest.approx(V_exact, rel=1e-12)


def cantilever_tip(form, nx=10, ny=1, nz=1, L=10.0, b=1.0, h=1.0, E=1.0e7, P=1.0):
    nodes, conn = box_mesh(nx, ny, nz, L, b, h)
    D = isotropic_D(E, 0.0)
    K, _ = assemble(nodes, conn, hex8_stiffness(nodes[conn], D, form))
    f = np.zeros(K.shape[0])
    tip = np.isclose(nodes[:, 0], L)
    f[3 * np.nonzero(tip)[0] + 2] = P / tip.sum()  # equal nodal shares: uniform on a 1x1 grid
    fixed = np.repeat(np.isclose(nodes[:, 0], 0.0), 3)
    u = np.zeros_like(f)
    Kc = K.tocsc()
    u[~fixed] = spla.spsolve(Kc[~fixed][:, ~fixed], f[~fixed])
    return u[3 * np.nonzero(tip)[0] + 2].mean()


def timoshenko_tip(L=10.0, b=1.0, h=1.0, E=1.0e7, nu=0.0, P=1.0):
    I = b * h**3 / 12
    G = E / (2 * (1 + nu))
    kappa = 10 * (1 + nu) / (12 + 11 * nu)  # rectangle (Cowper 1966), 5/6 at nu = 0
    return P * L**3 / (3 * E * I) + P * L / (kappa * G * b * h)


def test_cantilever_incompatible_vs_full_locking():
    ref = timoshenko_tip()
    err_i = cantilever_tip(Hex8Formulation.INCOMPATIBLE) / ref - 1
    err_f = cantilever_tip(Hex8Formulation.FULL) / ref - 1
    # 2 %: beam theory vs 3D (clamp/load distribution) and 10 elements of linear moment
    assert abs(err_i) < 0.02, err_i
    # fully integrated bricks with one element through the depth lock in shear
    assert err_f < -0.20, err_f


def test_boundary_faces_outward_and_complete():
    nodes, conn = box_mesh(3, 2, 2, 3.0, 2.0, 2.0)
    faces, el, lf = hex8_boundary_faces(conn)
    assert len(faces) == 2 * (3 * 2 + 3 * 2 + 2 * 2)  # structured box: faces on the 6 sides
    x = nodes[faces]
    n = np.cross(x[:, 1] - x[:, 0], x[:, 3] - x[:, 0])
    outward = x.mean(axis=1) - nodes.mean(axis=0)
    assert np.all(np.einsum("fi,fi->f", n, outward) > 0)
    np.testing.assert_array_equal(faces, conn[el][np.arange(len(el))[:, None], HEX8_FACES[lf]])
