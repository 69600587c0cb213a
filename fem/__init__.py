"""fem: a small sparse finite-element core that knows nothing of trains.

Modules: ``dofs`` (named DOF blocks), ``assembly`` (pattern built once,
refilled), ``elements`` (vectorised element routines), ``materials``,
``damping`` (Rayleigh), ``constraints`` (Dirichlet elimination), ``solvers``
(CHOLMOD / SuperLU behind one interface), ``mirror`` (a mirror-symmetric matrix
factorised as its symmetric and antisymmetric halves), ``static``, ``hht``
(HHT-alpha with Newton point couplings), ``coupling``, ``frequency`` (harmonic sweeps) and
``reduction`` (rational-Krylov reduced models for frequency sweeps).
"""

__all__: list[str] = []
