"""The one transient driver: ``railvti.run(config) -> Result`` for any coupled model.

A run is a pure function of its :class:`~railvti.config.RunConfig`:
:func:`run` builds the coupled model (:func:`railvti.model.build_model`) and
:func:`simulate` integrates it. :func:`simulate` asks the model only for what
every model has: its matrices ``M, C, K``, its load ``f(t)``, its nonlinear
point coupling (the wheel-rail contacts, if any), its output probes (named
channels, linear in the state) and its VTK frames. It

1. solves the static equilibrium under the load at ``t = 0`` (with the contacts,
   on the irregular rail) and starts from the quasi-static moving state there
   (:func:`moving_start`);
2. factorises the HHT-alpha effective matrix once (:class:`railvti.fem.hht.HHT`;
   Newton on the contact forces inside each step);
3. records every channel at every step and, given an output folder, streams
   them to ``<out>/probes.npy`` (a memory-mapped ``(steps + 1, channels)``
   array, the columns of ``history.csv`` without time, position and the
   band-limited accelerations) and VTK frames of the track to
   ``<out>/track.pvd`` every ``output.vtk_every`` steps as it goes (nothing of
   the full field is held in memory);
4. returns a :class:`~railvti.results.Result` with the named channels.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from railvti.fem.errors import ConvergenceError
from railvti.fem.hht import HHT, HHTParameters

from ..config import RunConfig, StartState, plausibility_warnings
from ..errors import ConfigError, SimulationError
from ..model import CoupledModel, build_model
from ..results import Result

__all__ = ["run", "simulate", "simulate_many", "moving_start", "integration_key"]

log = logging.getLogger(__name__)


def run(config: RunConfig | None = None, *, out: str | Path | None = None,
        progress: bool = False) -> Result:  # fmt: skip
    """Simulate one vehicle passage.

    Parameters
    ----------
    config : RunConfig, optional
        The run (default: the paper's 2D case at 300 km/h on profile D11);
        ``model = "3d"``: the 27-DOF vehicle on the 3D track.
    out : path, optional
        Folder for the files written during the run (``probes.npy``, VTK frames
        with ``output.vtk_every``); required when frames are asked for.
    progress : bool
        Show a tqdm progress bar on stderr for runs longer than a second.

    Returns
    -------
    Result
    """
    config = RunConfig() if config is None else config
    return simulate(build_model(config), out=out, progress=progress)


def simulate(model: CoupledModel, *, out: str | Path | None = None,
             progress: bool = False) -> Result:  # fmt: skip
    """Integrate a coupled model from static equilibrium over ``model.n_steps`` steps.

    Parameters
    ----------
    model : CoupledModel
        Any track with a vehicle or with moving loads
        (:func:`railvti.model.build_model`).
    out : path, optional
        Folder of the files written while the run goes: ``probes.npy`` and, with
        ``model.config.output.vtk_every > 0``, the VTK frames.
    progress : bool
        tqdm progress bar on stderr.

    Notes
    -----
    Once the static start is computed, the run drops the factors the model keeps
    (:meth:`~railvti.model.CoupledModel.release_factors`, for every model on the same
    system) to make room for the HHT factor; a later static call factorises again.
    """
    return simulate_many([model], outs=[out], progress=progress)[0]


def integration_key(config: RunConfig) -> tuple:
    """What cases in one batch must share besides the system: dt, HHT alpha, Newton tolerance."""
    sim = config.simulation
    return sim.dt, sim.hht_alpha, sim.newton_tol


def simulate_many(models: Sequence[CoupledModel], *,
                  outs: Sequence[str | Path | None] | None = None,
                  progress: bool = False) -> list[Result]:  # fmt: skip
    """Integrate models that share one system in lockstep: one factor, one multi-RHS
    solve per step, one cache of ``A^{-1}`` columns.

    The models (:func:`railvti.model.build_models`) must share their assembled
    system (one :func:`~railvti.model.system_key`) and the time step, ``hht_alpha``
    and Newton tolerance; they may differ in speed, profile, contact law and
    outputs. Each keeps its own static start, contacts and outputs, and a model
    with fewer steps leaves the batch when it ends. The results equal
    :func:`simulate` of each model alone to round-off.

    Parameters
    ----------
    models : sequence of CoupledModel
    outs : sequence of path or None, optional
        Each model's output folder (as ``out`` of :func:`simulate`).
    progress : bool
        tqdm progress bar on stderr.

    Returns
    -------
    list of Result, in the order of ``models``. With more than one model, the
    timings and solve counts in each result's ``extra`` (``factor_time_s``,
    ``n_solves``, ``solves_per_step``, ``stepping_s``, ``solve_ratio``) are the
    batch's, and ``batch_size`` says how many cases shared them.

    Notes
    -----
    As :func:`simulate`, the run drops the factors the models keep once their
    static starts are computed.
    """
    models = list(models)
    if not models:
        return []
    outs = [None] * len(models) if outs is None else list(outs)
    if len(outs) != len(models):
        raise ConfigError(f"simulate_many: {len(models)} models and {len(outs)} output "
                          "folders; give one folder (or None) per model")  # fmt: skip
    for m, o in zip(models, outs):
        if m.config.output.vtk_every and o is None:
            raise ConfigError("key 'output.vtk_every': VTK frames need an output folder "
                              "(run(config, out=...) or --out)")  # fmt: skip
    folders = [Path(o).resolve() for o in outs if o is not None]
    if len(set(folders)) != len(folders):
        raise ConfigError("simulate_many: two cases share an output folder; give each "
                          "its own")  # fmt: skip
    first = models[0]
    for m in models[1:]:
        if m.system is not first.system:
            raise ConfigError("simulate_many: the models do not share one system; build "
                              "them with build_models from configurations whose track "
                              "and vehicle agree (railvti.model.system_key)")  # fmt: skip
        if integration_key(m.config) != integration_key(first.config):
            raise ConfigError(
                "simulate_many: keys 'simulation.dt', 'simulation.hht_alpha' and "
                "'simulation.newton_tol' must agree in a batch, got "
                f"{integration_key(first.config)} and {integration_key(m.config)}")
    for w in dict.fromkeys(w for m in models for w in plausibility_warnings(m.config)):
        log.warning(w)
    # the probes' static references use the track's factor, the starts the static
    # solver's: one after the other, so that no two large factors live at once
    cases = [_Case(m, o) for m, o in zip(models, outs)]
    first.system.derived.pop("track_factor", None)
    for c in cases:
        c.start()
    for m in models:
        m.release_factors()
    sim = first.config.simulation
    t_start = time.perf_counter()
    coupled = any(m.coupling is not None for m in models)
    integ = HHT(first.M, first.C, first.K, sim.dt, HHTParameters(sim.hht_alpha),
                newton_tol=sim.newton_tol,
                mirror=first.mirror() if coupled else None)  # fmt: skip
    states = [integ.initial_state(c.u0, c.v0, c.a0, load=c.model.load,
                                  coupling=c.model.coupling) for c in cases]  # fmt: skip
    for m, c, st in zip(models, cases, states):
        _guard(m, 0, st, c.u0)  # the static start: step 0
        c.record(0, st)
    from threadpoolctl import threadpool_limits
    from tqdm import tqdm

    n_max = max(m.n_steps for m in models)
    desc = (f"{first.config.model.value} {first.config.speed_kmh:g} km/h" if len(models) == 1
            else f"{len(models)} cases")  # fmt: skip
    # One BLAS thread while stepping: measured on the 3D coarse track, two threads
    # made the step's single-RHS solve 5x slower (the BLAS threads of the other
    # dense products spin against the triangular solve) and no column batch faster.
    with threadpool_limits(limits=1, user_api="blas"), \
            tqdm(total=n_max, disable=not progress, delay=1.0, unit="step",
                 desc=desc) as bar:  # fmt: skip
        # the yardstick of a step's cost: one triangular solve of the same factor, with
        # the same threads as the steps; the best of three before and three after the
        # steps (the first after a factorisation also sets up workspace, and a shared
        # machine's noise only ever slows a solve down)
        one_solve = _best_solve_time(integ.factor, cases[0].u0)
        t_steps = time.perf_counter()
        active = list(range(len(cases)))
        for i in range(1, n_max + 1):
            for j in [j for j in active if models[j].n_steps < i]:
                if models[j].coupling is not None:
                    integ.release(models[j].coupling)
                active.remove(j)
            try:
                new = integ.step_many([states[j] for j in active],
                                      [models[j].load for j in active],
                                      [models[j].coupling for j in active])  # fmt: skip
            except ConvergenceError as exc:
                if len(active) == 1:
                    raise
                c = models[active[getattr(exc, "system", 0)]].config
                raise ConvergenceError(f"case {c.speed_kmh:g} km/h, {c.irregularity}: "
                                       f"{exc}") from exc  # fmt: skip
            for j, st in zip(active, new):
                _guard(models[j], i, st, cases[j].u0)
                states[j] = st
                cases[j].record(i, st)
            bar.update()
        stepping = time.perf_counter() - t_steps
        one_solve = min(one_solve, _best_solve_time(integ.factor, cases[0].u0))
    runtime = time.perf_counter() - t_start
    batch = {
        "factor_time_s": integ.factor.factor_time,
        "solve_time_s": integ.factor.solve_time,
        "n_solves": integ.factor.n_solves,
        "mirrored_columns": integ.cache.mirrored if integ.cache is not None else 0,
        "solves_per_step": integ.factor.n_solves / max(n_max, 1),
        "one_solve_s": one_solve,
        "stepping_s": stepping,
        # mean wall time of a whole step of the batch (the factorisation before them
        # left out) over that of one solve (1 is the floor for one case)
        "solve_ratio": stepping / max(n_max, 1) / one_solve,
        "batch_size": len(models),
    }
    log.info("%s: %d DOFs, %d steps in %.2f s", desc, first.n_dofs, n_max, runtime)
    return [c.result(batch, runtime) for c in cases]


class _Case:
    """One model of a :func:`simulate_many` batch: its start, its records and files."""

    def __init__(self, model: CoupledModel, out: str | Path | None):
        self.model, self.out = model, out
        self.every = model.config.output.vtk_every
        self.probes = model.probes()

    def start(self) -> None:
        """The static start, the arrays and files of the records."""
        model, out = self.model, self.out
        sim = model.config.simulation
        self.u0 = model.static(0.0)
        if sim.start is StartState.MOVING:
            self.v0, self.a0 = moving_start(model, self.u0, sim.dt)
        else:
            self.v0, self.a0 = np.zeros(model.n_dofs), np.zeros(model.n_dofs)
        n = model.n_steps + 1
        if out is None:
            self.data = np.empty((n, len(self.probes.channels)))
        else:  # the channels go to disk as the run goes: <out>/probes.npy, one row per step
            Path(out).mkdir(parents=True, exist_ok=True)
            self.data = np.lib.format.open_memmap(Path(out) / "probes.npy", mode="w+",
                                                  shape=(n, len(self.probes.channels)))  # fmt: skip
        self.iters = np.zeros(n, dtype=np.int64)
        self.frames = _FrameWriter(model, Path(out)) if self.every else None

    def record(self, i: int, st) -> None:
        self.data[i] = self.probes(st)
        self.iters[i] = st.newton_iterations
        if self.frames is not None and i % self.every == 0:
            self.frames.write(st)

    def result(self, batch: dict, runtime: float) -> Result:
        model, data, out = self.model, self.data, self.out
        config = model.config
        sim, opts = config.simulation, config.output
        files = self.frames.close() if self.frames is not None else []
        if out is not None:
            data.flush()
            files.append(Path(out) / "probes.npy")
        n = model.n_steps + 1
        t = sim.dt * np.arange(n)
        stats_start = min(int(np.ceil(opts.lead_in / sim.dt - 1e-9)), n - 1)
        # counted after the lead-in, as every statistic
        in_contact = data[stats_start:, :self.probes.n_contact] > 0
        losses = np.sum(in_contact[:-1] & ~in_contact[1:], axis=0)
        extra = dict(batch)
        extra.update({
            "warnings": plausibility_warnings(config),
            "newton_iterations_mean": float(self.iters[1:].mean()) if n > 1 else 0.0,
            "speed_kmh": config.speed_kmh,
            "irregularity": config.irregularity,
        })
        return Result(
            config=config.to_mapping(),
            time=t,
            position=model.positions(t),
            channels=self.probes.channels,
            data=data,
            contact_losses=losses,
            dofs=model.n_dofs,
            steps=model.n_steps,
            runtime_s=runtime,
            extra=extra,
            acceleration_band_hz=opts.acceleration_band_hz,
            stats_start=stats_start,
            files=files,
        )


#: largest displacement (m) a run may reach: the track's static deflection, and every
#: DOF's motion from the static start (the vehicle's DOFs count from unloaded springs,
#: so its static sag is not limited). Rail deflections are millimetres; 1 m is far
#: beyond the linear model's range, so a diverging run stops at once.
MAX_DISPLACEMENT_M = 1.0


def _guard(model: CoupledModel, i: int, st, u0: np.ndarray) -> None:
    """Stop a run whose state is not finite or moves beyond :data:`MAX_DISPLACEMENT_M`
    (step 0: the track's static deflection), saying where."""
    u = st.u[:model.n_track] if i == 0 else st.u - u0
    peak = float(np.max(np.abs(u)))
    if peak <= MAX_DISPLACEMENT_M:  # False for NaN too
        return
    c = model.config
    t = i * c.simulation.dt
    x = float(model.positions(np.array([t]))[0])
    case = f"case {c.speed_kmh:g} km/h, {c.irregularity}"
    if not np.isfinite(peak):
        what, hint = "a non-finite state", "simulation.dt and the stiffnesses"
    elif i == 0:
        what = f"a static deflection of the track of {peak:.3g} m (> {MAX_DISPLACEMENT_M:g} m)"
        hint = "the track's stiffnesses (pads, ballast, subgrade) and the vehicle's weight"
    else:
        what = f"a motion of {peak:.3g} m from the static start (> {MAX_DISPLACEMENT_M:g} m)"
        hint = "simulation.dt and the stiffnesses of the track and the vehicle"
    raise SimulationError(f"{case}: {what} at step {i} (t = {t:.4g} s, leading wheel at "
                          f"x = {x:.2f} m); check {hint}")


def _best_solve_time(factor, b: np.ndarray, repeat: int = 3) -> float:
    """Shortest wall time (s) of ``repeat`` solves of ``factor`` with ``b``."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        factor.solve(b)
        best = min(best, time.perf_counter() - t0)
    return best


def moving_start(model: CoupledModel, u0: np.ndarray, dt: float) -> tuple[np.ndarray,
                                                                          np.ndarray]:  # fmt: skip
    """Velocity and acceleration of the quasi-static moving state at ``t = 0``.

    Released from rest, a static equilibrium rings: the deflection basin under
    the wheels must start moving at the speed ``V``, and a wheel on an
    irregular rail must rise at ``V dz/dx`` at once (a jump of 34 kN in the
    first step of the paper's D11 case). The static solutions at ``-dt`` and
    ``+dt`` give the moving state's ``v0 = (u(+dt) - u(-dt)) / 2 dt`` and
    ``a0 = (u(+dt) - 2 u(0) + u(-dt)) / dt^2`` for the track and the wheels.
    The vehicle's sprung bodies start at rest: their quasi-static motion
    (following the profile) is not their dynamic state above a suspension.

    Parameters
    ----------
    model : CoupledModel
    u0 : ndarray, shape (n,)
        Static equilibrium at ``t = 0``.
    dt : float
        Time step (s).

    Returns
    -------
    v0, a0 : ndarray, shape (n,)
    """
    n = model.n_dofs
    if model.speed == 0.0:
        return np.zeros(n), np.zeros(n)
    um, up = (model.static(t) for t in (-dt, dt))
    v0 = (up - um) / (2.0 * dt)
    a0 = (up - 2.0 * u0 + um) / (dt * dt)
    sprung = model.sprung_dofs
    v0[sprung] = 0.0
    a0[sprung] = 0.0
    return v0, a0


class _FrameWriter:
    """Streams ParaView ``.pvd`` series, one ``.vtu`` per frame: the track
    (``track.pvd``) and, when the vehicle draws its bodies, ``vehicle.pvd`` (the
    bodies as boxes, moving along the track: displacement = travel + rigid motion)."""

    def __init__(self, model: CoupledModel, out: Path):
        from railvti.mesh.vtkio import PVDWriter

        self.spec = model.track.frames()
        self.paths = [out / "track.pvd"]
        self.writers = [PVDWriter(self.paths[0], self.spec.points, self.spec.cells,
                                  self.spec.cell_data)]  # fmt: skip
        self.boxes = None if model.vehicle is None else model.vehicle.boxes
        if self.boxes is not None:
            c = model.coupling
            centre0 = float(np.mean(c.x0 - model.vehicle.wheel_x))  # the car centre at t = 0
            points = self.boxes.points + np.array([centre0, 0.0, 0.0])
            self.speed = c.speed
            self.paths.append(out / "vehicle.pvd")
            self.writers.append(PVDWriter(self.paths[1], points, [("hexahedron",
                                                                    self.boxes.cells)],
                                          {"body_id": [np.arange(len(self.boxes.names))]}))

    def write(self, state) -> None:
        u, v = state.u, state.v
        cell = self.spec.cell_fields(u) if self.spec.cell_fields is not None else None
        self.writers[0].write(state.t, point_data=self.spec.fields(u, v), cell_data=cell)
        if self.boxes is not None:
            d = self.boxes.displacement(u)
            d[:, 0] += self.speed * state.t
            self.writers[1].write(state.t, point_data={"displacement_m": d})

    def close(self) -> list[Path]:
        """The files written, and ``passage.png``: the last frame of every series,
        rendered off screen (when a vehicle is drawn, and pyvista is installed)."""
        files = [p for w, path in zip(self.writers, self.paths, strict=True)
                 for p in [path] + [path.parent / name for _, name in w.steps]]
        if self.boxes is not None and self.writers[0].steps:
            import importlib.util

            if importlib.util.find_spec("pyvista") is None:  # the optional 'viz' extra
                log.info("pyvista is not installed: no passage.png")
                return files
            from railvti.mesh.vtkio import render_frames_png

            last = [path.parent / w.steps[-1][1] for w, path in zip(self.writers, self.paths,
                                                                     strict=True)]  # fmt: skip
            files.append(render_frames_png(last, self.paths[0].parent / "passage.png"))
        return files
