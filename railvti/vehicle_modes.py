"""The vehicle's natural frequencies with the wheelsets fixed, against the paper
(``railvti modes``).

The 2D vehicle is the 1/8 car of Eq. 1 (two modes, Table 1); the 3D vehicle is the
27-DOF rigid vehicle with its wheelsets held by the rails and no Hertz spring (19
modes), each of Table 2's modes matched to the lowest railvti mode with the same
dominant DOF (:func:`railvti.presets.table2_counterparts`).
"""

from __future__ import annotations

from dataclasses import dataclass

from railvti.vehicle.eighth_car import EighthCar
from railvti.vehicle.rigid27 import RigidVehicle

from .config import ModelKind, RunConfig
from .presets import TABLE2_MODES, table2_counterparts

__all__ = ["PaperMode", "VehicleMode", "TABLE1_MODES", "vehicle_modes"]


@dataclass(frozen=True)
class PaperMode:
    """A mode of the paper's tables: its number, frequency (Hz) and description."""

    number: int
    frequency_hz: float
    description: str


@dataclass(frozen=True)
class VehicleMode:
    """One natural mode of railvti's vehicle.

    Attributes
    ----------
    frequency_hz : float
        Natural frequency, Hz.
    description : str
        What moves.
    dominant : str or None
        The DOF with the largest kinetic-energy share (3D vehicle), e.g. ``"car y"``;
        None for the 1/8 car, whose two modes are named by their body.
    paper : PaperMode or None
        The paper's counterpart (Table 1 in 2D, Table 2 in 3D), if it lists one.
    """

    frequency_hz: float
    description: str
    dominant: str | None = None
    paper: PaperMode | None = None


#: Table 1 of the paper: the 1/8 car's frequencies with the wheelset fixed, ascending
TABLE1_MODES = (
    PaperMode(1, 0.79107, "vertical movement of 1/8 car body"),
    PaperMode(2, 5.59980, "vertical movement of 1/4 bogie"),
)


def vehicle_modes(
    config: RunConfig | None = None, *, vehicle: ModelKind | str = ModelKind.TWO_D
) -> list[VehicleMode]:
    """Natural modes of the vehicle with the wheelsets fixed, ascending in frequency.

    Parameters
    ----------
    config : RunConfig, optional
        Its ``vehicle`` parameters are used. Default: the paper's (``RunConfig()``).
    vehicle : ModelKind or {"2d", "3d"}
        ``"2d"``: the 1/8 car of Eq. 1 (2 modes, against Table 1); ``"3d"``: the
        27-DOF rigid vehicle with the wheelsets held by the rails (19 modes, against
        Table 2).

    Returns
    -------
    list of VehicleMode
        The modes, each with the paper's counterpart where the tables list one.
    """
    params = (RunConfig() if config is None else config).vehicle
    if ModelKind(vehicle) is ModelKind.TWO_D:
        f = EighthCar(params).fixed_wheel_frequencies()
        return [
            VehicleMode(float(v), ref.description, paper=ref)
            for v, ref in zip(f, TABLE1_MODES, strict=True)
        ]
    modes = RigidVehicle(params).modes()
    paper = {
        i: PaperMode(number, hz, text)
        for (number, hz, text, _), i in zip(
            TABLE2_MODES, table2_counterparts(modes).values(), strict=True
        )
    }
    return [
        VehicleMode(m.frequency_hz, m.description, m.dominant, paper.get(i))
        for i, m in enumerate(modes)
    ]
