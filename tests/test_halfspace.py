"""Point load on an elastic half-space: hex8 box with fixed or infinite-element boundaries.

Quarter model (symmetry planes x = 0 and y = 0), surface z = 0, box
[0, R]^2 x [-R, 0] graded toward the load. The far sides x = R, y = R and the
bottom z = -R are either fixed or carry decaying infinite elements
(:mod:`railvti.fem.elements.infinite`, decay length L = R, the recommended value).
"""

import numpy as np
import pytest
import scipy.sparse.linalg as spla
from boxmesh import box_from_axes
from railvti.fem.assembly import ElementGroup, Pattern
from railvti.fem.elements.hex8 import hex8_boundary_faces, hex8_mass, hex8_stiffness
from railvti.fem.elements.infinite import infinite_face_matrices
from railvti.fem.materials import ElasticMaterial

MAT = ElasticMaterial(E=5.0e7, nu=0.25, density=2000.0)
P = 1.0e3  # total vertical point load (N)


def graded(n, R, p=1.5):
    """n+1 coordinates on [0, R], element size growing as a power law away from 0."""
    return R * (np.arange(n + 1) / n) ** p


def quarter_model(s, boundary, use=("K", "C")):
    """Reduced K, M, C of the quarter half-space box on axis coordinates ``s``.

    boundary: "fixed" or "infinite"; ``use``: which infinite-element matrices to add.
    Returns nodes, K, M, C (free DOFs) and the free-DOF index array.
    """
    R = s[-1]
    nodes, conn = box_from_axes(s, s, -s[::-1])
    faces, _, _ = hex8_boundary_faces(conn)
    c = nodes[faces].mean(axis=1)
    far = np.isclose(c[:, 0], R) | np.isclose(c[:, 1], R) | np.isclose(c[:, 2], -R)
    faces = faces[far]
    x = nodes[faces]
    normal = np.cross(x[:, 1] - x[:, 0], x[:, 3] - x[:, 0])  # outward (HEX8_FACES order)
    ndof = 3 * len(nodes)
    gh = ElementGroup((3 * conn[:, :, None] + np.arange(3)).reshape(-1, 24), "hex")
    gi = ElementGroup((3 * faces[:, :, None] + np.arange(3)).reshape(-1, 12), "infinite")
    pat = Pattern(ndof, [gh, gi])
    Ki, Mi, Ci = infinite_face_matrices(x, normal, MAT, decay_length=R)
    on = boundary == "infinite"
    zero = np.zeros_like(Ki)
    X = nodes[conn]
    K = pat.assemble({gh: hex8_stiffness(X, MAT.D), gi: Ki if on and "K" in use else zero})
    M = pat.assemble({gh: hex8_mass(X, MAT.density), gi: Mi if on and "M" in use else zero})
    C = pat.assemble({gh: np.zeros((len(conn), 24, 24)), gi: Ci if on and "C" in use else zero})
    fix = np.zeros((len(nodes), 3), dtype=bool)
    fix[np.isclose(nodes[:, 0], 0.0), 0] = True  # symmetry plane x = 0
    fix[np.isclose(nodes[:, 1], 0.0), 1] = True  # symmetry plane y = 0
    if not on:
        fix[np.unique(faces)] = True
    free = np.nonzero(~fix.ravel())[0]
    K, M, C = (A.tocsr()[free][:, free].tocsc() for A in (K, M, C))
    return nodes, K, M, C, free


def surface_dofs(nodes, free, radii):
    """Reduced indices of u_z at the surface nodes (x = r, y = 0, z = 0)."""
    idx = []
    for r in radii:
        node = np.nonzero(
            np.isclose(nodes[:, 0], r) & np.isclose(nodes[:, 1], 0.0) & np.isclose(nodes[:, 2], 0.0)
        )[0][0]
        idx.append(np.searchsorted(free, 3 * node + 2))
    return np.array(idx)


def load_vector(nodes, free):
    f = np.zeros(3 * len(nodes))
    origin = np.nonzero(np.all(np.isclose(nodes, 0.0), axis=1))[0][0]
    f[3 * origin + 2] = -P / 4  # quarter of the load on the quarter model
    return f[free]


def boussinesq_w(r):
    """Surface settlement of a point load on a half-space, w = P (1 - nu) / (2 pi G r)."""
    return P * (1 - MAT.nu) / (2 * np.pi * MAT.shear_modulus * r)


def static_error(boundary, n=10, R=10.0):
    s = graded(n, R)
    nodes, K, _, _, free = quarter_model(s, boundary)
    u = spla.spsolve(K, load_vector(nodes, free))
    radii = s[(s > 0.15 * R) & (s < 0.65 * R)]  # away from the singular load and the box
    w = -u[surface_dofs(nodes, free, radii)]
    rel = w / boussinesq_w(radii) - 1
    return np.sqrt(np.mean(rel**2)), rel


def test_boussinesq_infinite_elements_beat_fixed_box():
    err_fixed, rel_fixed = static_error("fixed")
    err_inf, rel_inf = static_error("infinite")
    # a fixed box is too stiff: it underestimates the settlement everywhere
    assert np.all(rel_fixed < 0)
    # infinite elements must at least halve the RMS truncation + discretisation error
    # (the exp(-s/L) far field is not the exact 1/r decay, so no tighter claim)
    assert err_inf < 0.5 * err_fixed, (err_inf, err_fixed)


@pytest.mark.slow
def test_harmonic_receptance_box_vs_three_times_larger_box():
    """Receptance K - w^2 M + i w C (SuperLU) on box R vs a box 3R with the same inner mesh."""
    R, n = 10.0, 6
    s = graded(n, R)
    s_big = np.concatenate([s, np.linspace(R, 3 * R, 7)[1:]])  # 3.3 m bricks outside
    radii = np.array([0.0, s[n // 2], s[n - 2]])
    freqs = np.array([3.0, 6.0])  # lambda_s = 33 m and 17 m (>= 5 bricks of 3.3 m)

    def receptance(model):
        nodes, K, M, C, free = model
        f = load_vector(nodes, free).astype(complex)
        idx = surface_dofs(nodes, free, radii)
        out = []
        for fr in freqs:
            w = 2 * np.pi * fr
            u = spla.splu((K - w * w * M + 1j * w * C).tocsc()).solve(f)
            out.append(-u[idx] / P)
        return np.array(out)

    ref = receptance(quarter_model(s_big, "infinite"))
    h_inf = receptance(quarter_model(s, "infinite"))
    h_fix = receptance(quarter_model(s, "fixed"))
    d_inf = np.abs(h_inf / ref - 1)
    d_fix = np.abs(h_fix / ref - 1)
    # the box with infinite elements + dashpots is much closer to the 3x box than a fixed box
    assert np.all(d_inf.max(axis=1) < 0.5 * d_fix.max(axis=1)), (d_inf, d_fix)
    # at the load point the near field (shared inner mesh) dominates: 5 % leaves room
    # for the residual reflections of both truncated boxes
    assert np.all(d_inf[:, 0] < 0.05), d_inf
