"""Decaying infinite elements with Lysmer-Kuhlemeyer dashpots (fem.elements.infinite).

Element matrices are checked against analytic 1D far fields and an independent
Gauss-Laguerre integration; the wave tests send P and S pulses down a
laterally constrained column of hex8 elements ended by one infinite element
and measure the reflected energy against a longer reference column.
"""

import numpy as np
import pytest
import scipy.sparse.linalg as spla
from boxmesh import box_mesh
from railvti.fem.assembly import ElementGroup, Pattern
from railvti.fem.elements.hex8 import hex8_mass, hex8_stiffness
from railvti.fem.elements.infinite import (
    infinite_face_matrices,
    infinite_mass,
    infinite_stiffness,
    lysmer_damping,
    quad4_shape,
)
from railvti.fem.materials import ElasticMaterial
from railvti.fem.quadrature import hex_laguerre

MAT = ElasticMaterial(E=5.0e7, nu=0.25, density=2000.0)
CP, CS = MAT.wave_speeds
LAM, MU = MAT.lame


def rotation(seed):
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q * np.sign(np.diag(r))


def square_face(a, Q):
    """Square face of side a in the plane normal to Q[:, 2] (rotated frame)."""
    ref = np.array([[0, 0, 0], [a, 0, 0], [a, a, 0], [0, a, 0]], dtype=float)
    return (ref @ Q.T)[None]


@pytest.mark.parametrize("seed", [0, 1])
def test_uniform_face_motion_matches_1d_far_field(seed):
    a, L = 1.5, 4.0
    Q = rotation(seed)
    n = Q[:, 2]
    K, M, C = (m[0] for m in infinite_face_matrices(square_face(a, Q), n, MAT, L))
    A = a * a
    for d, modulus, c in [(Q[:, 0], MU, CS), (Q[:, 1], MU, CS), (n, LAM + 2 * MU, CP)]:
        u = np.tile(d, 4)
        # u exp(-s/L): eps = u/L exp(-s/L) -> u K u = modulus A / (2 L); round-off 1e-12
        assert u @ K @ u == pytest.approx(modulus * A / (2 * L), rel=1e-12)
        assert u @ M @ u == pytest.approx(MAT.density * A * L / 2, rel=1e-12)
        # Lysmer-Kuhlemeyer: rho c_p normal, rho c_s tangential, times the area
        assert u @ C @ u == pytest.approx(MAT.density * c * A, rel=1e-12)
    for mat in (K, M, C):
        np.testing.assert_allclose(mat, mat.T, atol=1e-12 * np.abs(mat).max())
    # any non-zero face motion strains the decaying field: K positive definite
    assert np.linalg.eigvalsh(K).min() > 1e-8 * np.abs(K).max()


@pytest.mark.parametrize(
    "warp, tol",
    [
        # parallelogram face: the element's 3x3 face rule is exact -> round-off 1e-10
        (False, 1e-10),
        # warped quadrilateral: J^-1 is rational; 3x3 points measured ~1e-5 off 6x6
        (True, 1e-4),
    ],
)
def test_stiffness_and_mass_against_gauss_laguerre(warp, tol):
    """Independent 3D integration: Gauss-Legendre on the face x Gauss-Laguerre outward."""
    rng = np.random.default_rng(3)
    Xf = np.array([[0, 0, 0], [1.2, 0.1, 0], [1.4, 1.1, 0], [0.2, 1.0, 0]], dtype=float)
    if warp:
        Xf[2, :2] = [1.0, 0.9]
        Xf[:, 2] = 0.05 * rng.normal(size=4)
    Xf = Xf @ rotation(5).T
    outward = np.cross(Xf[1] - Xf[0], Xf[3] - Xf[0]) + 0.3 * (Xf[1] - Xf[0])  # oblique
    L = 2.5
    K = infinite_stiffness(Xf[None], outward, MAT.D, L)[0]
    M = infinite_mass(Xf[None], outward, MAT.density, L)[0]
    nhat = outward / np.linalg.norm(outward)
    # weight exp(-2 s / L); the explicit field below carries exp(-s/L) per factor, so
    # the integrand divided by the weight is polynomial in s and 3 Laguerre points suffice
    pts, wts = hex_laguerre(6, 3, L / 2)
    Kr = np.zeros((12, 12))
    Mr = np.zeros((12, 12))
    for (xi, eta, sk), wk in zip(pts, wts, strict=True):
        N, dN = quad4_shape([[xi, eta]])
        J = np.vstack([dN[0].T @ Xf, nhat])  # rows: dx/dxi, dx/deta, dx/ds
        e = np.exp(-sk / L)
        gref = np.column_stack([dN[0] * e, -N[0][:, None] * e / L])  # (4, 3)
        g = np.linalg.solve(J, gref.T).T
        B = np.zeros((6, 12))
        for i in range(4):
            gx, gy, gz = g[i]
            B[:, 3 * i : 3 * i + 3] = [
                [gx, 0, 0],
                [0, gy, 0],
                [0, 0, gz],
                [0, gz, gy],
                [gz, 0, gx],
                [gy, gx, 0],
            ]
        Nm = np.kron(N[0] * e, np.eye(3))
        wt = wk * abs(np.linalg.det(J)) / e**2  # divide out the weight function
        Kr += wt * (B.T @ MAT.D @ B)
        Mr += wt * MAT.density * (Nm.T @ Nm)
    np.testing.assert_allclose(K, Kr, atol=tol * np.abs(Kr).max())
    np.testing.assert_allclose(M, Mr, atol=tol * np.abs(Mr).max())


def test_lysmer_damping_on_warped_face_uses_local_normal():
    Q = rotation(2)
    Xf = square_face(2.0, Q)
    C = lysmer_damping(Xf, MAT.density, CP, CS)[0]
    # a rigid rotation of the same face rotates C: C' = R C R^T (round-off)
    R = rotation(9)
    C2 = lysmer_damping(Xf @ R.T, MAT.density, CP, CS)[0]
    Rb = np.kron(np.eye(4), R)
    np.testing.assert_allclose(C2, Rb @ C @ Rb.T, atol=1e-12 * np.abs(C).max())


# --------------------------------------------------------------------------- waves

H_ELEM = 1.0  # element size (m)
N_LAMBDA = 20  # elements per dominant wavelength of the Ricker pulse
Z_REC = 25.0  # receiver depth (m)
PULSE = 2.4 * N_LAMBDA * H_ELEM  # spatial length of the Ricker pulse, 2 x 1.2 / f0 (m)


def ricker(t, f0, t0):
    x = (np.pi * f0 * (t - t0)) ** 2
    return (1 - 2 * x) * np.exp(-x)


def newmark(M, C, K, f, load, dt, nt, rec):
    """Average-acceleration Newmark (trapezoidal rule), velocity history at DOF ``rec``."""
    beta, gam = 0.25, 0.5
    lu = spla.splu((M / (beta * dt * dt) + C * (gam / (beta * dt)) + K).tocsc())
    u = np.zeros(K.shape[0])
    v = np.zeros_like(u)
    a = np.zeros_like(u)
    out = np.zeros(nt + 1)
    for k in range(nt):
        rhs = (
            f * load((k + 1) * dt)
            + M @ (u / (beta * dt * dt) + v / (beta * dt) + (0.5 / beta - 1) * a)
            + C @ (gam / (beta * dt) * u + (gam / beta - 1) * v + dt * (gam / (2 * beta) - 1) * a)
        )
        u1 = lu.solve(rhs)
        a1 = (u1 - u) / (beta * dt * dt) - v / (beta * dt) - (0.5 / beta - 1) * a
        v = v + dt * ((1 - gam) * a + gam * a1)
        u, a = u1, a1
        out[k + 1] = v[rec]
    return out


def column_response(depth, wave, bottom, decay_length=None, use=("K", "C")):
    """Receiver velocity in a 1 x 1 x n column, top traction pulse, uniaxial motion.

    ``wave`` "P": only u_z free (constrained laterally); "S": only u_x free.
    ``bottom``: "fixed" or "infinite" (one infinite element, matrices in ``use``).
    """
    nz = int(round(depth / H_ELEM))
    nodes, conn = box_mesh(1, 1, nz, H_ELEM, H_ELEM, depth)
    nodes[:, 2] -= depth  # top at z = 0, bottom at z = -depth
    dofs = (3 * conn[:, :, None] + np.arange(3)).reshape(-1, 24)
    n = 3 * len(nodes)
    bot = np.nonzero(np.isclose(nodes[:, 2], -depth))[0][[0, 2, 3, 1]]  # counter-clockwise
    gh = ElementGroup(dofs, "hex")
    gi = ElementGroup((3 * bot[:, None] + np.arange(3)).reshape(1, 12), "infinite")
    pat = Pattern(n, [gh, gi])
    X = nodes[conn]
    Ki, Mi, Ci = infinite_face_matrices(
        nodes[bot][None], [0.0, 0.0, -1.0], MAT, decay_length or 1.0
    )
    on = bottom == "infinite"
    zero = np.zeros_like(Ki)
    K = pat.assemble({gh: hex8_stiffness(X, MAT.D), gi: Ki if on and "K" in use else zero})
    M = pat.assemble({gh: hex8_mass(X, MAT.density), gi: Mi if on and "M" in use else zero})
    C = pat.assemble({gh: np.zeros((len(conn), 24, 24)), gi: Ci if on and "C" in use else zero})
    c, comp = (CP, 2) if wave == "P" else (CS, 0)
    keep = np.zeros((len(nodes), 3), dtype=bool)
    keep[:, comp] = True
    if bottom == "fixed":
        keep[bot] = False
    free = np.nonzero(keep.ravel())[0]
    K, M, C = (A.tocsr()[free][:, free].tocsc() for A in (K, M, C))
    f = np.zeros(n)
    top = np.nonzero(np.isclose(nodes[:, 2], 0.0))[0]
    f[3 * top + comp] = 0.25 * H_ELEM**2 * 1.0e3  # 1 kPa peak traction, equal nodal shares
    rec = np.searchsorted(free, 3 * np.nonzero(np.isclose(nodes[:, 2], -Z_REC))[0][0] + comp)
    f0 = c / (N_LAMBDA * H_ELEM)
    dt = 0.25 * H_ELEM / c  # ~ 80 steps per dominant period
    t_end = (2 * TRUNC_DEPTH - Z_REC + PULSE) / c  # reflected pulse has passed the receiver
    nt = int(np.ceil(t_end / dt))
    v = newmark(M, C, K, f[free], lambda t: ricker(t, f0, 1.2 / f0), dt, nt, rec)
    return np.arange(nt + 1) * dt * c, v  # travel distance c t (m), velocity (m/s)


TRUNC_DEPTH = 50.0  # truncated column (m): incident and reflected pulses separate at Z_REC
REF_DEPTH = 80.0  # reference: its bottom echo reaches Z_REC after t_end


def reflected_energy(wave, bottom, **kw):
    """Energy of (truncated - reference) over incident energy at the receiver."""
    # time windows: incident and reflected pulses separate at the receiver, and the
    # reference column's own bottom echo arrives after the end of the record
    assert TRUNC_DEPTH - Z_REC > PULSE / 2
    assert 2 * REF_DEPTH - Z_REC > 2 * TRUNC_DEPTH - Z_REC + PULSE
    ct, v_ref = column_response(REF_DEPTH, wave, "fixed")
    _, v = column_response(TRUNC_DEPTH, wave, bottom, **kw)
    incident = np.sum(v_ref[ct < Z_REC + PULSE] ** 2)
    return np.sum((v - v_ref) ** 2) / incident


@pytest.mark.parametrize("wave", ["P", "S"])
def test_normal_incidence_reflection(wave):
    # recommended dynamic use: K + C with L = source-to-boundary distance
    r_kc = reflected_energy(wave, "infinite", decay_length=TRUNC_DEPTH, use=("K", "C"))
    # dashpots alone
    r_c = reflected_energy(wave, "infinite", use=("C",))
    # a fixed bottom reflects everything (the measure can fail): > 90 %
    r_fixed = reflected_energy(wave, "fixed")
    # 5 %: the brief's absorbing-boundary criterion (Lysmer-Kuhlemeyer is exact for
    # plane waves at normal incidence; the static K adds ~ (c / (2 omega L))^2)
    assert r_kc < 0.05, r_kc
    assert r_c < 0.05, r_c
    assert r_fixed > 0.9, r_fixed
