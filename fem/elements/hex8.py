"""8-node hexahedron (trilinear brick) for 3D isotropic/anisotropic linear elasticity.

Node ordering is that of ``VTK_HEXAHEDRON`` (cell type 12): nodes 0-3 are the
face ``zeta = -1`` counter-clockwise seen from ``+zeta``, nodes 4-7 the face
``zeta = +1`` in the same order, i.e. in reference coordinates::

    0 (-1,-1,-1)  1 (+1,-1,-1)  2 (+1,+1,-1)  3 (-1,+1,-1)
    4 (-1,-1,+1)  5 (+1,-1,+1)  6 (+1,+1,+1)  7 (-1,+1,+1)

Element DOFs are node-major: ``(ux0, uy0, uz0, ux1, ..., uz7)`` (24 per element).
Strains and stresses use the Voigt order of :mod:`railvti.fem.materials`,
``(xx, yy, zz, yz, xz, xy)`` with engineering shear strains.

Two stiffness formulations (:class:`Hex8Formulation`):

``FULL``
    Standard displacement element, 2x2x2 Gauss integration (ABAQUS C3D8).
    Locks in bending (parasitic shear), accurate in compression.
``INCOMPATIBLE``
    Wilson's incompatible modes (Wilson, Taylor, Doherty & Ghaboussi 1973)
    with the correction of Taylor, Beresford & Wilson (1976, IJNME 10,
    1211-1219): the 9 internal modes ``u_k = (1 - xi_k^2) a_k`` have their
    derivatives evaluated with the Jacobian at the element centre, scaled by
    ``det J0 / det J``, so that their strains integrate to zero over any
    (distorted) element and the patch test is passed. The internal DOFs are
    condensed statically per element (batched ``np.linalg.solve``). This is the
    analogue of ABAQUS C3D8I (which uses 13 modes); it is free of shear locking
    for rectangular elements in bending. The incompatible strains vanish at the
    element centre, so :func:`hex8_stress` needs no internal DOFs.

All routines are vectorised over the element axis ``E``; large batches are
processed in chunks of :data:`CHUNK` elements to bound memory.
"""

from __future__ import annotations

import enum

import numpy as np

from ..errors import FemError
from ..quadrature import hex_gauss
from .kinematics import btdb, inv3, strain_matrix

__all__ = [
    "Hex8Formulation",
    "HEX8_NODES_REF",
    "hex8_shape",
    "hex8_stiffness",
    "hex8_mass",
    "hex8_stress",
    "hex8_strain_matrix",
    "hex8_volume",
    "HEX8_FACES",
    "hex8_boundary_faces",
]

#: Elements processed per vectorised chunk (memory ~ CHUNK * 8 * 6 * 24 doubles per array).
CHUNK = 512

#: Reference coordinates of the 8 nodes, VTK_HEXAHEDRON order, shape (8, 3).
HEX8_NODES_REF = np.array(
    [
        [-1, -1, -1],
        [1, -1, -1],
        [1, 1, -1],
        [-1, 1, -1],
        [-1, -1, 1],
        [1, -1, 1],
        [1, 1, 1],
        [-1, 1, 1],
    ],
    dtype=float,
)


#: Local node numbers of the 6 faces, each ordered counter-clockwise seen from
#: outside (so ``(x1 - x0) x (x3 - x0)`` points outward): zeta=-1, zeta=+1,
#: eta=-1, xi=+1, eta=+1, xi=-1. Shape (6, 4).
HEX8_FACES = np.array(
    [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]],
    dtype=np.int64,
)


class Hex8Formulation(enum.Enum):
    """Stiffness formulation of the 8-node brick."""

    FULL = "full"
    INCOMPATIBLE = "incompatible"


def hex8_shape(xi) -> tuple[np.ndarray, np.ndarray]:
    """Trilinear shape functions and their reference derivatives.

    Parameters
    ----------
    xi : array_like, shape (Q, 3)
        Reference points in ``[-1, 1]^3``.

    Returns
    -------
    N : ndarray, shape (Q, 8)
    dN : ndarray, shape (Q, 8, 3)
        ``dN[q, a, i] = dN_a / dxi_i``.
    """
    xi = np.atleast_2d(np.asarray(xi, dtype=float))
    s = HEX8_NODES_REF  # (8, 3)
    f = 1.0 + xi[:, None, :] * s[None, :, :]  # (Q, 8, 3)
    N = 0.125 * f.prod(axis=2)
    dN = np.empty(f.shape)
    dN[..., 0] = 0.125 * s[:, 0] * f[..., 1] * f[..., 2]
    dN[..., 1] = 0.125 * s[:, 1] * f[..., 0] * f[..., 2]
    dN[..., 2] = 0.125 * s[:, 2] * f[..., 0] * f[..., 1]
    return N, dN


def _check_X(X) -> np.ndarray:
    X = np.asarray(X, dtype=float)
    if X.ndim != 3 or X.shape[1:] != (8, 3):
        raise FemError(f"hex8 coordinates must have shape (E, 8, 3), got {X.shape}")
    return X


def _check_D(D, n_el: int) -> np.ndarray:
    D = np.asarray(D, dtype=float)
    if D.shape == (6, 6):
        return D
    if D.shape == (n_el, 6, 6):
        return D
    raise FemError(f"elasticity matrix must be (6, 6) or ({n_el}, 6, 6), got {D.shape}")


def _geometry(X: np.ndarray, dN: np.ndarray):
    """Jacobians at the points: ``J[e,q,i,j] = dx_j/dxi_i``; returns invJ, detJ."""
    J = np.einsum("qai,eaj->eqij", dN, X)
    invJ, det = inv3(J)
    if np.any(det <= 0):
        bad = np.unique(np.nonzero(det <= 0)[0])
        raise FemError(
            f"{bad.size} hex8 element(s) have a non-positive Jacobian (inverted or "
            f"wrongly ordered nodes, see VTK_HEXAHEDRON); first: {bad[:5].tolist()}"
        )
    return invJ, det


def hex8_strain_matrix(X, xi) -> tuple[np.ndarray, np.ndarray]:
    """Compatible strain-displacement matrices at reference points.

    Parameters
    ----------
    X : array_like, shape (E, 8, 3)
        Nodal coordinates (m).
    xi : array_like, shape (Q, 3)
        Reference points.

    Returns
    -------
    B : ndarray, shape (E, Q, 6, 24)
        ``eps = B @ u_e`` (1/m).
    detJ : ndarray, shape (E, Q)
        Jacobian determinants (m^3 per unit reference volume).
    """
    X = _check_X(X)
    _, dN = hex8_shape(xi)
    invJ, det = _geometry(X, dN)
    g = np.einsum("eqji,qai->eqaj", invJ, dN)
    return strain_matrix(g), det


def _stiffness_chunk(X, D, formulation):
    pts, w = hex_gauss(2)
    _, dN = hex8_shape(pts)
    invJ, det = _geometry(X, dN)
    g = np.einsum("eqji,qai->eqaj", invJ, dN)  # (e, q, 8, 3)
    B = strain_matrix(g)  # (e, q, 6, 24)
    Dq = D if D.ndim == 2 else D[:, None]
    wdet = det * w  # (e, q)
    DB = Dq @ B
    Kuu = btdb(B * wdet[:, :, None, None], DB)
    if formulation is Hex8Formulation.FULL:
        return Kuu
    # incompatible modes P_k = 1 - xi_k^2, dP_k/dxi_i = -2 xi_k delta_ik
    dP = np.zeros((pts.shape[0], 3, 3))
    for k in range(3):
        dP[:, k, k] = -2.0 * pts[:, k]
    _, dN0 = hex8_shape(np.zeros((1, 3)))
    invJ0, det0 = _geometry(X, dN0)  # (e, 1, 3, 3), (e, 1)
    g0 = np.einsum("eji,qki->eqkj", invJ0[:, 0], dP)  # (e, q, 3, 3)
    G = strain_matrix(g0)  # (e, q, 6, 9); true strain = (det0/det) G
    w0 = det0 * w  # (e, q): (det0/det) * det * w
    Gw = G * w0[:, :, None, None]
    Kua = btdb(DB, Gw)  # (e, 24, 9)
    Kaa = btdb(Gw * (det0 / det)[:, :, None, None], Dq @ G)
    Kc = Kuu - Kua @ np.linalg.solve(Kaa, np.swapaxes(Kua, 1, 2))
    return 0.5 * (Kc + np.swapaxes(Kc, 1, 2))


def hex8_stiffness(X, D, formulation: Hex8Formulation = Hex8Formulation.INCOMPATIBLE) -> np.ndarray:
    """Element stiffness matrices.

    Parameters
    ----------
    X : array_like, shape (E, 8, 3)
        Nodal coordinates (m), VTK_HEXAHEDRON order.
    D : array_like, shape (6, 6) or (E, 6, 6)
        Elasticity matrix (Pa), Voigt order of :mod:`railvti.fem.materials`.
    formulation : Hex8Formulation
        ``INCOMPATIBLE`` (default, C3D8I-like) or ``FULL`` (2x2x2 Gauss, C3D8).

    Returns
    -------
    K : ndarray, shape (E, 24, 24)
        Symmetric element stiffness (N/m), node-major DOFs.
    """
    X = _check_X(X)
    D = _check_D(D, X.shape[0])
    formulation = Hex8Formulation(formulation)
    n = X.shape[0]
    K = np.empty((n, 24, 24))
    for s in range(0, n, CHUNK):
        sl = slice(s, min(s + CHUNK, n))
        K[sl] = _stiffness_chunk(X[sl], D if D.ndim == 2 else D[sl], formulation)
    return K


def hex8_mass(X, rho, lumped: bool = False) -> np.ndarray:
    """Element mass matrices.

    The consistent mass uses 3x3x3 Gauss points, exact for any trilinear
    geometry; the lumped mass is its row sum (positive for convex elements).

    Parameters
    ----------
    X : array_like, shape (E, 8, 3)
        Nodal coordinates (m).
    rho : float or array_like, shape (E,)
        Density (kg/m^3).
    lumped : bool
        Return the diagonal row-sum lumped matrix instead of the consistent one.

    Returns
    -------
    M : ndarray, shape (E, 24, 24)
        Mass matrices (kg), node-major DOFs; ``sum`` over a translation
        direction equals ``rho * V``.
    """
    X = _check_X(X)
    n = X.shape[0]
    rho = np.broadcast_to(np.asarray(rho, dtype=float), (n,))
    pts, w = hex_gauss(3)
    N, dN = hex8_shape(pts)
    NN = (N[:, :, None] * N[:, None, :]).reshape(-1, 64)  # (Q, 64)
    M = np.zeros((n, 8, 3, 8, 3))
    for s in range(0, n, CHUNK):
        sl = slice(s, min(s + CHUNK, n))
        _, det = _geometry(X[sl], dN)
        m = ((det * w) @ NN).reshape(-1, 8, 8) * rho[sl, None, None]
        for i in range(3):
            if lumped:
                M[sl, np.arange(8), i, np.arange(8), i] = m.sum(axis=2)
            else:
                M[sl, :, i, :, i] = m
    return M.reshape(n, 24, 24)


def hex8_stress(X, D, u_e) -> np.ndarray:
    """Stress at the element centre (compatible strain; incompatible modes vanish there).

    Parameters
    ----------
    X : array_like, shape (E, 8, 3)
        Nodal coordinates (m).
    D : array_like, shape (6, 6) or (E, 6, 6)
        Elasticity matrix (Pa).
    u_e : array_like, shape (E, 24)
        Element displacement vectors (m), node-major.

    Returns
    -------
    sigma : ndarray, shape (E, 6)
        Stress (Pa), Voigt order ``(xx, yy, zz, yz, xz, xy)``.
    """
    X = _check_X(X)
    D = _check_D(D, X.shape[0])
    u_e = np.asarray(u_e, dtype=float)
    if u_e.shape != (X.shape[0], 24):
        raise FemError(f"u_e must have shape ({X.shape[0]}, 24), got {u_e.shape}")
    B, _ = hex8_strain_matrix(X, np.zeros((1, 3)))
    eps = np.einsum("eij,ej->ei", B[:, 0], u_e)
    if D.ndim == 2:
        return eps @ D.T
    return np.einsum("eij,ej->ei", D, eps)


def hex8_volume(X) -> np.ndarray:
    """Element volumes (m^3), shape (E,) (2x2x2 Gauss, exact for trilinear maps)."""
    X = _check_X(X)
    pts, w = hex_gauss(2)
    _, dN = hex8_shape(pts)
    _, det = _geometry(X, dN)
    return det @ w


def hex8_boundary_faces(conn) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Faces of a hex8 mesh that belong to exactly one element.

    Parameters
    ----------
    conn : array_like of int, shape (E, 8)
        Connectivity, VTK_HEXAHEDRON order.

    Returns
    -------
    face_nodes : ndarray, shape (F, 4)
        Global node numbers, counter-clockwise seen from outside the mesh.
    element : ndarray, shape (F,)
        Owning element of each face.
    local_face : ndarray, shape (F,)
        Row of :data:`HEX8_FACES`.
    """
    conn = np.asarray(conn, dtype=np.int64)
    if conn.ndim != 2 or conn.shape[1] != 8:
        raise FemError(f"hex8 connectivity must have shape (E, 8), got {conn.shape}")
    faces = conn[:, HEX8_FACES].reshape(-1, 4)  # (6E, 4)
    key = np.sort(faces, axis=1)
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    once = cnt[inv.ravel()] == 1
    idx = np.nonzero(once)[0]
    return faces[idx], idx // 6, idx % 6
