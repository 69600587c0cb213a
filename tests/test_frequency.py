"""Direct frequency sweep (fem.frequency): closed-form receptance of a damped
2-DOF system, and independence of the result from SuperLU's column ordering."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from boxmesh import box_mesh
from railvti.fem.assembly import ElementGroup, Pattern
from railvti.fem.elements.hex8 import hex8_mass, hex8_stiffness
from railvti.fem.errors import FemError
from railvti.fem.frequency import frequency_response
from railvti.fem.materials import ElasticMaterial


def test_two_dof_damped_receptance_matches_closed_form():
    """Chain ground -k1- m1 -k2- m2 with dashpots c1, c2 in parallel with the springs.

    Closed form: D(w) = [[k1 + k2 - w^2 m1 + i w (c1 + c2), -(k2 + i w c2)],
    [-(k2 + i w c2), k2 - w^2 m2 + i w c2]] and H = D^-1 by the 2x2 adjugate:
    H11 = D22 / det, H21 = -D21 / det, H22 = D11 / det.
    """
    m1, m2 = 300.0, 50.0  # kg
    k1, k2 = 2.0e7, 5.0e6  # N/m
    c1, c2 = 4.0e3, 1.5e3  # N s/m (non-proportional: modes are complex)
    M = sp.diags([m1, m2])
    K = sp.csc_matrix([[k1 + k2, -k2], [-k2, k2]])
    C = sp.csc_matrix([[c1 + c2, -c2], [-c2, c2]])
    f = np.geomspace(1.0, 2000.0, 60)  # Hz, across both resonances (~30 and ~60 Hz)
    w = 2 * np.pi * f
    d11 = k1 + k2 - w**2 * m1 + 1j * w * (c1 + c2)
    d12 = -(k2 + 1j * w * c2)
    d22 = k2 - w**2 * m2 + 1j * w * c2
    det = d11 * d22 - d12**2
    for node, H_ref in (
        (0, np.column_stack([d22, -d12]) / det[:, None]),
        (1, np.column_stack([-d12, d11]) / det[:, None]),
    ):
        load = np.zeros(2)
        load[node] = 1.0
        H = frequency_response(M, C, K, load, f, [0, 1])
        # 2x2 complex LU vs the adjugate formula: both round-off, cond(D) < 1e4 here
        np.testing.assert_allclose(H, H_ref, rtol=1e-10, atol=0)
    # reciprocity H12 = H21 (symmetric matrices), same round-off bound
    H0 = frequency_response(M, C, K, np.array([1.0, 0.0]), f, [1])[:, 0]
    H1 = frequency_response(M, C, K, np.array([0.0, 1.0]), f, [0])[:, 0]
    np.testing.assert_allclose(H0, H1, rtol=1e-10)


def _damped_block():
    """Small 3D hex8 block, Rayleigh damping, bottom spring-supported (1 k per DOF)."""
    nodes, conn = box_mesh(6, 3, 4, 3.0, 1.5, 2.0)
    mat = ElasticMaterial(E=1.0e8, nu=0.3, density=1800.0)
    X = nodes[conn]
    Ke = hex8_stiffness(X, np.broadcast_to(mat.D, (len(conn), 6, 6)))
    Me = hex8_mass(X, np.full(len(conn), mat.density))
    dofs = (3 * conn[:, :, None] + np.arange(3)).reshape(len(conn), 24)
    g = ElementGroup(dofs, "hex")
    pat = Pattern(3 * len(nodes), [g])
    K = pat.assemble({g: Ke}).tocsc()
    M = pat.assemble({g: Me}).tocsc()
    bottom = np.flatnonzero(nodes[:, 1] == 0.0)
    kb = np.zeros(K.shape[0])
    kb[(3 * bottom[:, None] + np.arange(3)).ravel()] = 1e-2 * K.diagonal().max()
    K = (K + sp.diags(kb)).tocsc()
    C = (20.0 * M + 2e-4 * K).tocsc()
    return M, C, K, nodes


def test_result_is_independent_of_the_column_ordering():
    """MMD_AT_PLUS_A (used) against COLAMD and NATURAL orderings of the same matrix."""
    M, C, K, nodes = _damped_block()
    n = K.shape[0]
    load = np.zeros(n)
    top = np.flatnonzero(nodes[:, 1] == nodes[:, 1].max())
    load[3 * top + 1] = -1.0
    dofs = np.arange(1, n, 3)
    freqs = np.array([5.0, 40.0, 150.0, 400.0])  # Hz: below and above the first modes
    H = frequency_response(M, C, K, load, freqs, dofs)
    for spec in ("COLAMD", "NATURAL"):
        for i, f in enumerate(freqs):
            w = 2 * np.pi * f
            A = (K - w * w * M + 1j * w * C).tocsc()
            ref = spla.splu(A, permc_spec=spec).solve(load.astype(complex))[dofs]
            # orderings change only the round-off: relative 1e-8 >> eps cond(A) on this block
            np.testing.assert_allclose(H[i], ref, rtol=0, atol=1e-8 * np.abs(ref).max())


def test_rejects_non_positive_frequencies():
    M = sp.identity(2, format="csc")
    with pytest.raises(FemError):
        frequency_response(M, M, M, np.ones(2), [0.0, 1.0], [0])


def test_symmetric_mode_keeps_the_symmetric_ordering():
    """Fill of the symmetric-mode factor: not above COLAMD's on a 3D block (the point
    of the switch); the solve is accurate to round-off."""
    from railvti.fem.solvers import Backend, factorize

    M, C, K, _ = _damped_block()
    w = 2 * np.pi * 150.0
    A = (K - w * w * M + 1j * w * C).tocsc()
    fac = factorize(A, Backend.SUPERLU, symmetric=True)
    colamd = spla.splu(A, permc_spec="COLAMD")
    assert fac.nnz_factor() <= colamd.L.nnz + colamd.U.nnz
    b = np.random.default_rng(1).standard_normal(A.shape[0]) + 0j
    x = fac.solve(b)
    # normwise backward error of a stable LU is O(n eps) ~ 1e-13 here; 1e-11 is loose
    berr = np.linalg.norm(A @ x - b) / (spla.norm(A, 1) * np.linalg.norm(x))
    assert berr < 1e-11, berr


def test_given_ordering_solves_accurately_with_less_fill_than_colamd():
    """``factorize(..., ordering=P)`` (the reduced 3D receptance's factor): the permuted
    diagonal-pivot LU solves ``A x = b`` in the original numbering, fills no more than
    COLAMD, and a malformed permutation is rejected with the expected size."""
    from railvti.fem.solvers import Backend, factorize, fill_reducing_ordering

    M, C, K, _ = _damped_block()
    perm = fill_reducing_ordering(K)
    assert np.array_equal(np.sort(perm), np.arange(K.shape[0]))
    w = 2 * np.pi * 150.0
    A = (K - w * w * M + 1j * w * C).tocsc()
    fac = factorize(A, Backend.SUPERLU, ordering=perm)
    colamd = spla.splu(A, permc_spec="COLAMD")
    assert fac.nnz_factor() <= colamd.L.nnz + colamd.U.nnz
    b = np.random.default_rng(2).standard_normal((A.shape[0], 2)) + 0j
    x = fac.solve(b)
    # as above: backward error of a stable LU, O(n eps); 1e-11 is loose
    berr = np.linalg.norm(A @ x - b) / (spla.norm(A, 1) * np.linalg.norm(x))
    assert berr < 1e-11, berr
    with pytest.raises(FemError, match="permutation of range"):
        factorize(A, Backend.SUPERLU, ordering=perm[:-1])
