"""Run configuration: one frozen dataclass per section, loaded from TOML.

Every option is declared once here. ``RunConfig()`` is the paper's case (the
``nguyen2014`` preset: Table 3, dt = 0.2 ms, 300 km/h, profile D11). A TOML
file overrides any subset::

    model = "2d"
    speed_kmh = 340
    irregularity = "D13"

    [track]
    pad_stiffness = 120e6

    [simulation]
    dt = 1e-4

Unknown keys are rejected with the key path and a suggestion
(:mod:`railvti.configio`). SI units everywhere except ``speed_kmh``.
"""

from __future__ import annotations

import dataclasses
import enum
from dataclasses import dataclass, field
from pathlib import Path

from railvti.contact.hertz import ContactModel, HertzParams
from railvti.mesh.trackmesh import Boundary, MeshPreset, TrackMesh3D, preset_geometry, preset_mesh
from railvti.track.params import NGUYEN2014_TRACK, RailSection, TrackParams
from railvti.track.track2d import Track2DOptions
from railvti.track.track3d import DEFAULT_INFINITE_BOUNDARIES
from railvti.vehicle.params import VehicleParams

from .configio import check_fields, from_mapping, load_toml, to_mapping
from .errors import ConfigError
from .presets import DEFAULT_PRESET, check_integration, get_preset
from .units import KMH

__all__ = [
    "ModelKind",
    "SimulationOptions",
    "StartState",
    "OutputOptions",
    "Track3DOptions",
    "RunConfig",
    "load_config",
    "plausibility_warnings",
    "CHOPRA_DT_OVER_T",
]

#: the preset whose parameter sets and time integration are the defaults: the one source
#: of the defaults of the Python API, a TOML file and the CLI (all start from RunConfig())
_DEFAULTS = get_preset(DEFAULT_PRESET)

#: bounds of the fields (``metadata``: railvti.configio.BOUNDS, checked by check_fields)
_POSITIVE = {"gt": 0.0}
_NON_NEGATIVE = {"ge": 0.0}


class ModelKind(enum.Enum):
    """Which vehicle-track model a run uses."""

    TWO_D = "2d"
    THREE_D = "3d"


class StartState(enum.Enum):
    """How a run leaves its static equilibrium at ``t = 0``."""

    #: track and wheels in the quasi-static moving state, sprung bodies at rest
    #: (:func:`railvti.analysis.transient.moving_start`)
    MOVING = "moving"
    #: everything at rest (ABAQUS's ``*STATIC`` step, then ``*DYNAMIC``): the wheels
    #: must follow the profile's slope at once, the first steps jump
    REST = "rest"


@dataclass(frozen=True)
class SimulationOptions:
    """Time integration and contact solution.

    Attributes
    ----------
    dt : float
        Time step (s); the paper uses 0.2 ms (dt/T <= 0.1 up to 500 Hz).
    hht_alpha : float
        HHT-alpha parameter in [-1/3, 0].
    newton_tol : float
        Absolute tolerance on the Hertz compression residual (m). 1e-12 m is
        ~1e-8 of the static compression (~0.1 mm).
    end_margin : float
        Distance (m) between each rail end and the nearest wheel at the start
        and at the end of the run. 12 m: the contact-force peaks change by less
        than 0.1 % when the rail is 10 m longer at both ends (tested), and a 90 m
        track leaves every wheel a lead-in (``output.lead_in``) before the
        monitored railpads at the middle, up to 360 km/h.
    contact : ContactModel
        Nonlinear Hertz (Eq. 15) or the Hertz law linearised about the static load.
    start : StartState
        Leave the static equilibrium moving (default) or at rest.
    """

    dt: float = _DEFAULTS.dt
    hht_alpha: float = _DEFAULTS.hht_alpha
    newton_tol: float = field(default=1e-12, metadata=_POSITIVE)
    end_margin: float = field(default=12.0, metadata=_NON_NEGATIVE)
    contact: ContactModel = ContactModel.HERTZ
    start: StartState = StartState.MOVING

    def __post_init__(self):
        check_integration(
            self.dt, self.hht_alpha, "key 'simulation.dt'", "key 'simulation.hht_alpha'"
        )


@dataclass(frozen=True)
class OutputOptions:
    """Which track points are monitored and what is written.

    Attributes
    ----------
    monitor_x : float or None
        Track position (m) around which the monitored sleeper and rail point
        are chosen; ``None`` means the middle of the track.
    n_pads : int
        Number of consecutive railpads monitored, centred on ``monitor_x``; 0: none
        (then no pad figures, and no check that every wheel passes them).
    acceleration_band_hz : float
        Upper edge (Hz) of the band in which the peak rail acceleration is
        reported (zero-phase 4th-order Butterworth low-pass). 500 Hz is the
        paper's evaluation band (dt = 0.2 ms gives dt/T <= 0.1 up to it); the
        unfiltered peak, dominated by content near and above the pinned-pinned
        resonance that the time step does not resolve, is reported beside it.
    lead_in : float
        Time (s) from the start left out of the statistics (maxima, DAF) in
        ``summary.json``; the histories keep it. The run starts from the static
        equilibrium on the irregular rail moving quasi-statically; the dynamic
        wake of each wheel in the track takes ~0.1 s to build up (smooth track,
        300 km/h: the peak contact force is 0.8 % above its steady value at
        0.03-0.09 s and within 0.2 % after 0.1 s).
    vtk_every : int
        Write the track's displacement to ``track.pvd`` every this many steps
        (0: no VTK time series).
    """

    monitor_x: float | None = None
    n_pads: int = field(default=5, metadata=_NON_NEGATIVE)
    lead_in: float = field(default=0.1, metadata=_NON_NEGATIVE)
    acceleration_band_hz: float = field(default=500.0, metadata=_POSITIVE)
    vtk_every: int = field(default=0, metadata=_NON_NEGATIVE)


@dataclass(frozen=True)
class Track3DOptions:
    """Discretisation of the 3D track (the ``[track3d]`` section).

    Attributes
    ----------
    mesh : MeshPreset
        Mesh density preset (``coarse``, ``default``, ``fine``).
    infinite_boundaries : tuple of Boundary
        Faces that carry infinite elements, each once; default the sides and the
        bottom. Add ``start_end`` and ``finish_end`` for short models.
    subgrade_depth : float or None
        Depth of the subgrade box below the formation (m); ``None``: 3 m. The
        preset's number of subgrade layers is kept, so their cells stretch. The
        first 3D resonance depends on it (``docs/receptance3d.md``).
    half_width : float or None
        Half-width of the subgrade box, track centre to a side face (m); ``None``: 5 m.
    """

    mesh: MeshPreset = MeshPreset.DEFAULT
    infinite_boundaries: tuple[Boundary, ...] = DEFAULT_INFINITE_BOUNDARIES
    subgrade_depth: float | None = field(default=None, metadata=_POSITIVE)
    half_width: float | None = field(default=None, metadata=_POSITIVE)

    def __post_init__(self):
        # checked here too, not only by RunConfig: the options build a mesh on their own
        check_fields(self, "track3d.")
        faces = [b.value for b in self.infinite_boundaries]
        if len(set(faces)) != len(faces):
            raise ConfigError(
                f"key 'track3d.infinite_boundaries': expected each face once, got {faces}"
            )

    def track_length(self, params: TrackParams) -> float:
        """The 3D track's length (m): ``params.length``, or the mesh preset's."""
        return preset_geometry(self.mesh).length if params.length is None else params.length

    def build_mesh(self, params: TrackParams = NGUYEN2014_TRACK) -> TrackMesh3D:
        """The mesh these options describe, with the length, sleeper spacing, sleeper
        width and mass, sleeper density and ballast depth of ``params``."""
        return preset_mesh(
            self.mesh,
            length=params.length,
            subgrade_depth=self.subgrade_depth,
            half_width=self.half_width,
            sleeper_spacing=params.sleeper_spacing,
            sleeper_width=params.sleeper_width,
            sleeper_mass=2.0 * params.half_sleeper_mass,
            sleeper_density=params.sleeper_density,
            ballast_depth=params.ballast_depth,
        )


@dataclass(frozen=True)
class RunConfig:
    """Everything a run depends on; a run is a pure function of it.

    Attributes
    ----------
    model : ModelKind
        ``2d`` or ``3d``: the paper's two pairs (1/8 cars on the 2D track, the
        27-DOF vehicle on the 3D track).
    vehicle_model, track_model : ModelKind or None
        The vehicle and the track apart (``None``: as ``model``): the 27-DOF
        vehicle on the 2D track runs on one 2D track under each rail; 1/8 cars on
        the 3D track stand four per rail.
    speed_kmh : float
        Vehicle speed (km/h).
    irregularity : str
        Irregularity preset (``D11``, ``D12``, ``D13``, ``german-low``, ...) or
        ``smooth``.
    seed : int or None
        Override of the irregularity preset's seed.
    vehicle, track, rail, hertz : parameter sets (Table 3 by default)
    track2d : Track2DOptions
        2D discretisation (elements per bay, ballast mass model).
    track3d : Track3DOptions
        3D discretisation (mesh preset, faces with infinite elements, box size); the
        track's length is ``track.length`` in both models.
    simulation : SimulationOptions
    output : OutputOptions
    """

    model: ModelKind = ModelKind.TWO_D
    vehicle_model: ModelKind | None = None
    track_model: ModelKind | None = None
    speed_kmh: float = field(default=300.0, metadata=_POSITIVE)
    irregularity: str = "D11"
    seed: int | None = field(default=None, metadata=_NON_NEGATIVE)
    vehicle: VehicleParams = _DEFAULTS.vehicle
    track: TrackParams = _DEFAULTS.track
    rail: RailSection = _DEFAULTS.rail
    hertz: HertzParams = _DEFAULTS.hertz
    track2d: Track2DOptions = Track2DOptions(ballast_mass=_DEFAULTS.ballast_mass)
    track3d: Track3DOptions = field(default_factory=Track3DOptions)
    simulation: SimulationOptions = field(default_factory=SimulationOptions)
    output: OutputOptions = field(default_factory=OutputOptions)

    def __post_init__(self):
        # every number of every section: finite and within its field's declared range
        check_fields(self)
        _check_whole_bays(self.track.length, self.track.sleeper_spacing)

    @property
    def speed(self) -> float:
        """Vehicle speed (m/s)."""
        return self.speed_kmh * KMH

    def as_model(self, kind: ModelKind) -> RunConfig:
        """This configuration with the paper's pair ``kind`` (vehicle and track alike)."""
        return dataclasses.replace(self, model=kind, vehicle_model=None, track_model=None)

    @property
    def vehicle_kind(self) -> ModelKind:
        """The vehicle model: :attr:`vehicle_model`, or :attr:`model`'s."""
        return self.model if self.vehicle_model is None else self.vehicle_model

    @property
    def track_kind(self) -> ModelKind:
        """The track model: :attr:`track_model`, or :attr:`model`'s."""
        return self.model if self.track_model is None else self.track_model

    @classmethod
    def from_preset(cls, name: str = DEFAULT_PRESET, **overrides) -> RunConfig:
        """A configuration with a preset's parameter sets and ``overrides``
        (``RunConfig.from_preset()`` is ``RunConfig()``)."""
        p = get_preset(name)
        base = cls(
            vehicle=p.vehicle,
            track=p.track,
            rail=p.rail,
            hertz=p.hertz,
            track2d=Track2DOptions(ballast_mass=p.ballast_mass),
            simulation=SimulationOptions(dt=p.dt, hht_alpha=p.hht_alpha),
        )
        return dataclasses.replace(base, **overrides)

    def replace(self, **changes) -> RunConfig:
        return dataclasses.replace(self, **changes)

    def to_mapping(self) -> dict:
        return to_mapping(self)

    @classmethod
    def from_mapping(cls, data) -> RunConfig:
        return from_mapping(cls, data)


#: Chopra's accuracy limit on dt / T that the paper cites (periods resolved by ten steps)
CHOPRA_DT_OVER_T = 0.1


def plausibility_warnings(config: RunConfig) -> list[str]:
    """What makes a legal configuration's answer doubtful, one sentence each.

    The time step against the output band: above Nyquist (``1 / (2 dt)``) the
    band-limited rail acceleration is the unfiltered one; beyond Chopra's
    ``dt / T <= 0.1`` the band's upper frequencies are not integrated accurately.
    The speed against the track's critical speed (:mod:`railvti.track.critical`):
    above it the response is resonant. A built model adds what needs it
    (:meth:`railvti.model.CoupledModel.warnings`).
    """
    sim, out = config.simulation, config.output
    band = out.acceleration_band_hz
    warnings = []
    nyquist = 0.5 / sim.dt
    if band >= nyquist:
        warnings.append(
            f"output.acceleration_band_hz = {band:g} Hz is at or above the "
            f"Nyquist frequency of simulation.dt = {sim.dt:g} s ({nyquist:g} Hz): "
            "the band-limited rail acceleration is the unfiltered one"
        )
    elif sim.dt * band > CHOPRA_DT_OVER_T * (1 + 1e-9):  # dt = 0.1 / band is at the limit
        warnings.append(
            f"simulation.dt = {sim.dt:g} s resolves {band:g} Hz with "
            f"dt/T = {sim.dt * band:.2f} > {CHOPRA_DT_OVER_T:g} (Chopra's "
            f"limit, cited by the paper): use dt <= "
            f"{CHOPRA_DT_OVER_T / band:g} s for the 0-{band:g} Hz outputs"
        )
    critical, what = _critical_speed(config)
    if config.speed > critical:
        warnings.append(
            f"speed_kmh = {config.speed_kmh:g} km/h is above {what} "
            f"({critical / KMH:.0f} km/h): the track's response there is "
            "resonant, and the answer of a linear model doubtful"
        )
    return warnings


def _critical_speed(config: RunConfig) -> tuple[float, str]:
    """The track's critical speed (m/s) and what it is."""
    from railvti.mesh.trackmesh import MaterialId
    from railvti.track.critical import rayleigh_wave_speed, winkler_critical_speed
    from railvti.track.materials import Materials

    if config.track_kind is ModelKind.TWO_D:
        return (
            winkler_critical_speed(config.track, config.rail),
            "the 2D track's critical speed (a beam on a Winkler foundation)",
        )
    subgrade = Materials.from_params(config.track)[MaterialId.SUBGRADE].solid
    return rayleigh_wave_speed(subgrade), "the Rayleigh wave speed of the subgrade"


def _check_whole_bays(length: float | None, spacing: float) -> None:
    """Both track models are built of whole sleeper bays: ``[track] length`` is one of
    their lengths or none (the model's own)."""
    if length is None:
        return
    bays = length / spacing
    if abs(bays - round(bays)) > 1e-9 * bays or round(bays) < 3:
        raise ConfigError(
            f"key 'track.length': expected a whole number (>= 3) of sleeper spacings "
            f"(track.sleeper_spacing = {spacing:g} m), got {length:g} m"
        )


def load_config(path: str | Path) -> RunConfig:
    """Load a :class:`RunConfig` from a TOML file (unknown keys are errors)."""
    return load_toml(RunConfig, path)
