"""The 1/8-car vehicle of the paper's 2D model (Eq. 1, Fig. 1).

Each unit has three vertical DOFs, upward positive: the 1/8 car body
``y_c`` (mass m_c = M_c/8), the 1/4 bogie ``y_b`` (m_b = M_b/4) and the
1/2 wheelset ``y_w`` (m_w = M_w/2). The secondary suspension ``k2v/2, c2v/2``
joins car and bogie; the primary ``k1v, c1v`` joins bogie and wheel. The wheel
rests on the rail through the contact law (``contact/``). The paper's 2D run
uses four such uncoupled units at the wheel positions of the full vehicle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from railvti.fem.assembly import ElementGroup, GroupMatrices
from railvti.fem.dofs import DofMap

from .params import VehicleParams
from .parts import VehicleParts

__all__ = ["EighthCar", "EighthCarVehicle", "COMPONENTS"]

#: DOF names of one unit, in block order
COMPONENTS = ("car", "bogie", "wheel")


@dataclass(frozen=True)
class EighthCar:
    """Matrices of one 1/8-car unit.

    Parameters
    ----------
    params : VehicleParams
        Vehicle data (Table 3).
    """

    params: VehicleParams

    @property
    def masses(self) -> np.ndarray:
        """(m_c, m_b, m_w) in kg, shape (3,)."""
        p = self.params
        return np.array([p.car_mass / 8, p.bogie_mass / 4, p.wheelset_mass / 2])

    def _chain(self, a: float, b: float) -> np.ndarray:
        # car-bogie element a, bogie-wheel element b
        return np.array([[a, -a, 0.0], [-a, a + b, -b], [0.0, -b, b]])

    def stiffness(self) -> np.ndarray:
        """K, shape (3, 3), N/m."""
        return self._chain(self.params.k2v / 2, self.params.k1v)

    def damping(self) -> np.ndarray:
        """C, shape (3, 3), N s/m."""
        return self._chain(self.params.c2v / 2, self.params.c1v)

    def mass(self) -> np.ndarray:
        """M, shape (3, 3), kg."""
        return np.diag(self.masses)

    def gravity_load(self) -> np.ndarray:
        """Weight vector, shape (3,), N (negative: downward)."""
        return -self.params.gravity * self.masses

    @property
    def static_wheel_load(self) -> float:
        """(m_c + m_b + m_w) g = (M_c + 2 M_b + 4 M_w) g / 8 (N)."""
        return float(self.params.gravity * self.masses.sum())

    def fixed_wheel_frequencies(self) -> np.ndarray:
        """Natural frequencies (Hz) with the wheelset fixed (Table 1), ascending, shape (2,)."""
        K, M = self.stiffness()[:2, :2], self.mass()[:2, :2]
        w2 = sla.eigh(K, M, eigvals_only=True)
        return np.sqrt(w2) / (2 * np.pi)


@dataclass(frozen=True)
class EighthCarVehicle:
    """The paper's 2D vehicle: one uncoupled 1/8 car under each wheel (Fig. 3).

    A unit stands at each of the four wheelset positions of the full vehicle
    (:meth:`VehicleParams.wheel_positions`), on each rail it is given: four
    units on a 2D track, eight (four per rail) on a 3D one.

    Parameters
    ----------
    params : VehicleParams
    """

    params: VehicleParams

    def add_to(self, dofmap: DofMap, rails: tuple[str, ...]) -> VehicleParts:
        """Add block ``vehicle`` (components ``car``, ``bogie``, ``wheel`` per unit).

        Units are numbered wheelset-major, front first, then by rail.
        """
        car = EighthCar(self.params)
        x = np.asarray(self.params.wheel_positions(), dtype=float)
        nr = len(rails)
        nw = x.size * nr
        veh = dofmap.add("vehicle", nw, COMPONENTS)
        unit_dofs = veh.dofs(np.arange(nw))  # (nw, 3)
        part = GroupMatrices(
            ElementGroup(unit_dofs, "vehicle"),
            K=np.broadcast_to(car.stiffness(), (nw, 3, 3)),
            C=np.broadcast_to(car.damping(), (nw, 3, 3)),
            M=np.broadcast_to(car.mass(), (nw, 3, 3)),
        )
        names = tuple(
            f"{j + 1}" if nr == 1 else f"{j + 1}_{r}" for j in range(x.size) for r in rails
        )
        return VehicleParts(
            parts=[part],
            gravity_dofs=unit_dofs.ravel(),
            gravity_values=np.tile(car.gravity_load(), nw),
            wheel_dofs=veh.dof(np.arange(nw), "wheel")[:, None],
            wheel_coeffs=np.ones((nw, 1)),
            wheel_x=np.repeat(x, nr),
            wheel_rail=np.tile(np.arange(nr), x.size),
            wheel_names=names,
            static_wheel_loads=np.full(nw, car.static_wheel_load),
            bodies={"bogie": int(veh.dof(0, "bogie"))},
        )
