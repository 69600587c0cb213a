"""Quadrature rules on the reference line, quadrilateral face and hexahedron.

All rules are tensor products of 1D Gauss rules on the reference interval
``[-1, 1]`` (Gauss--Legendre) or on ``[0, inf)`` with weight ``exp(-x)``
(Gauss--Laguerre, used for the decay direction of infinite elements).
Points are returned as arrays with a trailing coordinate axis, ordered with
the *first* coordinate varying fastest.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .errors import FemError

__all__ = ["gauss_legendre", "gauss_laguerre", "quad_gauss", "hex_gauss", "hex_laguerre"]


def _check_order(n: int) -> int:
    n = int(n)
    if n < 1:
        raise FemError(f"quadrature order must be >= 1, got {n}")
    return n


@lru_cache(maxsize=32)
def _gl(n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(n)
    x.setflags(write=False)
    w.setflags(write=False)
    return x, w


def gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``n``-point Gauss--Legendre rule on ``[-1, 1]``.

    Exact for polynomials of degree ``2 n - 1``.

    Returns
    -------
    x, w : ndarray, shape (n,)
        Points and weights (weights sum to 2).
    """
    return _gl(_check_order(n))


def gauss_laguerre(n: int, scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """``n``-point Gauss--Laguerre rule for ``int_0^inf exp(-s/scale) f(s) ds``.

    Exact when ``f`` is a polynomial of degree ``2 n - 1``.

    Parameters
    ----------
    n : int
        Number of points.
    scale : float
        Decay length of the weight function (same unit as ``s``).

    Returns
    -------
    s, w : ndarray, shape (n,)
        Points ``s = scale * x_k`` and weights ``scale * w_k`` (weights sum to ``scale``).
    """
    n = _check_order(n)
    if not scale > 0:
        raise FemError(f"Gauss-Laguerre scale must be > 0, got {scale}")
    x, w = np.polynomial.laguerre.laggauss(n)
    return scale * x, scale * w


def quad_gauss(n: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Tensor ``n x n`` Gauss rule on the reference square ``[-1, 1]^2``.

    Returns
    -------
    xi : ndarray, shape (n*n, 2)
        Points ``(xi, eta)``, ``xi`` fastest.
    w : ndarray, shape (n*n,)
        Weights (sum 4).
    """
    x, w = gauss_legendre(n)
    b, a = np.meshgrid(x, x, indexing="ij")
    wb, wa = np.meshgrid(w, w, indexing="ij")
    return np.stack([a.ravel(), b.ravel()], axis=1), (wa * wb).ravel()


def hex_gauss(n: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Tensor ``n x n x n`` Gauss rule on the reference cube ``[-1, 1]^3``.

    Returns
    -------
    xi : ndarray, shape (n**3, 3)
        Points ``(xi, eta, zeta)``, ``xi`` fastest.
    w : ndarray, shape (n**3,)
        Weights (sum 8).
    """
    x, w = gauss_legendre(n)
    c, b, a = np.meshgrid(x, x, x, indexing="ij")
    wc, wb, wa = np.meshgrid(w, w, w, indexing="ij")
    pts = np.stack([a.ravel(), b.ravel(), c.ravel()], axis=1)
    return pts, (wa * wb * wc).ravel()


def hex_laguerre(n_face: int, n_decay: int, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """Gauss--Legendre (face) times Gauss--Laguerre (decay) rule on ``[-1,1]^2 x [0,inf)``.

    Integrates ``int int int_0^inf exp(-s/scale) f(xi, eta, s) ds deta dxi``.

    Returns
    -------
    pts : ndarray, shape (n_face**2 * n_decay, 3)
        Points ``(xi, eta, s)``.
    w : ndarray, shape (n_face**2 * n_decay,)
        Weights (include the ``exp(-s/scale)`` weight function).
    """
    fp, fw = quad_gauss(n_face)
    s, ws = gauss_laguerre(n_decay, scale)
    pts = np.concatenate([np.repeat(fp, s.size, axis=0), np.tile(s, fp.shape[0])[:, None]], axis=1)
    return pts, np.repeat(fw, s.size) * np.tile(ws, fp.shape[0])
