"""The paper's 2D vehicle-track system: four 1/8 cars on the Fig. 3 track.

:func:`build_model2d` composes the rooms: the track of ``mesh.track2d``, four
:class:`railvti.vehicle.EighthCar` units at the wheel positions of the full vehicle
(wheelsets 2.5 m apart, bogie centres 17.375 m apart), the irregularity of
``contact.irregularity`` and the Hertz coupling of ``contact.wheel_rail``.
The vehicle's weight is the only static load: displacements are measured from
the unloaded track in its own equilibrium.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from railvti.contact.hertz import ContactModel, HertzLaw, LinearHertzLaw, hertz_coefficient
from railvti.contact.irregularity import IrregularityError, Profile, profile_from_name
from railvti.contact.wheel_rail import WheelRailCoupling
from railvti.fem.assembly import ElementGroup, GroupMatrices, assemble_system
from railvti.fem.dofs import Block, DofMap
from railvti.track.track2d import Track2D, build_track2d
from railvti.vehicle.eighth_car import COMPONENTS, EighthCar

from .config import RunConfig
from .errors import ConfigError

__all__ = ["Model2D", "build_model2d", "vehicle_travel"]


@dataclass
class Model2D:
    """Assembled 2D system.

    Attributes
    ----------
    M, C, K : scipy.sparse.csc_matrix, shape (n, n)
    gravity : ndarray, shape (n,)
        Weight of the vehicles (N).
    track : Track2D
    vehicle : Block
        DOF block of the 1/8-car units (components ``car``, ``bogie``, ``wheel``).
    coupling : WheelRailCoupling
    profile : Profile
    static_wheel_load : float
        (M_c + 2 M_b + 4 M_w) g / 8 (N).
    n_steps : int
        Steps for the vehicle to travel from start to end position.
    """

    config: RunConfig
    dofmap: DofMap
    M: sp.csc_matrix
    C: sp.csc_matrix
    K: sp.csc_matrix
    gravity: np.ndarray
    track: Track2D
    vehicle: Block
    coupling: WheelRailCoupling
    profile: Profile
    static_wheel_load: float
    n_steps: int

    @property
    def ndofs(self) -> int:
        return self.dofmap.ndofs


def vehicle_travel(config: RunConfig) -> tuple[np.ndarray, float]:
    """Initial wheel positions (m, front first, shape (4,)) and travel distance (m).

    The rear wheel starts ``end_margin`` from the rail's start; the front wheel
    stops ``end_margin`` before the rail's end.
    """
    rel = np.asarray(config.vehicle.wheel_positions())
    span = rel.max() - rel.min()
    margin = config.simulation.end_margin
    travel = config.track.length - 2 * margin - span
    if travel <= 0:
        raise ConfigError(
            f"key 'track.length': {config.track.length} m leaves no travel for a "
            f"{span:.3f} m wheel base with end_margin {margin} m on both sides"
        )
    x0 = margin + (rel - rel.min())
    return x0, travel


def build_model2d(config: RunConfig, *, profile: Profile | None = None) -> Model2D:
    """Assemble the 2D model of ``config`` (vehicle at its start position)."""
    dm = DofMap()
    track = build_track2d(dm, config.track, config.rail, config.track2d)
    car = EighthCar(config.vehicle)
    x0, travel = vehicle_travel(config)
    nw = x0.size
    veh = dm.add("vehicle", nw, COMPONENTS)
    unit_dofs = veh.dofs(np.arange(nw))  # (nw, 3)
    parts = list(track.parts)
    parts.append(
        GroupMatrices(
            ElementGroup(unit_dofs, "vehicle"),
            K=np.broadcast_to(car.stiffness(), (nw, 3, 3)),
            C=np.broadcast_to(car.damping(), (nw, 3, 3)),
            M=np.broadcast_to(car.mass(), (nw, 3, 3)),
        )
    )
    M, C, K, _ = assemble_system(dm.ndofs, parts)
    gravity = np.zeros(dm.ndofs)
    gravity[unit_dofs.ravel()] = np.tile(car.gravity_load(), nw)

    if profile is None:
        try:
            profile = profile_from_name(config.irregularity, length=config.track.length,
                                        seed=config.seed)
        except IrregularityError as exc:
            raise ConfigError(f"key 'irregularity': {exc}") from exc
    F0 = car.static_wheel_load
    C_H = hertz_coefficient(config.hertz)
    if config.simulation.contact is ContactModel.HERTZ:
        law = HertzLaw(C_H, nominal_load=F0)
    else:
        law = LinearHertzLaw.about(C_H, F0)
    coupling = WheelRailCoupling(
        rails=(track.rail_interpolation,) * nw,
        wheel_dofs=veh.dof(np.arange(nw), "wheel"),
        x0=x0,
        speed=config.speed,
        irregularity=(profile.vertical,) * nw,
        law=law,
        flexibility=(track.local_flexibility,) * nw,
    )
    n_steps = int(np.ceil(travel / (config.speed * config.simulation.dt)))
    return Model2D(config, dm, M, C, K, gravity, track, veh, coupling, profile, F0, n_steps)
