"""Small-strain kinematics shared by the solid elements (hexahedra, infinite elements).

Batched over leading axes (elements, quadrature points): the 3x3 Jacobian
inverse, the strain-displacement matrix of a set of shape-function gradients
(Voigt order xx, yy, zz, yz, xz, xy; engineering shear strains), and the
quadrature sum ``sum_q B^T D B`` as one matrix product.
"""

from __future__ import annotations

import numpy as np

__all__ = ["inv3", "strain_matrix", "btdb"]


def inv3(J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Batched 3x3 inverse and determinant by cofactors, ``J`` shape (..., 3, 3)."""
    a, b, c = J[..., 0, 0], J[..., 0, 1], J[..., 0, 2]
    d, e, f = J[..., 1, 0], J[..., 1, 1], J[..., 1, 2]
    g, h, i = J[..., 2, 0], J[..., 2, 1], J[..., 2, 2]
    A = e * i - f * h
    B = f * g - d * i
    C = d * h - e * g
    det = a * A + b * B + c * C
    inv = np.empty(J.shape)
    inv[..., 0, 0] = A
    inv[..., 1, 0] = B
    inv[..., 2, 0] = C
    inv[..., 0, 1] = c * h - b * i
    inv[..., 1, 1] = a * i - c * g
    inv[..., 2, 1] = b * g - a * h
    inv[..., 0, 2] = b * f - c * e
    inv[..., 1, 2] = c * d - a * f
    inv[..., 2, 2] = a * e - b * d
    return inv / det[..., None, None], det


def strain_matrix(g: np.ndarray) -> np.ndarray:
    """Strain-displacement matrix from shape-function gradients ``g`` (..., n, 3).

    Returns shape (..., 6, 3 n), node-major columns, Voigt rows (xx,yy,zz,yz,xz,xy).
    """
    n = g.shape[-2]
    B = np.zeros(g.shape[:-2] + (6, 3 * n))
    gx, gy, gz = g[..., 0], g[..., 1], g[..., 2]
    B[..., 0, 0::3] = gx
    B[..., 1, 1::3] = gy
    B[..., 2, 2::3] = gz
    B[..., 3, 1::3] = gz
    B[..., 3, 2::3] = gy
    B[..., 4, 0::3] = gz
    B[..., 4, 2::3] = gx
    B[..., 5, 0::3] = gy
    B[..., 5, 1::3] = gx
    return B


def btdb(A: np.ndarray, C: np.ndarray) -> np.ndarray:
    """``sum_q A[e,q]^T C[e,q]`` for (e, q, 6, n) arrays as one batched matmul."""
    e, q, k, n = A.shape
    return np.swapaxes(A.reshape(e, q * k, n), 1, 2) @ C.reshape(e, q * k, C.shape[-1])
