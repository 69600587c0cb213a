"""Wheel-rail coupling: Hertz springs at contact points moving along the rail.

Each wheel ``j`` sits at ``x_j(t) = x_j(0) + V t`` on the rail. The rail's
vertical displacement under it is interpolated with the rail element's own
shape functions, ``w_r = N(x_j) . u_e``, and the Hertz compression is

    delta_j = w_r(x_j) + z(x_j) - y_wj,

with ``z`` the rail irregularity (height of the running surface, upward
positive) and ``y_wj`` the wheel's vertical displacement at the contact point
(upward positive), both measured from the unloaded state where wheel and rail
just touch. The vehicle gives ``y_wj`` as a linear combination of its DOFs,
``y_wj = c_j . u[d_j]`` (a 1/8 car: its wheel DOF with coefficient 1; a
wheelset with roll: ``y_w -/+ l theta_x``), so the coupling works for any
vehicle on any rail. The
contact force ``F_j = F(delta_j) >= 0`` pushes the wheel up and the rail down.

Local rail flexibility: the nodal interpolation misses the deflection of the
element itself under the point force, ``f(x_j) F_j`` (the element clamped at
its nodes; O(L) for a shear-flexible rail). Left out, the wheel sees a rail
stiffness that oscillates at the element-passing frequency ``V / L_e``. It is
put back in series with the contact spring: with ``g_j`` the interpolated
compression, the Hertz approach ``delta`` solves ``delta + f F(delta) = g``.

:class:`WheelRailCoupling` implements :class:`railvti.fem.coupling.PointCoupling`, so
the HHT integrator solves the contact forces by Newton inside each step.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol, TypeVar

import numpy as np
from railvti.fem.coupling import CouplingGeometry
from railvti.fem.errors import FemError

from .hertz import ContactLaw

__all__ = ["WheelRailCoupling", "RunningRail", "series_force"]

_T = TypeVar("_T")


class RunningRail(Protocol):
    """A rail a wheel runs on (e.g. :class:`railvti.track.rail.TimoshenkoRail`)."""

    #: node positions along the track (m), increasing
    x: np.ndarray

    def under(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """At wheel positions ``x`` (m, shape (m,)): the DOFs (m, k) and coefficients (m, k)
        of the rail's vertical displacement, and the local flexibility (m/N, shape (m,))
        the interpolation misses."""
        ...


@dataclass
class WheelRailCoupling:
    """Moving Hertz contacts between wheels and rails.

    Parameters
    ----------
    rails : sequence of RunningRail
        The rail under each wheel (the same object for wheels on one rail: they
        are evaluated in one call).
    wheel_dofs : ndarray of int, shape (nw, k) or (nw,)
        DOFs of each wheel's vertical displacement at its contact point.
    wheel_coeffs : ndarray, shape (nw, k), optional
        Their coefficients, ``y_w = wheel_coeffs . u[wheel_dofs]`` (default 1:
        ``wheel_dofs`` are the wheels' vertical DOFs).
    x0 : ndarray, shape (nw,)
        Wheel positions along the track at ``t = 0`` (m).
    speed : float
        Vehicle speed V (m/s).
    irregularity : sequence of callables ``x -> z`` (m -> m), one per wheel
        Running-surface height under each wheel.
    law : ContactLaw
        Normal contact law F(delta).
    local_flexibility : bool
        Put the rail's local flexibility in series with the contact law
        (default); False neglects it.
    look_ahead : float
        Distance (m) ahead of the wheels whose rail DOFs :meth:`upcoming_dofs`
        names (:class:`railvti.fem.coupling.Extent`): the integrator computes
        their columns of ``A^{-1}`` in one batch. Four sleeper bays (2.4 m) by
        default: on the 3D ``default`` track that is a batch of about 64 columns, and
        a column costs 31 ms in a batch of 64 against 43 ms in one of 18 (one bay) and
        136 ms alone (the full factor, OpenBLAS on one thread). :meth:`extent_dofs`
        reaches as far beyond the leading wheel.
    """

    rails: tuple
    wheel_dofs: np.ndarray
    x0: np.ndarray
    speed: float
    irregularity: tuple
    law: ContactLaw
    wheel_coeffs: np.ndarray | None = None
    local_flexibility: bool = True
    look_ahead: float = 2.4

    def __post_init__(self) -> None:
        d = np.asarray(self.wheel_dofs, dtype=np.int64)
        self.wheel_dofs = d[:, None] if d.ndim == 1 else d
        c = np.ones(self.wheel_dofs.shape) if self.wheel_coeffs is None else self.wheel_coeffs
        self.wheel_coeffs = np.asarray(c, dtype=float)
        self.x0 = np.asarray(self.x0, dtype=float)
        nw = self.wheel_dofs.shape[0]
        if self.wheel_coeffs.shape != self.wheel_dofs.shape:
            raise FemError(
                f"wheel-rail coupling: wheel_coeffs shape {self.wheel_coeffs.shape} "
                f"!= wheel_dofs shape {self.wheel_dofs.shape}"
            )
        if not (self.x0.shape == (nw,) and len(self.rails) == nw and len(self.irregularity) == nw):
            raise FemError(
                f"wheel-rail coupling: {nw} wheel DOFs but {self.x0.size} positions, "
                f"{len(self.rails)} rails and {len(self.irregularity)} irregularities"
            )
        self._f = np.zeros(nw)
        # the approach delta of the last force evaluation: the series solve starts there
        self._delta: np.ndarray | None = None
        # wheels sharing one rail (or profile) are evaluated in one vectorised call
        self._rail_groups = self._groups(self.rails)
        self._irr_groups = self._groups(self.irregularity)

    @property
    def n_wheels(self) -> int:
        return self.wheel_dofs.shape[0]

    def positions(self, t: float) -> np.ndarray:
        """Wheel positions x_j(t) (m), shape (nw,)."""
        return self.x0 + self.speed * t

    def geometry(self, t: float) -> CouplingGeometry:
        x = self.positions(t)
        nw = self.n_wheels
        k = 4 + self.wheel_dofs.shape[1]
        dofs = np.empty((nw, k), dtype=np.int64)
        coeffs = np.empty((nw, k))
        offset = np.empty(nw)
        dofs[:, 4:] = self.wheel_dofs
        assert self.wheel_coeffs is not None  # __post_init__ sets it
        coeffs[:, 4:] = -self.wheel_coeffs
        for idx, rail in self._rail_groups:
            d, N, f = rail.under(x[idx])
            dofs[idx, :4] = d
            coeffs[idx, :4] = N
            self._f[idx] = f
        if not self.local_flexibility:
            self._f[:] = 0.0
        for idx, irr in self._irr_groups:
            offset[idx] = irr(x[idx])
        return CouplingGeometry(dofs, coeffs, offset)

    def upcoming_dofs(self, t: float) -> np.ndarray:
        """Rail DOFs under the wheels from ``x(t)`` to ``look_ahead`` further on, and the
        wheels' DOFs (:class:`railvti.fem.coupling.Extent`)."""
        x = self.positions(t)
        return self._rail_dofs(
            [(rail, x[idx], x[idx] + self.look_ahead) for idx, rail in self._rail_groups]
        )

    def extent_dofs(self, t: float) -> np.ndarray:
        """Rail DOFs from the rearmost wheel on each rail at ``x(t)`` to ``look_ahead``
        beyond its leading one, and the wheels' DOFs: every DOF the wheels reach before
        the leading one enters rail no wheel has been on
        (:class:`railvti.fem.coupling.Extent`)."""
        x = self.positions(t)
        return self._rail_dofs(
            [
                (rail, x[idx].min(keepdims=True), x[idx].max(keepdims=True) + self.look_ahead)
                for idx, rail in self._rail_groups
            ]
        )

    def _rail_dofs(self, stretches) -> np.ndarray:
        """The wheels' DOFs and the rail DOFs of ``[(rail, start, end), ...]``, ``start``
        and ``end`` arrays of positions (m), sorted and unique."""
        out = [self.wheel_dofs.ravel()]
        for rail, start, end in stretches:
            # points half an element apart: every element on the way is named
            h = 0.5 * np.min(np.diff(rail.x))
            n_pts = int(np.ceil(np.max(end - start) / h)) + 1
            frac = np.linspace(0.0, 1.0, max(n_pts, 2))
            xs = (start[:, None] + (end - start)[:, None] * frac[None, :]).ravel()
            lo, hi = rail.x[0], rail.x[-1]  # a wheel near the end looks no further
            out.append(rail.under(np.clip(xs, lo, hi))[0].ravel())
        return np.unique(np.concatenate(out))

    @staticmethod
    def _groups(funcs: Sequence[_T]) -> list[tuple[np.ndarray, _T]]:
        groups: dict[int, list[int]] = {}
        for j, fn in enumerate(funcs):
            groups.setdefault(id(fn), []).append(j)
        return [(np.array(js), funcs[js[0]]) for js in groups.values()]

    def force(self, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Contact force and dF/dg at the compressions ``g`` of the last :meth:`geometry`."""
        d0 = self._delta if self._delta is not None and self._delta.shape == g.shape else None
        F, dF, self._delta = series_force(self.law, self._f, g, start=d0, approach=True)
        return F, dF

    def reference_stiffness(self) -> np.ndarray:
        return np.full(self.n_wheels, float(self.law.reference_stiffness))

    def state_dict(self) -> dict[str, np.ndarray]:
        """The approach of the last force evaluation (where the next series solve
        starts), which a checkpoint keeps (:mod:`railvti.checkpoint`); empty before the
        first."""
        return {"delta": np.zeros(0) if self._delta is None else self._delta.copy()}

    def load_state_dict(self, state: Mapping[str, np.ndarray]) -> None:
        d = np.asarray(state["delta"], dtype=float)
        if d.size and d.shape != (self.n_wheels,):
            raise FemError(
                f"wheel-rail coupling state: expected {self.n_wheels} approaches, "
                f"got shape {d.shape}"
            )
        self._delta = d.copy() if d.size else None


def series_force(
    law: ContactLaw,
    f: np.ndarray,
    g: np.ndarray,
    *,
    tol: float = 1e-15,
    max_iter: int = 50,
    start: np.ndarray | None = None,
    approach: bool = False,
):
    """Force of a contact law in series with a linear compliance ``f`` (m/N).

    Solves ``delta + f F(delta) = g`` for the approach ``delta`` by Newton and
    returns ``F(delta)`` and ``dF/dg = F' / (1 + f F')``. The residual is
    increasing and, for Hertz, convex, so Newton converges from any start: from
    ``delta = g`` (the default) the iterates decrease monotonically to the root;
    from a start below the root the first iterate lands above it. A start near
    the root (the previous step's approach) saves most iterations.

    Parameters
    ----------
    law : ContactLaw
    f : ndarray, shape (nc,)
        Compliance in series (m/N), >= 0.
    g : ndarray, shape (nc,)
        Total compression (m).
    start : ndarray, shape (nc,), optional
        First guess of ``delta`` (m).
    approach : bool
        Also return ``delta``.

    Returns
    -------
    F, dF : ndarray, shape (nc,)
        Force (N) and ``dF/dg`` (N/m).
    delta : ndarray, shape (nc,)
        The approach (m), only with ``approach=True``.
    """
    g = np.asarray(g, dtype=float)
    if not np.any(f):
        F, dF = law.force(g)
        return (F, dF, g) if approach else (F, dF)
    d = g.copy() if start is None else np.array(start, dtype=float)
    for _ in range(max_iter):
        F, dF = law.force(d)
        r = d + f * F - g
        if np.max(np.abs(r)) <= tol:
            break
        d = d - r / (1.0 + f * dF)
    else:
        raise FemError(f"series contact compliance: no convergence, residual {np.abs(r).max():.2e}")
    dF = dF / (1.0 + f * dF)
    return (F, dF, d) if approach else (F, dF)
