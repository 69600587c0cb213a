"""The plain time loop of the tests and benchmarks that drive :class:`~railvti.fem.hht.HHT`
directly: ``n_steps`` calls of :meth:`~railvti.fem.hht.HHT.step` (a run of a coupled
model goes through the driver, :func:`railvti.analysis.transient.simulate`)."""

from __future__ import annotations

import numpy as np
from railvti.fem.hht import HHT, HHTState, LoadFunction


def advance(
    integ: HHT, state: HHTState, n_steps: int, load: LoadFunction | np.ndarray | None = None
) -> HHTState:
    """The state ``n_steps`` steps after ``state``, ``load`` giving f at each new time
    (a function of t, a constant array, or None for no load)."""
    for _ in range(n_steps):
        state = integ.step(state, load)
    return state
