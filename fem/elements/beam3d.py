"""Two-node space-frame Timoshenko beam (12 DOF), exact shear-flexible element.

Local axes (right-handed, ABAQUS-like):

- ``x'`` (tangent ``t``) from node 1 to node 2;
- ``y'`` (first section axis, ABAQUS ``n1``): the given orientation vector
  with its component along ``x'`` removed, normalised;
- ``z'`` (second section axis, ``n2``) ``= x' x y'``.

DOF order per element: ``(ux, uy, uz, rx, ry, rz)`` of node 1, then node 2,
all in the *global* frame for the returned matrices (local ones carry the same
order in the local frame). Rotations are right-handed about the axes.

Section properties (all ``(E,)`` or scalars, SI):

- ``Iz``: second moment about ``z'`` -> bending in the ``x'y'`` plane
  (deflection ``v`` along ``y'``, rotation ``rz = dv/dx``), shear coefficient
  ``kappa_y`` (shear force along ``y'``), ``phi_y = 12 E Iz / (kappa_y G A L^2)``;
- ``Iy``: second moment about ``y'`` -> bending in the ``x'z'`` plane
  (deflection ``w`` along ``z'``, rotation ``ry = -dw/dx``), shear coefficient
  ``kappa_z``, ``phi_z = 12 E Iy / (kappa_z G A L^2)``;
- ``J``: Saint-Venant torsion constant (stiffness ``G J / L``);
- ``Ip``: polar moment of area for torsional inertia, default ``Iy + Iz``.

Each bending plane is the interdependent-interpolation element of
:mod:`railvti.fem.elements.beam2d` (stiffness exact, consistent mass with rotary
inertia ``rho Iz`` resp. ``rho Iy``); axial and torsion use linear
interpolation with consistent mass. Global matrices are ``T^T K' T`` with
``T = diag(R, R, R, R)`` and ``R`` the rows ``(x', y', z')``.
"""

from __future__ import annotations

import numpy as np

from ..errors import FemError
from .beam2d import (
    _as_elements,
    timoshenko2d_mass,
    timoshenko2d_shape,
    timoshenko2d_stiffness,
    timoshenko_phi,
)

__all__ = [
    "beam3d_frame",
    "beam3d_rotate",
    "timoshenko3d",
    "timoshenko3d_local",
    "timoshenko3d_shape",
    "timoshenko3d_shape_global",
]

# local DOF indices of the two bending planes, and the sign mapping the 3D
# rotation onto the 2D convention theta = d(deflection)/dx
_XY = np.array([1, 5, 7, 11])
_XZ = np.array([2, 4, 8, 10])
_XZ_SIGN = np.array([1.0, -1.0, 1.0, -1.0])
_AX = np.array([0, 6])
_TO = np.array([3, 9])


def beam3d_frame(X1, X2, orientation) -> tuple[np.ndarray, np.ndarray]:
    """Rotation matrices and lengths of 3D beam elements.

    Parameters
    ----------
    X1, X2 : array_like, shape (E, 3) or (3,)
        Node coordinates (m).
    orientation : array_like, shape (E, 3) or (3,)
        Approximate direction of the local ``y'`` axis; must not be parallel
        to the element axis.

    Returns
    -------
    R : ndarray, shape (E, 3, 3)
        Rows are the local unit vectors ``x', y', z'`` in global components,
        so ``u_local = R @ u_global``.
    L : ndarray, shape (E,)
        Element lengths (m).
    """
    X1 = np.atleast_2d(np.asarray(X1, dtype=float))
    X2 = np.atleast_2d(np.asarray(X2, dtype=float))
    n = np.atleast_2d(np.asarray(orientation, dtype=float))
    try:
        X1, X2, n = np.broadcast_arrays(X1, X2, n)
    except ValueError as exc:
        raise FemError(f"beam3d: node/orientation arrays do not broadcast: {exc}") from None
    if X1.ndim != 2 or X1.shape[1] != 3:
        raise FemError(f"beam3d: coordinates must be (E, 3), got {X1.shape}")
    d = X2 - X1
    L = np.linalg.norm(d, axis=1)
    if np.any(L <= 0):
        raise FemError("beam3d: zero-length element")
    ex = d / L[:, None]
    ny = n - np.sum(n * ex, axis=1)[:, None] * ex
    nn = np.linalg.norm(ny, axis=1)
    if np.any(nn <= 1e-8 * np.linalg.norm(n, axis=1)):
        raise FemError("beam3d: orientation vector is (nearly) parallel to the element axis")
    ey = ny / nn[:, None]
    ez = np.cross(ex, ey)
    return np.stack([ex, ey, ez], axis=1), L


def beam3d_rotate(Kl: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Transform local 12x12 element matrices to the global frame, ``T^T K' T``.

    Parameters
    ----------
    Kl : ndarray, shape (E, 12, 12)
        Matrices in local DOFs.
    R : ndarray, shape (E, 3, 3)
        Rotation matrices of :func:`beam3d_frame`.

    Returns
    -------
    ndarray, shape (E, 12, 12)
    """
    ne = Kl.shape[0]
    K4 = Kl.reshape(ne, 4, 3, 4, 3)
    Kg = np.einsum("eki,eakbl,elj->eaibj", R, K4, R, optimize=True)
    return Kg.reshape(ne, 12, 12)


def _place(out: np.ndarray, idx: np.ndarray, Ke: np.ndarray, sign=None) -> None:
    if sign is not None:
        Ke = Ke * sign[:, None] * sign[None, :]
    out[:, idx[:, None], idx[None, :]] += Ke


def timoshenko3d_local(L, E, G, A, Iy, Iz, J, kappa_y, kappa_z, rho, Ip=None):
    """Stiffness and consistent mass of 3D Timoshenko beams in local axes.

    Parameters
    ----------
    L : float or ndarray (E,)
        Element lengths (m).
    E, G, A, Iy, Iz, J, kappa_y, kappa_z, rho, Ip
        Section and material properties, see the module docstring (SI).

    Returns
    -------
    K, M : ndarray, shape (E, 12, 12)
        Local stiffness and mass.
    """
    if Ip is None:
        Ip = np.asarray(Iy, dtype=float) + np.asarray(Iz, dtype=float)
    L, E, G, A, Iy, Iz, J, ky, kz, rho, Ip = _as_elements(
        L, E, G, A, Iy, Iz, J, kappa_y, kappa_z, rho, Ip
    )
    ne = L.shape[0]
    K = np.zeros((ne, 12, 12))
    M = np.zeros((ne, 12, 12))
    bar = np.array([[1.0, -1.0], [-1.0, 1.0]])
    lump = np.array([[2.0, 1.0], [1.0, 2.0]]) / 6.0
    _place(K, _AX, (E * A / L)[:, None, None] * bar)
    _place(M, _AX, (rho * A * L)[:, None, None] * lump)
    _place(K, _TO, (G * J / L)[:, None, None] * bar)
    _place(M, _TO, (rho * Ip * L)[:, None, None] * lump)
    phi_y = timoshenko_phi(E, G, A, Iz, ky, L)
    phi_z = timoshenko_phi(E, G, A, Iy, kz, L)
    _place(K, _XY, timoshenko2d_stiffness(E, G, A, Iz, ky, L))
    _place(M, _XY, timoshenko2d_mass(rho, A, Iz, L, phi_y))
    _place(K, _XZ, timoshenko2d_stiffness(E, G, A, Iy, kz, L), _XZ_SIGN)
    _place(M, _XZ, timoshenko2d_mass(rho, A, Iy, L, phi_z), _XZ_SIGN)
    return K, M


def timoshenko3d(
    X1, X2, orientation, E, G, A, Iy, Iz, J, kappa_y, kappa_z, rho, Ip=None
) -> tuple[np.ndarray, np.ndarray]:
    """Global stiffness and consistent mass of 3D Timoshenko beam elements.

    Parameters
    ----------
    X1, X2 : array_like, shape (E, 3)
        Coordinates of node 1 and node 2 (m).
    orientation : array_like, shape (E, 3) or (3,)
        Direction of the local ``y'`` section axis (ABAQUS ``n1``).
    E, G : float or ndarray (E,)
        Young's and shear moduli (Pa).
    A : float or ndarray (E,)
        Area (m^2).
    Iy, Iz : float or ndarray (E,)
        Second moments about local ``y'`` and ``z'`` (m^4).
    J : float or ndarray (E,)
        Torsion constant (m^4).
    kappa_y, kappa_z : float or ndarray (E,)
        Shear coefficients for shear along ``y'`` and ``z'`` (-).
    rho : float or ndarray (E,)
        Density (kg/m^3).
    Ip : float or ndarray (E,), optional
        Polar moment for torsional inertia (m^4), default ``Iy + Iz``.

    Returns
    -------
    K, M : ndarray, shape (E, 12, 12)
        Global-frame stiffness and consistent mass.
    """
    R, L = beam3d_frame(X1, X2, orientation)
    Kl, Ml = timoshenko3d_local(L, E, G, A, Iy, Iz, J, kappa_y, kappa_z, rho, Ip)
    if Kl.shape[0] != R.shape[0]:
        R = np.broadcast_to(R, (Kl.shape[0], 3, 3))
    return beam3d_rotate(Kl, R), beam3d_rotate(Ml, R)


def timoshenko3d_shape(xi, L, phi_y, phi_z) -> np.ndarray:
    """Local displacement interpolation ``u'(xi) = N @ q'`` of the 3D beam.

    Parameters
    ----------
    xi : float or ndarray
        Natural coordinate in [0, 1].
    L, phi_y, phi_z : float or ndarray
        Length (m) and shear parameters of the ``x'y'`` and ``x'z'`` planes,
        broadcast against ``xi``.

    Returns
    -------
    ndarray, shape ``broadcast.shape + (3, 12)``
        Rows give ``(u', v', w')`` of the beam axis from the 12 local DOFs.
    """
    xi, L, phi_y, phi_z = np.broadcast_arrays(
        *(np.asarray(a, dtype=float) for a in (xi, L, phi_y, phi_z))
    )
    N = np.zeros(xi.shape + (3, 12))
    N[..., 0, 0] = 1.0 - xi
    N[..., 0, 6] = xi
    N[..., 1, _XY] = timoshenko2d_shape(xi, L, phi_y)
    N[..., 2, _XZ] = timoshenko2d_shape(xi, L, phi_z) * _XZ_SIGN
    return N


def timoshenko3d_shape_global(xi, R, L, phi_y, phi_z) -> np.ndarray:
    """Global displacement interpolation ``u(xi) = N @ q`` of 3D beam elements.

    Parameters
    ----------
    xi : ndarray, shape (E,)
        Natural coordinate of one point per element.
    R : ndarray, shape (E, 3, 3)
        Rotation matrices of :func:`beam3d_frame`.
    L, phi_y, phi_z : ndarray, shape (E,)
        Lengths and shear parameters.

    Returns
    -------
    ndarray, shape (E, 3, 12)
        Global displacement ``(ux, uy, uz)`` of the axis point from the
        12 global DOFs: ``R^T N' T``.
    """
    Nl = timoshenko3d_shape(xi, L, phi_y, phi_z)
    ne = Nl.shape[0]
    N4 = Nl.reshape(ne, 3, 4, 3)
    return np.einsum("eki,ekal,elj->eiaj", R, N4, R).reshape(ne, 3, 12)
