"""Decaying infinite elements with Lysmer--Kuhlemeyer dashpots on boundary faces.

Formulation
-----------
An infinite element is attached to a 4-node boundary face of the hex8 mesh
(nodes ``X_i``, any consistent order, e.g. a row of
:data:`railvti.fem.elements.hex8.HEX8_FACES`) and extends to infinity along a constant
unit *outward* direction ``n`` (normally the face normal; a corner element may
use a diagonal direction). Its geometry is the semi-infinite prism

    x(xi, eta, s) = sum_i N_i(xi, eta) X_i + s n,      s in [0, inf)  (m),

and its displacement field is the bilinear face interpolation times an
exponential decay (the "decay function" infinite element of Bettess 1977, the
shape functions used by ABAQUS CIN3D8 "multiplied by a decay term")

    u(xi, eta, s) = sum_i N_i(xi, eta) exp(-s / L) u_i.

Only the 4 face nodes carry DOFs (12 per element, node-major
``ux0, uy0, uz0, ..., uz3``); the far side is at rest. The Jacobian does not
depend on ``s`` and every integrand carries ``exp(-2 s / L)``, so the outward
integral is done analytically (``int_0^inf exp(-2s/L) ds = L/2``); the face
integral uses 3x3 Gauss points. With the same 3D elasticity ``D`` as the
bricks,

    K = L/2 int_face Bt^T D Bt |det J| dxi deta,
        Bt from grad(N_i e^{-s/L}) e^{s/L} = J^{-1} (N_i,xi, N_i,eta, -N_i/L),
    M = rho L/2 int_face N^T N |det J| dxi deta,
    C = int_face N^T [rho c_s I + rho (c_p - c_s) n_f n_f^T] N dA,

where ``n_f`` is the unit normal of the face at the quadrature point: ``C`` is
the consistent Lysmer--Kuhlemeyer (1969) viscous boundary (normal traction
``rho c_p v_n``, tangential ``rho c_s v_t``), as ABAQUS adds to its infinite
elements in dynamic steps.

How to use the three matrices
-----------------------------
*Statics*: add ``K``. It gives the truncated mesh the stiffness of an
exponentially decaying far field instead of a fixed boundary. Choose ``L``
comparable to the distance from the loaded region to the boundary (for a
point load on a half-space the exact field decays like ``r0 / r``, whose
initial decay length at radius ``r0`` is ``r0``): ``L = 1 x`` to ``2 x`` the
source-to-boundary distance is recommended.

*Dynamics*: add ``C`` and ``K`` (the static far-field support, so that the
model does not drift under the train's weight); with ``L`` as above ``K``
is small against ``i omega C`` above ``f ~ c_s / (2 pi L)`` and the
boundary is quiet. ``M`` is the kinetic energy of the decaying field; adding
it together with ``K`` makes the boundary impedance
``i omega C + K - omega^2 M``, which is exact (for normal incidence) only at
``omega = c / L`` and reflects increasingly at high frequency. ABAQUS keeps only
the dashpots in dynamic steps (the static boundary force is held). We
therefore recommend ``K + C`` for transient track analyses and return ``M``
for completeness and for frequency-domain studies that want it.

Limitations: a plane face with a constant outward direction per element;
the exponential decay does not reproduce the ``1/r`` static far field of the
mapped elements of Zienkiewicz, Emson & Bettess (1983) used by ABAQUS CIN3D8
for statics; edges and corners of a box are not covered by corner elements.

References
----------
- P. Bettess (1977), Infinite elements, IJNME 11, 53-64.
- O.C. Zienkiewicz, C. Emson, P. Bettess (1983), A novel boundary infinite
  element, IJNME 19, 393-404.
- J. Lysmer, R.L. Kuhlemeyer (1969), Finite dynamic model for infinite media,
  J. Eng. Mech. Div. ASCE 95, 859-877.
- ABAQUS Theory Manual, Section 3.3 "Infinite elements" (3.3.1 Solid infinite
  elements).
"""

from __future__ import annotations

import numpy as np

from ..errors import FemError
from ..materials import ElasticMaterial
from ..quadrature import quad_gauss
from .kinematics import btdb, inv3, strain_matrix

__all__ = [
    "quad4_shape",
    "infinite_face_matrices",
    "infinite_stiffness",
    "infinite_mass",
    "lysmer_damping",
]

#: Elements per vectorised chunk.
CHUNK = 512

#: Face reference nodes (counter-clockwise), shape (4, 2).
_QUAD_REF = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float)


def quad4_shape(xi) -> tuple[np.ndarray, np.ndarray]:
    """Bilinear face shape functions ``N (Q, 4)`` and derivatives ``dN (Q, 4, 2)``."""
    xi = np.atleast_2d(np.asarray(xi, dtype=float))
    f = 1.0 + xi[:, None, :] * _QUAD_REF[None]
    N = 0.25 * f[..., 0] * f[..., 1]
    dN = np.stack([0.25 * _QUAD_REF[:, 0] * f[..., 1], 0.25 * _QUAD_REF[:, 1] * f[..., 0]], -1)
    return N, dN


def _check_face(Xface, outward):
    X = np.asarray(Xface, dtype=float)
    if X.ndim != 3 or X.shape[1:] != (4, 3):
        raise FemError(f"face coordinates must have shape (E, 4, 3), got {X.shape}")
    n = np.broadcast_to(np.asarray(outward, dtype=float), (X.shape[0], 3))
    norm = np.linalg.norm(n, axis=1)
    if np.any(norm == 0):
        raise FemError("outward directions must be non-zero")
    return X, n / norm[:, None]


def _decay(decay_length, n_el):
    L = np.broadcast_to(np.asarray(decay_length, dtype=float), (n_el,))
    if np.any(~(L > 0)) or np.any(~np.isfinite(L)):
        raise FemError(f"decay length must be finite and > 0, got {decay_length}")
    return L


def _face_geometry(X, n, order=3):
    """Points, weights, N, face tangents/area factor and the prism Jacobian."""
    pts, w = quad_gauss(order)
    N, dN = quad4_shape(pts)
    t = np.einsum("qai,eaj->eqij", dN, X)  # (e, q, 2, 3): dx/dxi, dx/deta
    cross = np.cross(t[:, :, 0], t[:, :, 1])  # (e, q, 3)
    dA = np.linalg.norm(cross, axis=-1)
    if np.any(dA <= 0):
        raise FemError("degenerate infinite-element face (zero area)")
    J = np.concatenate([t, np.broadcast_to(n[:, None, None, :], t.shape[:2] + (1, 3))], axis=2)
    return pts, w, N, dN, cross / dA[..., None], dA, J


def infinite_stiffness(Xface, outward, D, decay_length) -> np.ndarray:
    """Stiffness of decaying infinite elements, shape (E, 12, 12) (N/m).

    Parameters
    ----------
    Xface : array_like, shape (E, 4, 3)
        Face node coordinates (m), counter-clockwise or clockwise.
    outward : array_like, shape (E, 3) or (3,)
        Direction of extension to infinity (normalised internally); must not
        lie in the face plane.
    D : array_like, shape (6, 6)
        Elasticity matrix (Pa), :func:`railvti.fem.materials.isotropic_D`.
    decay_length : float or array_like, shape (E,)
        ``L`` of ``exp(-s / L)`` (m).
    """
    X, n = _check_face(Xface, outward)
    L = _decay(decay_length, X.shape[0])
    D = np.asarray(D, dtype=float)
    if D.shape != (6, 6):
        raise FemError(f"D must be (6, 6), got {D.shape}")
    e = X.shape[0]
    K = np.empty((e, 12, 12))
    for s in range(0, e, CHUNK):
        sl = slice(s, min(s + CHUNK, e))
        K[sl] = _stiffness_chunk(X[sl], n[sl], D, L[sl])
    return K


def _stiffness_chunk(X, n, D, L):
    pts, w, N, dN, _, _, J = _face_geometry(X, n)
    invJ, det = inv3(J)
    det = np.abs(det)
    if np.any(det <= 1e-12 * np.linalg.norm(J, axis=(-2, -1)) ** 3):
        raise FemError("outward direction lies (nearly) in the infinite-element face plane")
    gref = np.concatenate(
        [np.broadcast_to(dN, (X.shape[0],) + dN.shape), -(N[None] / L[:, None, None])[..., None]],
        axis=-1,
    )  # (e, q, 4, 3): reference gradient of N_i e^{-s/L} at s = 0
    g = gref @ np.swapaxes(invJ, -1, -2)  # (e, q, 4, 3) physical gradients
    B = strain_matrix(g)  # (e, q, 6, 12)
    wd = det * w * (0.5 * L[:, None])
    K = btdb(B * wd[:, :, None, None], D @ B)
    return 0.5 * (K + np.swapaxes(K, 1, 2))


def _expand3(m, blocks):
    """(e, 4, 4) scalar face matrix times (e, [q,] 3, 3) blocks -> (e, 12, 12)."""
    return np.einsum("eab,eij->eaibj", m, blocks).reshape(m.shape[0], 12, 12)


def infinite_mass(Xface, outward, rho, decay_length) -> np.ndarray:
    """Consistent mass of decaying infinite elements, shape (E, 12, 12) (kg)."""
    X, n = _check_face(Xface, outward)
    L = _decay(decay_length, X.shape[0])
    rho = np.broadcast_to(np.asarray(rho, dtype=float), (X.shape[0],))
    pts, w, N, _, _, _, J = _face_geometry(X, n)
    det = np.abs(np.linalg.det(J))
    m = np.einsum("qa,qb,eq->eab", N, N, det * w) * (0.5 * L * rho)[:, None, None]
    return _expand3(m, np.broadcast_to(np.eye(3), (X.shape[0], 3, 3)))


def lysmer_damping(Xface, rho, c_p, c_s) -> np.ndarray:
    """Consistent Lysmer--Kuhlemeyer dashpot matrix of boundary faces, (E, 12, 12) (N s/m).

    ``C = int N^T (rho c_s I + rho (c_p - c_s) n n^T) N dA`` with the unit face
    normal ``n`` at each of 3x3 Gauss points (global axes).
    """
    X, _ = _check_face(Xface, np.ones(3))
    e = X.shape[0]
    rho, c_p, c_s = (np.broadcast_to(np.asarray(v, dtype=float), (e,)) for v in (rho, c_p, c_s))
    pts, w, N, _, nf, dA, _ = _face_geometry(X, np.ones((e, 3)))
    Z = (rho * c_s)[:, None, None, None] * np.eye(3) + (rho * (c_p - c_s))[
        :, None, None, None
    ] * np.einsum("eqi,eqj->eqij", nf, nf)  # (e, q, 3, 3)
    NN = (N[:, :, None] * N[:, None, :]).reshape(-1, 16)  # (q, 16)
    Zw = (Z * (dA * w)[:, :, None, None]).reshape(e, -1, 9)  # (e, q, 9)
    C = np.swapaxes(NN.T @ Zw, 1, 2)  # (e, 9, 16)
    C = C.reshape(e, 3, 3, 4, 4).transpose(0, 3, 1, 4, 2).reshape(e, 12, 12)
    return 0.5 * (C + np.swapaxes(C, 1, 2))


def infinite_face_matrices(
    Xface, outward, material: ElasticMaterial, decay_length
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stiffness, mass and dashpot matrices of infinite elements on boundary faces.

    Parameters
    ----------
    Xface : array_like, shape (E, 4, 3)
        Face node coordinates (m).
    outward : array_like, shape (E, 3) or (3,)
        Direction of extension to infinity.
    material : ElasticMaterial
        The far-field medium (the material of the adjacent bricks).
    decay_length : float or array_like, shape (E,)
        ``L`` (m); see the module docstring for its choice.

    Returns
    -------
    K, M, C : ndarray, shape (E, 12, 12)
        Stiffness (N/m), mass (kg) and Lysmer--Kuhlemeyer damping (N s/m);
        DOFs node-major over the 4 face nodes. See the module docstring for
        which to use in static and dynamic analyses.
    """
    if not isinstance(material, ElasticMaterial):
        raise FemError(f"material must be an ElasticMaterial, got {type(material).__name__}")
    c_p, c_s = material.wave_speeds
    K = infinite_stiffness(Xface, outward, material.D, decay_length)
    M = infinite_mass(Xface, outward, material.density, decay_length)
    C = lysmer_damping(Xface, material.density, c_p, c_s)
    return K, M, C
