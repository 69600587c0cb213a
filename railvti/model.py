"""The coupled model: a track, a vehicle (or moving loads) and their contacts on one DOF map.

:func:`build_model` composes the rooms for a :class:`~railvti.config.RunConfig`:

1. the track model (:func:`railvti.track.track2d.build_track2d` or
   :func:`railvti.track.track3d.build_track3d`) adds its blocks to a fresh
   :class:`~railvti.fem.dofs.DofMap` and returns its parts;
2. the vehicle (:class:`railvti.vehicle.eighth_car.EighthCarVehicle`) adds its
   blocks after the track's and returns its parts, weight and wheels;
3. :func:`assemble` assembles all parts on one pattern and applies the track's
   ties;
4. the wheel-rail coupling (:class:`railvti.contact.wheel_rail.WheelRailCoupling`)
   joins each wheel ``(dofs, coeffs)`` to the interpolation of its rail, with the
   rail's own profile and local flexibility;
5. :meth:`CoupledModel.probes` turns the output options into named channels, each
   a linear function of the state.

The same model without a vehicle carries :class:`MovingLoad` s instead (the
classic moving-load problem; the check that the 3D track runs in the one
transient driver, :func:`railvti.analysis.transient.simulate`).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from railvti.contact.hertz import ContactModel, HertzLaw, LinearHertzLaw, hertz_coefficient
from railvti.contact.irregularity import IrregularityError, Profile, profile_from_name
from railvti.contact.wheel_rail import WheelRailCoupling
from railvti.fem.assembly import assemble_system
from railvti.fem.constraints import apply_ties, tie_matrix
from railvti.fem.dofs import DofMap
from railvti.fem.errors import FemError
from railvti.fem.hht import RayleighSplit
from railvti.fem.mirror import check_mirror_symmetric, validate_mirror
from railvti.fem.solvers import Factor, factorize
from railvti.fem.static import StaticSolver, solve_static
from railvti.track.parts import Track
from railvti.track.track2d import track2d_length
from railvti.vehicle.eighth_car import EighthCarVehicle
from railvti.vehicle.parts import Vehicle, VehicleParts
from railvti.vehicle.rigid27 import RigidVehicle

from .config import ModelKind, RunConfig, StartState, plausibility_warnings
from .errors import ConfigError
from .results import Channel, Quantity

__all__ = [
    "AssembledSystem",
    "StaticCache",
    "assemble",
    "TrackModel",
    "assemble_track",
    "build_track_model",
    "CoupledModel",
    "MovingLoad",
    "Probes",
    "build_model",
    "build_models",
    "build_track",
    "system_key",
    "track_length",
    "vehicle_travel",
]

log = logging.getLogger(__name__)


@dataclass(eq=False)
class AssembledSystem:
    """M, C, K of a set of parts on one DOF map, with the track's ties applied.

    Attributes
    ----------
    M, C, K : scipy.sparse.csc_matrix, shape (n, n)
        ``Q^T A Q`` when there are ties (``Q`` the tie matrix): the rows and columns
        of a tied DOF are then empty but for a positive diagonal in ``K``, so that it
        is decoupled and carries zero for zero load (the track's
        :meth:`~railvti.track.parts.Ties.complete` fills it in).
    """

    M: sp.csc_matrix
    C: sp.csc_matrix
    K: sp.csc_matrix
    #: C as Rayleigh damping plus a rest (:class:`~railvti.fem.hht.RayleighSplit`), when
    #: the Rayleigh-damped parts share one (alpha, beta); the step's products use it
    rayleigh: RayleighSplit | None = None

    @property
    def n_dofs(self) -> int:
        return self.K.shape[0]


def assemble(ndofs: int, parts, ties=None) -> AssembledSystem:
    """Assemble ``parts`` (:class:`~railvti.fem.assembly.GroupMatrices`) and apply ``ties``
    (:class:`~railvti.track.parts.Ties` or None)."""
    parts = list(parts)
    M, C, K, _ = assemble_system(ndofs, parts)
    pairs = {p.rayleigh for p in parts if p.rayleigh is not None}
    # the rest: every part but the Rayleigh-damped ones (assembled apart, not as a
    # difference, so that its pattern is its own)
    rest = None
    if len(pairs) == 1:
        M0, C0, K0, _ = assemble_system(ndofs, [p for p in parts if p.rayleigh is None])
        rest = (M0, C0, K0)
    if ties is not None:
        hd = ties.dofs
        Q = tie_matrix(ndofs, hd, ties.masters, ties.weights)
        # any positive value decouples a tied DOF; the mean diagonal keeps the scale of
        # K, and K0 gets the same, so that K - K0 is zero there
        diagonal = float(K.diagonal()[hd].mean())

        def tied(Mx, Cx, Kx):
            return (
                apply_ties(Q, Mx, hd),
                apply_ties(Q, Cx, hd),
                apply_ties(Q, Kx, hd, diagonal=diagonal),
            )

        M, C, K = tied(M, C, K)
        rest = None if rest is None else tied(*rest)
    split = None
    if rest is not None:
        (alpha, beta), (M0, C0, K0) = pairs.pop(), rest
        split = RayleighSplit(alpha, beta, M0=M0, K0=K0, C0=C0)
    return AssembledSystem(M, C, K, split)


@dataclass(eq=False)
class StaticCache:
    """The static solves of the models on one system, computed on first need and shared
    by every model built on it (a batch of :func:`build_models`).

    Attributes
    ----------
    track_factor : Factor or None
        Factor of the track's stiffness alone (:meth:`CoupledModel.track_factor`).
    static_solver : StaticSolver or None
        The static solver with the contacts (:meth:`CoupledModel.static`).
    pad_forces : dict
        Static pad forces (N) by ``(rail, sleeper, load, loaded rails)``
        (:meth:`CoupledModel.static_pad_force`); kept when the factors are released.
    """

    track_factor: Factor | None = None
    static_solver: StaticSolver | None = None
    pad_forces: dict[tuple[int, int, float, tuple[int, ...]], float] = field(default_factory=dict)

    def release(self) -> None:
        """Drop the two factors (a later solve factorises again)."""
        self.track_factor = None
        self.static_solver = None


class _Assembled:
    """``M, C, K`` and ``n_dofs`` of a model holding an :class:`AssembledSystem` ``system``."""

    system: AssembledSystem

    @property
    def M(self) -> sp.csc_matrix:
        return self.system.M

    @property
    def C(self) -> sp.csc_matrix:
        return self.system.C

    @property
    def K(self) -> sp.csc_matrix:
        return self.system.K

    @property
    def n_dofs(self) -> int:
        return self.system.n_dofs


@dataclass(eq=False)
class TrackModel(_Assembled):
    """A track alone on its DOF map, assembled (static and receptance analyses).

    Attributes
    ----------
    track : Track
    dofmap : DofMap
    system : AssembledSystem
    """

    track: Track
    dofmap: DofMap
    system: AssembledSystem


def assemble_track(track: Track, dofmap: DofMap) -> TrackModel:
    """Assemble a track built on ``dofmap`` alone (its ties applied)."""
    t0 = time.perf_counter()
    system = assemble(dofmap.ndofs, track.parts, track.ties)
    track.timings["assembly_s"] = time.perf_counter() - t0
    return TrackModel(track, dofmap, system)


def build_track_model(config: RunConfig) -> TrackModel:
    """The track of ``config`` alone on a fresh DOF map, assembled (static and
    receptance analyses)."""
    dm = DofMap()
    return assemble_track(build_track(config, dm), dm)


def build_track(config: RunConfig, dofmap: DofMap) -> Track:
    """The track model of ``config`` on ``dofmap``: the 2D track (one under each rail for
    the 27-DOF vehicle) or the 3D one."""
    if config.track_kind is ModelKind.TWO_D:
        from railvti.track.track2d import build_track2d, build_track2d_pair

        if config.vehicle_kind is ModelKind.THREE_D:
            return build_track2d_pair(dofmap, config.track, config.rail, config.track2d)
        return build_track2d(dofmap, config.track, config.rail, config.track2d)
    from railvti.track.track3d import build_track3d

    o = config.track3d
    return build_track3d(
        dofmap,
        o.build_mesh(config.track),
        config.track,
        config.rail,
        boundaries=o.infinite_boundaries,
    )


@dataclass(frozen=True)
class MovingLoad:
    """A constant vertical force travelling along a rail.

    Attributes
    ----------
    force : float
        Downward force (N).
    x0 : float
        Position at ``t = 0`` (m).
    rail : int
        Index of the track rail it acts on.
    """

    force: float
    x0: float
    rail: int = 0


@dataclass(eq=False)
class Probes:
    """Named output channels of a model, each linear in the state.

    ``values = [F_contact, Pu @ u + Pv @ v + Pa @ a]``: the first
    ``n_contact`` channels are the coupling forces, the rest rows of the
    sparse operators.
    """

    channels: tuple[Channel, ...]
    n_contact: int
    Pu: sp.csr_matrix
    Pv: sp.csr_matrix
    Pa: sp.csr_matrix

    def __call__(self, state) -> np.ndarray:
        """Channel values of an :class:`~railvti.fem.hht.HHTState`, shape (n_channels,)."""
        out = self.Pu @ state.u + self.Pv @ state.v + self.Pa @ state.a
        if self.n_contact:
            return np.concatenate([state.coupling_force, out])
        return out


#: sign of a DOF component under the mirror z -> -z (x along the track, y vertical, z
#: lateral; rotations are pseudovectors): the vehicle's bodies and wheelsets
_MIRROR_Z_SIGN = {"y": 1.0, "z": -1.0, "rx": -1.0, "ry": -1.0, "rz": 1.0}


@dataclass(eq=False)
class CoupledModel(_Assembled):
    """A track with a vehicle (or moving loads) on one DOF map, assembled.

    Attributes
    ----------
    config : RunConfig
    dofmap : DofMap
    track : Track
    system : AssembledSystem
    n_track : int
        The track's DOFs come first: ``[0, n_track)``.
    gravity : ndarray, shape (n,)
        Constant load: the vehicle's weight (N).
    vehicle : VehicleParts or None
    coupling : WheelRailCoupling or None
    profile : Profile or None
        The irregularity the wheels run on.
    loads : tuple of MovingLoad
    speed : float
        Speed of the vehicle or of the loads (m/s).
    n_steps : int
        Steps of ``config.simulation.dt`` from start to end position.
    statics : StaticCache
        The static solves, shared with every model on ``system``.
    """

    config: RunConfig
    dofmap: DofMap
    track: Track
    system: AssembledSystem
    n_track: int
    gravity: np.ndarray
    vehicle: VehicleParts | None = None
    coupling: WheelRailCoupling | None = None
    profile: Profile | None = None
    loads: tuple[MovingLoad, ...] = ()
    speed: float = 0.0
    n_steps: int = 0
    statics: StaticCache = field(default_factory=StaticCache, repr=False)

    def mirror(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The mirror ``z -> -z`` of the whole system, or None if it has none.

        Returns ``(p, s)``: DOF ``i`` maps to ``p[i]`` with sign ``s[i]``
        (:mod:`railvti.fem.mirror`). The track gives its map
        (:meth:`~railvti.track.parts.Track.mirror_map`; None for the 2D tracks), the
        vehicle's DOFs keep their place and
        change sign by component (lateral and the rotations about the vertical and
        along the track). Returned only if ``M``, ``C`` and ``K`` share it, checked
        row by row (:func:`railvti.fem.mirror.check_mirror_symmetric`).
        """
        track_mirror = self.track.mirror_map(z=True)
        if track_mirror is None:
            return None
        p, sg = track_mirror
        for block in self.dofmap.blocks.values():
            if block.offset < self.n_track:
                continue
            signs = [_MIRROR_Z_SIGN.get(c) for c in block.components]
            if None in signs:  # a vehicle part with no mirror of its own (1/8 cars)
                return None
            sg[block.slice] = np.tile(np.asarray(signs, dtype=float), block.n)
        validate_mirror((p, sg), self.n_dofs)  # a wrong map is a bug, not an asymmetry
        try:
            for X, name in ((self.M, "M"), (self.C, "C"), (self.K, "K")):
                check_mirror_symmetric(X, (p, sg), name)
        except FemError as exc:
            log.info("%s: one full factor", exc)
            return None
        return p, sg

    @property
    def sprung_dofs(self) -> np.ndarray:
        """The vehicle's DOFs that no wheel's displacement involves (car bodies, bogies)."""
        if self.vehicle is None:
            return np.zeros(0, dtype=np.int64)
        veh = np.arange(self.n_track, self.n_dofs)
        return np.setdiff1d(veh, self.vehicle.wheel_dofs.ravel())

    def load(self, t: float) -> np.ndarray:
        """External load at ``t`` (s): gravity plus the moving loads, shape (n,)."""
        if not self.loads:
            return self.gravity
        f = self.gravity.copy()
        for ld in self.loads:
            d, N = self.track.rails[ld.rail].interpolation(ld.x0 + self.speed * t)
            np.add.at(f, d[0], -ld.force * N[0])
        return f

    def positions(self, t) -> np.ndarray:
        """Position of the leading wheel (or first load) at times ``t`` (m), shape of ``t``."""
        t = np.asarray(t, dtype=float)
        if self.coupling is not None and self.coupling.n_wheels:
            return self.coupling.x0.max() + self.coupling.speed * t
        x0 = max(ld.x0 for ld in self.loads) if self.loads else 0.0
        return x0 + self.speed * t

    # ------------------------------------------------------------------ outputs
    def static_pad_force(self, rail: int, sleeper: int, load: float) -> float:
        """Pad force (N) under ``sleeper`` of ``rail`` when ``load`` (N) stands above that
        sleeper on every rail the vehicle (or the loads) runs on, as a wheelset stands:
        the reference of the railpad DAF, on the track alone."""
        key = (rail, sleeper, load, tuple(self.loaded_rails.tolist()))
        cache = self.statics.pad_forces
        if key not in cache:
            pads = self.track.pads[rail]
            x = pads.x[sleeper]
            f = np.zeros(self.n_track)
            for r in self.loaded_rails:
                rl = self.track.rails[r]
                f[rl.v_dofs[rl.node_at(x)]] = -load
            u = self.track_factor().solve(f)
            cache[key] = float(pads.forces(u, np.zeros_like(u), [sleeper])[0])
        return cache[key]

    @property
    def loaded_rails(self) -> np.ndarray:
        """Indices of the track rails the wheels (or the loads) run on."""
        if self.vehicle is not None:
            return np.unique(self.vehicle.wheel_rail)
        return np.unique([ld.rail for ld in self.loads]).astype(int)

    def track_factor(self) -> Factor:
        """Factor of the track's stiffness alone (its DOFs come first), computed once."""
        cache = self.statics
        if cache.track_factor is None:
            nt = self.n_track
            cache.track_factor = factorize(
                self.K if nt == self.n_dofs else self.K[:nt, :nt],
                name="the track's stiffness matrix",
                hint="check the stiffnesses of the rail, pads, ballast and subgrade",
            )
        return cache.track_factor

    def release_factors(self) -> None:
        """Drop the factors :meth:`track_factor` and :meth:`static` keep, for every model
        on the same system (the static pad forces stay; a later call factorises again).
        A run calls it once its static start and references are computed: on the 3D
        ``fine`` mesh each factor holds ~6 GB that the HHT factor needs."""
        self.statics.release()

    def static(self, t: float) -> np.ndarray:
        """Static equilibrium under the load at time ``t`` (s), shape (n,): with the
        contacts (Newton), or, without them, one solve with :meth:`track_factor`."""
        if self.coupling is None and self.n_track == self.n_dofs:
            return self.track_factor().solve(self.load(t))
        if self.coupling is None:
            return solve_static(self.K, self.load(t)).u
        # one factor for the instants of a moving start and every model of a batch: the
        # wheels' positions at t = 0 regularise it, other positions are a low-rank update
        cache = self.statics
        if cache.static_solver is None:
            cache.static_solver = StaticSolver(self.K, self.coupling, 0.0)
        return cache.static_solver.solve(self.load(t), self.coupling, t).u

    def monitored_sleepers(self, rail: int = 0) -> np.ndarray:
        """The ``output.n_pads`` sleepers nearest ``output.monitor_x`` (default mid-track)."""
        out = self.config.output
        pads = self.track.pads[rail]
        first = pads.nearest(self._monitor_x) - out.n_pads // 2
        sl = np.arange(first, first + out.n_pads)
        return sl[(sl >= 0) & (sl < pads.n)]

    @property
    def _monitor_x(self) -> float:
        x = self.config.output.monitor_x
        return 0.5 * self.track.length if x is None else x

    def warnings(self) -> list[str]:
        """:func:`~railvti.config.plausibility_warnings` of the configuration, and a
        profile whose longest wavelength is longer than the distance the wheels travel
        after ``output.lead_in`` (the statistics see less than one wave of it)."""
        out = plausibility_warnings(self.config)
        spec = getattr(self.profile, "spec", None)  # a profile of measured heights has none
        if spec is not None and self.coupling is not None:
            c = self.config
            seen = self.speed * max(self.n_steps * c.simulation.dt - c.output.lead_in, 0.0)
            longest = max(spec.wavelength_band)
            if seen < longest:
                out.append(
                    f"the wheels travel {seen:.3g} m after output.lead_in, less than the "
                    f"longest wavelength of profile {c.irregularity} ({longest:g} m): "
                    f"the statistics see part of one wave of it; lengthen "
                    "track.length"
                )
        return out

    def probes(self) -> Probes:
        """The channels of ``config.output``: contact force per wheel, the ``n_pads``
        railpads nearest ``monitor_x`` and the rail displacement and acceleration at the
        mid-span there, on every rail, and the vehicle's reported bodies."""
        tr = self.track
        n = self.n_dofs
        channels: list[Channel] = []
        # per group of channels, their rows of (Pu, Pv, Pa): values = Pu u + Pv v + Pa a
        blocks: list[tuple[sp.csr_matrix, ...]] = []
        empty = sp.csr_matrix((1, n))
        wheel_load = 0.0
        n_contact = 0
        if self.vehicle is not None:
            v = self.vehicle
            wheel_load = float(v.static_wheel_loads.mean())
            channels += [
                Channel(Quantity.CONTACT_FORCE, f"wheel_{name}", f"w{name}", static=float(f0))
                for name, f0 in zip(v.wheel_names, v.static_wheel_loads, strict=True)
            ]
            n_contact = v.n_wheels
        elif self.loads:
            wheel_load = self.loads[0].force
        multi = len(tr.rails) > 1

        def select(state: int, dof: int, channel: Channel) -> None:
            e = sp.csr_matrix(([1.0], ([0], [dof])), shape=(1, n))
            blocks.append(tuple(e if i == state else empty for i in range(3)))
            channels.append(channel)

        for r, pads in enumerate(tr.pads):
            sl = self.monitored_sleepers(r)
            Pu, Pv = pads.operators(sl, n)
            blocks.append((Pu, Pv, sp.csr_matrix((sl.size, n))))
            for s in sl:
                at = f"{pads.x[s]:.2f}m"
                static = self.static_pad_force(r, int(s), wheel_load) if wheel_load else None
                channels.append(
                    Channel(
                        Quantity.PAD_FORCE,
                        f"{pads.rail}_sleeper_at_{at}" if multi else f"sleeper_at_{at}",
                        f"{pads.rail}_at_{at}" if multi else f"at_{at}",
                        static=static,
                        x=float(pads.x[s]),
                    )
                )
        x_rail = tr.pads[0].midspan(self._monitor_x)
        for rl in tr.rails:
            d = int(rl.v_dofs[rl.node_at(x_rail)])
            tag = rl.name if multi else ""
            select(2, d, Channel(Quantity.RAIL_ACCELERATION, tag, tag, x=x_rail))
            select(0, d, Channel(Quantity.RAIL_DISPLACEMENT, tag, tag, x=x_rail))
        if self.vehicle is not None:
            for body, d in self.vehicle.bodies.items():
                select(0, d, Channel(Quantity.BODY_DISPLACEMENT, body, body))
                select(2, d, Channel(Quantity.BODY_ACCELERATION, body, body))
            for body, d in self.vehicle.rolls.items():
                select(0, d, Channel(Quantity.BODY_ROLL, body, body))
        Pu, Pv, Pa = (sp.vstack([b[i] for b in blocks]).tocsr() for i in range(3))
        return Probes(tuple(channels), n_contact, Pu, Pv, Pa)

    def check_monitored(self) -> None:
        """Raise :class:`ConfigError` unless every wheel passes the monitored railpads
        between the lead-in and the end of the run."""
        if self.coupling is None or self.speed == 0.0 or self.config.output.n_pads == 0:
            return
        x = self.track.pads[0].x[self.monitored_sleepers(0)]
        x0 = self.coupling.x0
        lead = self.config.output.lead_in * self.speed
        first = x0.max() + lead
        last = x0.min() + self.speed * self.n_steps * self.config.simulation.dt
        if x.min() < first or x.max() > last:
            raise ConfigError(
                f"key 'output.monitor_x': the monitored railpads at {x.min():.2f}-{x.max():.2f} m "
                f"are not passed by every wheel between the lead-in and the end of the run "
                f"(front wheel at {first:.2f} m after output.lead_in, rear wheel ends at "
                f"{last:.2f} m); move monitor_x into [{first:.2f}, {last:.2f}] m, or shorten "
                f"output.lead_in or simulation.end_margin"
            )


def vehicle_travel(config: RunConfig, wheel_x: np.ndarray) -> tuple[np.ndarray, float]:
    """Initial wheel positions (m, same order as ``wheel_x``) and travel distance (m).

    The rear wheel starts ``end_margin`` from the rail's start; the front wheel
    stops ``end_margin`` before the rail's end.
    """
    rel = np.asarray(wheel_x, dtype=float)
    span = rel.max() - rel.min()
    margin = config.simulation.end_margin
    _check_step_back(config, margin)
    length = track_length(config)
    travel = length - 2 * margin - span
    if travel <= 0:
        raise ConfigError(
            f"key 'track.length': {length} m leaves no travel for a "
            f"{span:.3f} m wheel base with end_margin {margin} m on both sides"
        )
    return margin + (rel - rel.min()), travel


def _check_step_back(config: RunConfig, x_rear: float) -> None:
    """The moving start evaluates the static state one step back (``-V dt``): the rear
    wheel must start at least that far along the rail."""
    sim = config.simulation
    back = config.speed * sim.dt
    if sim.start is StartState.MOVING and x_rear < back:
        raise ConfigError(
            f"key 'simulation.end_margin': the rearmost wheel or load starts {x_rear:g} m from "
            f'the rail\'s start; the moving start (simulation.start = "moving") needs at '
            f"least one step, V dt = {back:.4g} m"
        )


def track_length(config: RunConfig) -> float:
    """Length (m) of ``config``'s track: ``track.length``, or the model's own (90 m on
    the 2D track, the mesh preset's on the 3D one)."""
    if config.track_kind is ModelKind.TWO_D:
        return track2d_length(config.track)
    return config.track3d.track_length(config.track)


def _profile(config: RunConfig) -> Profile:
    try:
        return profile_from_name(config.irregularity, length=track_length(config), seed=config.seed)
    except IrregularityError as exc:
        raise ConfigError(f"key 'irregularity': {exc}") from exc


def system_key(config: RunConfig) -> tuple:
    """What the assembled ``M, C, K`` of ``config``'s model depend on.

    The models and parameter sets of the track and the vehicle, not the speed,
    the irregularity, the contact law, the time step or the outputs.
    Configurations with one key share one system (:func:`build_models`).
    """
    return (
        config.track_kind,
        config.vehicle_kind,
        config.vehicle,
        config.track,
        config.rail,
        config.track2d,
        config.track3d,
    )


@dataclass(eq=False)
class _Structure:
    """The parts of a model that :func:`system_key` determines, shareable."""

    dofmap: DofMap
    track: Track
    n_track: int
    vehicle: VehicleParts | None
    system: AssembledSystem
    statics: StaticCache = field(default_factory=StaticCache)


def _structure(config: RunConfig, with_vehicle: bool) -> _Structure:
    dm = DofMap()
    track = build_track(config, dm)
    n_track = dm.ndofs
    rail_names = tuple(r.name for r in track.rails)
    vehicle_model: Vehicle = (
        EighthCarVehicle(config.vehicle)
        if config.vehicle_kind is ModelKind.TWO_D
        else RigidVehicle(config.vehicle)
    )
    vehicle = vehicle_model.add_to(dm, rail_names) if with_vehicle else None
    parts = list(track.parts) + ([] if vehicle is None else vehicle.parts)
    return _Structure(dm, track, n_track, vehicle, assemble(dm.ndofs, parts, track.ties))


def build_models(configs: Sequence[RunConfig]) -> list[CoupledModel]:
    """The coupled models of several configurations, one system per :func:`system_key`.

    Models with one key share their DOF map, track, vehicle parts and assembled
    ``M, C, K`` (and their static solves, :class:`StaticCache`), so that a batch
    (:func:`railvti.analysis.transient.simulate_many`) builds and factorises its
    track once; each has its own coupling, profile, speed and steps.

    Parameters
    ----------
    configs : sequence of RunConfig

    Returns
    -------
    list of CoupledModel, in the order of ``configs``
    """
    shared: dict[tuple, _Structure] = {}
    models = []
    for config in configs:
        key = system_key(config)
        if key not in shared:
            shared[key] = _structure(config, with_vehicle=True)
        models.append(_couple(config, shared[key], None))
    return models


def build_model(
    config: RunConfig, *, profile: Profile | None = None, loads: tuple[MovingLoad, ...] = ()
) -> CoupledModel:
    """Assemble the coupled model of ``config``, vehicle at its start position.

    Parameters
    ----------
    config : RunConfig
    profile : Profile, optional
        Irregularity (default: ``config.irregularity`` generated for the track).
    loads : tuple of MovingLoad, optional
        Run these loads at ``config.speed`` instead of the vehicle, from their
        ``x0`` until the leading one is ``simulation.end_margin`` from the rail's end.
    """
    return _couple(config, _structure(config, with_vehicle=not loads), profile, loads)


def _couple(
    config: RunConfig, st: _Structure, profile: Profile | None, loads: tuple[MovingLoad, ...] = ()
) -> CoupledModel:
    """The model of ``config`` on the structure ``st``: its loads or its vehicle's
    coupling, profile and steps."""
    dm, track, n_track, vehicle, system = st.dofmap, st.track, st.n_track, st.vehicle, st.system
    dt = config.simulation.dt
    if vehicle is None:
        # the loads run from their x0 until the leading one is end_margin from the rail's end
        x0 = np.array([ld.x0 for ld in loads])
        _check_step_back(config, x0.min())
        travel = track_length(config) - config.simulation.end_margin - x0.max()
        if travel <= 0:
            raise ConfigError(
                f"key 'simulation.end_margin': loads starting at up to "
                f"{x0.max():.2f} m have no travel left on a "
                f"{track_length(config):g} m track"
            )
        n_steps = int(np.ceil(travel / (config.speed * dt)))
        return CoupledModel(
            config,
            dm,
            track,
            system,
            n_track,
            np.zeros(dm.ndofs),
            loads=tuple(loads),
            speed=config.speed,
            n_steps=n_steps,
            statics=st.statics,
        )
    gravity = vehicle.gravity(dm.ndofs)
    profile = _profile(config) if profile is None else profile
    x0, travel = vehicle_travel(config, vehicle.wheel_x)
    F0 = float(vehicle.static_wheel_loads.mean())
    C_H = hertz_coefficient(config.hertz)
    law: HertzLaw | LinearHertzLaw
    if config.simulation.contact is ContactModel.HERTZ:
        law = HertzLaw(C_H, nominal_load=F0)
    else:
        law = LinearHertzLaw.about(C_H, F0)
    # one callable per rail (the coupling evaluates a rail's wheels in one call): one
    # rail runs on the vertical profile; two on it plus and minus half the cross-level
    surfaces = (profile.vertical,) if len(track.rails) == 1 else (profile.left, profile.right)
    wr = vehicle.wheel_rail
    coupling = WheelRailCoupling(
        rails=tuple(track.rails[r] for r in wr),
        wheel_dofs=vehicle.wheel_dofs,
        wheel_coeffs=vehicle.wheel_coeffs,
        x0=x0,
        speed=config.speed,
        irregularity=tuple(surfaces[r] for r in wr),
        law=law,
    )
    n_steps = int(np.ceil(travel / (config.speed * dt)))
    log.info(
        "coupled model: %d DOFs (%d track), %d wheels, %d steps",
        dm.ndofs,
        n_track,
        vehicle.n_wheels,
        n_steps,
    )
    model = CoupledModel(
        config,
        dm,
        track,
        system,
        n_track,
        gravity,
        vehicle,
        coupling,
        profile,
        speed=config.speed,
        n_steps=n_steps,
        statics=st.statics,
    )
    model.check_monitored()
    return model
