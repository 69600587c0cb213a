"""The paper's 3D vehicle: a linearised rigid multibody model with 27 DOFs (Fig. 2, Table 3).

Bodies and DOFs, in the paper's axes (X along the track, Y vertical up, Z
lateral; Fig. 2d), displacements of the centres of gravity and small rotations:

* car body: ``y, z, rx, ry, rz`` (bounce, sway, roll about X, yaw about Y,
  pitch about Z), mass M_c, inertias (J_cx, J_cy, J_cz);
* two bogies, front first: the same five each, M_b, (J_bx, J_by, J_bz);
* four wheelsets, front first: ``y, z, rx``, M_w, J_wx (pitch and yaw of the
  wheelsets are not modelled, assumption 4 of the paper).

The secondary suspension is one spring-dashpot per bogie side, at the bogie
centre and ``+-secondary_half_spacing`` laterally, at ``secondary_height``,
with stiffness (k2l, k2v, k2h) along (X, Y, Z) and damping (c2l, c2v, c2h).
The primary is one per axle box, at the wheelset centre longitudinally,
``+-primary_half_spacing`` laterally, at the axle height, with (k1l, k1v, k1h)
and (c1l, c1v, c1h). A point ``r`` (from the body's centre of gravity) moves
by ``u = (0, y, z) + theta x r`` with ``theta = (rx, ry, rz)``; a spring
between bodies A and B at one point stores ``1/2 d^T k d``, ``d = u_B - u_A``.

With these per-spring values the 1/8 car of Eq. 1 is exactly the vertical
part of this model per wheel (k2v/2 per 1/8 car = one secondary spring over two
wheels; k1v per 1/2 wheelset = one axle box), so the vertical car-body and
bogie modes are those of Table 1.

Wheel-rail contact is vertical only (Eq. 15): the wheel on the left rail
(``z = -l``) moves down by ``y_w + l rx_w``, on the right one by
``y_w - l rx_w``; the wheelset's lateral motion, which the paper's vertical
contact does not restrain, is held by a spring to the track
(``wheelset_lateral_stiffness``, :class:`~railvti.vehicle.params.Vehicle3DGeometry`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from railvti.fem.assembly import ElementGroup, GroupMatrices, assemble_system
from railvti.fem.dofs import DofMap

from .params import Vehicle3DGeometry, VehicleParams
from .parts import BodyBoxes, VehicleParts

__all__ = ["RigidVehicle", "BODY_COMPONENTS", "WHEELSET_COMPONENTS", "Mode"]

#: DOFs of the car body and of a bogie
BODY_COMPONENTS = ("y", "z", "rx", "ry", "rz")
#: DOFs of a wheelset
WHEELSET_COMPONENTS = ("y", "z", "rx")


def _point_map(r: np.ndarray, ncomp: int) -> np.ndarray:
    """``u = P q`` of points ``r`` (shape (m, 3), from the centre of gravity): P (m, 3, ncomp).

    ``q = (y, z, rx, ry, rz)`` (or its first three for a wheelset); ``u = (ux, uy, uz)``
    with ``theta x r = (ry r_z - rz r_y, rz r_x - rx r_z, rx r_y - ry r_x)``.
    """
    m = r.shape[0]
    P = np.zeros((m, 3, 5))
    P[:, 0, 3], P[:, 0, 4] = r[:, 2], -r[:, 1]
    P[:, 1, 0], P[:, 1, 2], P[:, 1, 4] = 1.0, -r[:, 2], r[:, 0]
    P[:, 2, 1], P[:, 2, 2], P[:, 2, 3] = 1.0, r[:, 1], -r[:, 0]
    return P[:, :, :ncomp]


def _springs(PA: np.ndarray, PB: np.ndarray, k: np.ndarray) -> np.ndarray:
    """Element matrices ``B^T diag(k) B`` with ``B = [-PA, PB]``, shape (m, nA + nB, nA + nB)."""
    B = np.concatenate([-PA, PB], axis=2)
    return np.einsum("mdi,d,mdj->mij", B, k, B)


@dataclass(frozen=True)
class Mode:
    """One natural mode of the vehicle."""

    frequency_hz: float
    dominant: str
    description: str


@dataclass(frozen=True)
class RigidVehicle:
    """The 27-DOF vehicle.

    Parameters
    ----------
    params : VehicleParams
        Table 3 (masses, inertias, suspension coefficients, bogie and wheelset spacing).
    geometry : Vehicle3DGeometry
        What Table 3 does not give (spacings, heights, lateral restraint).
    """

    params: VehicleParams
    geometry: Vehicle3DGeometry = Vehicle3DGeometry()

    # ------------------------------------------------------------------ layout
    @property
    def wheelset_x(self) -> np.ndarray:
        """Wheelset positions from the car centre (m), front first, shape (4,)."""
        return np.asarray(self.params.wheel_positions(), dtype=float)

    @property
    def bogie_x(self) -> np.ndarray:
        """Bogie centres from the car centre (m), front first, shape (2,)."""
        return np.array([0.5, -0.5]) * self.params.bogie_distance

    def add_to(self, dofmap: DofMap, rails: tuple[str, ...]) -> VehicleParts:
        """Add blocks ``car`` (1 x 5), ``bogie`` (2 x 5) and ``wheelset`` (4 x 3).

        ``rails`` must name two rails, left (``z < 0``) first; wheels are numbered
        wheelset-major, front first, left then right (``1_left``, ``1_right``, ...).
        """
        if len(rails) != 2:
            raise ValueError(f"the 27-DOF vehicle runs on two rails, got {rails!r}")
        car = dofmap.add("car", 1, BODY_COMPONENTS)
        bog = dofmap.add("bogie", 2, BODY_COMPONENTS)
        ws = dofmap.add("wheelset", 4, WHEELSET_COMPONENTS)
        parts = self.parts(car.dofs(0), bog.dofs(np.arange(2)), ws.dofs(np.arange(4)))
        p, g = self.params, self.geometry
        masses = self._masses()
        ydofs = np.concatenate([car.dof(0, "y")[None], bog.all("y"), ws.all("y")])
        weights = -p.gravity * np.array([masses[0]] * 1 + [masses[1]] * 2 + [masses[2]] * 4)
        l = g.contact_half_spacing
        wheel_dofs = np.repeat(np.stack([ws.all("y"), ws.all("rx")], axis=1), 2, axis=0)
        wheel_coeffs = np.tile([[1.0, l], [1.0, -l]], (4, 1))
        names = tuple(f"{j + 1}_{r}" for j in range(4) for r in rails)
        load = p.static_wheel_load
        return VehicleParts(
            parts=parts,
            gravity_dofs=ydofs,
            gravity_values=weights,
            wheel_dofs=wheel_dofs,
            wheel_coeffs=wheel_coeffs,
            wheel_x=np.repeat(self.wheelset_x, 2),
            wheel_rail=np.tile([0, 1], 4),
            wheel_names=names,
            static_wheel_loads=np.full(8, load),
            bodies={"bogie": int(bog.dof(0, "y")), "car": int(car.dof(0, "y"))},
            rolls={"bogie": int(bog.dof(0, "rx")), "car": int(car.dof(0, "rx"))},
            boxes=self._boxes(car.dofs(0), bog.dofs(np.arange(2)), ws.dofs(np.arange(4))),
        )

    def _boxes(self, car: np.ndarray, bogies: np.ndarray, wheelsets: np.ndarray) -> BodyBoxes:
        """The seven bodies as boxes (drawing sizes: car 26 x 3.4 x 2.8 m around its centre
        of gravity, bogies 3.4 x 2.6 x 0.5 m, wheelsets 0.9 x 1.6 x 0.9 m)."""
        g = self.geometry
        centres = np.array(
            [
                [0.0, g.car_cg_height],
                *[[x, g.bogie_cg_height] for x in self.bogie_x],
                *[[x, g.axle_height] for x in self.wheelset_x],
            ]
        )
        size = np.array([[26.0, 2.8, 3.4]] + [[3.4, 0.5, 2.6]] * 2 + [[0.9, 0.9, 1.6]] * 4)
        # VTK hexahedron corner order: bottom face counter-clockwise, then the top face
        unit = (
            np.array(
                [
                    [-1, -1, -1],
                    [1, -1, -1],
                    [1, -1, 1],
                    [-1, -1, 1],
                    [-1, 1, -1],
                    [1, 1, -1],
                    [1, 1, 1],
                    [-1, 1, 1],
                ]
            )
            * 0.5
        )
        rel = unit[None] * size[:, None, :]  # (7, 8, 3) from each centre
        points = (rel + np.column_stack([centres, np.zeros(7)])[:, None, :]).reshape(-1, 3)
        maps = np.concatenate([_point_map(r, 5) for r in rel])  # (56, 3, 5)
        body_dofs = np.full((7, 5), -1, dtype=np.int64)
        body_dofs[0], body_dofs[1:3], body_dofs[3:, :3] = car, bogies, wheelsets
        dofs = np.repeat(body_dofs, 8, axis=0)
        names = ("car", "bogie_1", "bogie_2", *(f"wheelset_{i + 1}" for i in range(4)))
        return BodyBoxes(points, np.arange(56).reshape(7, 8), dofs, maps, names)

    def _masses(self) -> tuple[float, float, float]:
        p = self.params
        return p.car_mass, p.bogie_mass, p.wheelset_mass

    # ------------------------------------------------------------------ matrices
    def parts(self, car: np.ndarray, bogies: np.ndarray, wheelsets: np.ndarray) -> list:
        """Element matrices on the DOFs of the car (5,), bogies (2, 5) and wheelsets (4, 3)."""
        p, g = self.params, self.geometry
        Mc, Mb, Mw = self._masses()
        mass = [
            GroupMatrices(
                ElementGroup(car[None], "car_mass"), M=np.diag([Mc, Mc, *p.car_inertia])[None]
            ),
            GroupMatrices(
                ElementGroup(bogies, "bogie_mass"),
                M=np.broadcast_to(np.diag([Mb, Mb, *p.bogie_inertia]), (2, 5, 5)),
            ),
            GroupMatrices(
                ElementGroup(wheelsets, "wheelset_mass"),
                M=np.broadcast_to(np.diag([Mw, Mw, p.wheelset_inertia_x]), (4, 3, 3)),
            ),
        ]
        side = np.array([-1.0, 1.0])
        # secondary: per bogie and side, car-bogie, at the secondary plane
        xs = np.repeat(self.bogie_x, 2)
        zs = np.tile(side * g.secondary_half_spacing, 2)
        rc = np.column_stack([xs, np.full(4, g.secondary_height - g.car_cg_height), zs])
        rb = np.column_stack([np.zeros(4), np.full(4, g.secondary_height - g.bogie_cg_height), zs])
        k2 = np.array([p.k2l, p.k2v, p.k2h])
        c2 = np.array([p.c2l, p.c2v, p.c2h])
        PA, PB = _point_map(rc, 5), _point_map(rb, 5)
        sec_dofs = np.concatenate(
            [np.broadcast_to(car, (4, 5)), np.repeat(bogies, 2, axis=0)], axis=1
        )
        # primary: per wheelset and side, bogie-wheelset, at the axle height
        xw = self.wheelset_x - np.repeat(self.bogie_x, 2)  # from the bogie centre
        xp = np.repeat(xw, 2)
        zp = np.tile(side * g.primary_half_spacing, 4)
        h = g.axle_height
        rb1 = np.column_stack([xp, np.full(8, h - g.bogie_cg_height), zp])
        rw = np.column_stack([np.zeros(8), np.zeros(8), zp])
        k1 = np.array([p.k1l, p.k1v, p.k1h])
        c1 = np.array([p.c1l, p.c1v, p.c1h])
        QA, QB = _point_map(rb1, 5), _point_map(rw, 3)
        pri_dofs = np.concatenate(
            [np.repeat(np.repeat(bogies, 2, axis=0), 2, axis=0), np.repeat(wheelsets, 2, axis=0)],
            axis=1,
        )
        lat = np.full((4, 1, 1), g.wheelset_lateral_stiffness)
        return mass + [
            GroupMatrices(
                ElementGroup(sec_dofs, "secondary"), K=_springs(PA, PB, k2), C=_springs(PA, PB, c2)
            ),
            GroupMatrices(
                ElementGroup(pri_dofs, "primary"), K=_springs(QA, QB, k1), C=_springs(QA, QB, c1)
            ),
            GroupMatrices(ElementGroup(wheelsets[:, 1:2], "wheelset_lateral_restraint"), K=lat),
        ]

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
        """Dense M, C, K (27 x 27) of the vehicle alone and the DOF names."""
        dm = DofMap()
        car = dm.add("car", 1, BODY_COMPONENTS)
        bog = dm.add("bogie", 2, BODY_COMPONENTS)
        ws = dm.add("wheelset", 4, WHEELSET_COMPONENTS)
        M, C, K, _ = assemble_system(
            dm.ndofs, self.parts(car.dofs(0), bog.dofs(np.arange(2)), ws.dofs(np.arange(4)))
        )
        names = (
            [f"car {c}" for c in BODY_COMPONENTS]
            + [f"bogie {i + 1} {c}" for i in range(2) for c in BODY_COMPONENTS]
            + [f"wheelset {i + 1} {c}" for i in range(4) for c in WHEELSET_COMPONENTS]
        )
        return M.toarray(), C.toarray(), K.toarray(), names

    def modes(self) -> list[Mode]:
        """Natural modes with the wheelsets held vertically and in roll by the rails (no
        Hertz spring, as Table 2): 19 modes, ascending."""
        M, _, K, names = self.matrices()
        free = [
            i
            for i, n in enumerate(names)
            if not (n.startswith("wheelset") and n.endswith((" y", " rx")))
        ]
        w2, phi = sla.eigh(K[np.ix_(free, free)], M[np.ix_(free, free)])
        out = []
        for j in range(len(free)):
            energy = np.diag(M)[free] * phi[:, j] ** 2  # kinetic-energy share per DOF
            dom = names[free[int(np.argmax(energy))]]
            out.append(
                Mode(
                    float(np.sqrt(max(w2[j], 0.0)) / (2 * np.pi)),
                    dom,
                    _describe(dom, phi[:, j], [names[i] for i in free]),
                )
            )
        return out


_WORDS = {
    "y": "vertical movement",
    "z": "lateral movement",
    "rx": "rolling",
    "ry": "yawing",
    "rz": "pitching",
}


def _describe(dominant: str, shape: np.ndarray, names: list[str]) -> str:
    """``pitching of bogies (in phase)``-style description from the dominant DOF."""
    body, *_, comp = dominant.split()
    if body == "car":
        return f"{_WORDS[comp]} of car body"
    # the same DOF of the two (four) like bodies: in or out of phase
    same = [i for i, n in enumerate(names) if n.startswith(body) and n.endswith(f" {comp}")]
    a = shape[same]
    phase = (
        "in phase"
        if np.all(a * a[np.argmax(np.abs(a))] >= -1e-9 * np.max(a**2))
        else "out of phase"
    )
    plural = {"bogie": "bogies", "wheelset": "wheelsets"}[body]
    return f"{_WORDS[comp]} of {plural} ({phase})"
