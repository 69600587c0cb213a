"""Steady-state harmonic response by direct frequency sweep.

For a load ``f e^{i w t}`` the complex amplitude solves
``(K - w^2 M + i w C) u = f``; each frequency is one sparse complex LU
(SuperLU). The dynamic stiffness is complex symmetric, hence structurally
symmetric, so SuperLU runs in its symmetric mode: minimum-degree ordering of
``A^T + A`` (``MMD_AT_PLUS_A``) with diagonal pivots preferred
(``SymmetricMode``, threshold ``diag_pivot_thresh = 0.1``). Measured on the
coarse 3D track mesh cut to 3.6 m (5 700 DOFs, 100 Hz): fill of L + U 3.4e6
against 4.9e6 with the column ordering ``COLAMD`` and 7.0e6 with
``MMD_AT_PLUS_A`` under SuperLU's default partial pivoting (threshold 1, which
discards the symmetric ordering); factorisation 3.6 s against 8.3 s and 7.9 s.
Suited to models up to ~1e4 DOFs; larger ones need reduction.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .errors import FemError
from .solvers import Backend, factorize

__all__ = ["frequency_response"]


def frequency_response(M, C, K, load: np.ndarray, frequencies, dofs) -> np.ndarray:
    """Complex response at ``dofs`` to a harmonic load, for each frequency.

    Parameters
    ----------
    M, C, K : sparse matrices, shape (n, n)
    load : ndarray, shape (n,)
        Load amplitude (N).
    frequencies : array_like, shape (nf,)
        Frequencies (Hz), > 0.
    dofs : array_like of int, shape (m,)
        DOFs whose response is returned.

    Returns
    -------
    ndarray, complex, shape (nf, m)
        Displacement amplitudes (m per unit of ``load``).
    """
    freqs = np.asarray(frequencies, dtype=float)
    if np.any(freqs <= 0):
        raise FemError("frequencies must be positive")
    dofs = np.atleast_1d(np.asarray(dofs, dtype=np.int64))
    M, C, K = (sp.csc_matrix(X) for X in (M, C, K))
    out = np.empty((freqs.size, dofs.size), dtype=complex)
    for i, f in enumerate(freqs):
        w = 2 * np.pi * f
        A = (K - (w * w) * M + (1j * w) * C).tocsc()
        fac = factorize(A, Backend.SUPERLU, symmetric=True)
        out[i] = fac.solve(load.astype(complex))[dofs]
    return out
