"""Vehicle-track runs: ``railvti.run(config) -> Result``.

A run is a pure function of its :class:`~railvti.config.RunConfig`: the model
is assembled, put in static equilibrium under the vehicle's weight, and
integrated with HHT-alpha while the vehicle travels from its start to its end
position (one factorisation per run; Newton on the contact forces inside each
step).
"""

from __future__ import annotations

import logging
import time

import numpy as np

from railvti.fem.hht import HHT, HHTParameters
from railvti.fem.solvers import factorize
from railvti.fem.static import solve_static
from railvti.results import Result

from ..config import ModelKind, RunConfig
from ..errors import ConfigError
from ..model2d import Model2D, build_model2d

__all__ = ["run", "run2d", "static_pad_force"]

log = logging.getLogger(__name__)


def run(config: RunConfig | None = None, *, progress: bool = False) -> Result:
    """Simulate one vehicle passage.

    Parameters
    ----------
    config : RunConfig, optional
        The run (default: the paper's 2D case at 300 km/h on profile D11).
    progress : bool
        Show a tqdm progress bar on stderr for runs longer than a second.

    Returns
    -------
    Result
    """
    config = RunConfig() if config is None else config
    if config.model is ModelKind.TWO_D:
        return run2d(config, progress=progress)
    raise ConfigError(
        "key 'model': the 3D vehicle-track time integration is not available yet; "
        "use model = \"2d\" (3D static and receptance: `railvti static/receptance --model 3d`)"
    )


def static_pad_force(model: Model2D, sleeper: int) -> float:
    """Pad force (N) under ``sleeper`` when the static wheel load stands on it alone."""
    nt = model.vehicle.offset  # the vehicle block comes last
    K = model.K[:nt, :nt]
    f = np.zeros(nt)
    node = model.track.sleeper_node[sleeper]
    f[model.track.rail.dof(node, "v")] = -model.static_wheel_load
    u = factorize(K).solve(f)
    return float(model.track.pad_forces(u, np.zeros_like(u), [sleeper])[0])


def run2d(config: RunConfig, *, progress: bool = False, model: Model2D | None = None) -> Result:
    """2D run (see :func:`run`); ``model`` may be passed to reuse an assembled one."""
    m = build_model2d(config) if model is None else model
    sim = config.simulation
    tr = m.track
    x_mon = 0.5 * config.track.length if config.output.monitor_x is None else (
        config.output.monitor_x
    )
    centre = tr.nearest_sleeper(x_mon)
    half = config.output.n_pads // 2
    pads = np.arange(centre - half, centre - half + config.output.n_pads)
    pads = pads[(pads >= 0) & (pads < tr.sleeper.n)]
    rail_x = tr.midspan_x(x_mon)
    rail_dof = tr.rail.dof(tr.node_at(rail_x), "v")
    bogie_dof = m.vehicle.dof(0, "bogie")

    static = solve_static(m.K, m.gravity, m.coupling)
    t_start = time.perf_counter()
    integ = HHT(m.M, m.C, m.K, sim.dt, HHTParameters(sim.hht_alpha), m.coupling,
                newton_tol=sim.newton_tol)
    s = integ.initial_state(static.u, a0=np.zeros(m.ndofs), load=m.gravity)

    n = m.n_steps + 1
    nw = m.coupling.n_wheels
    F = np.empty((n, nw))
    P = np.empty((n, pads.size))
    acc = np.empty(n)
    bd = np.empty(n)
    ba = np.empty(n)
    iters = np.zeros(n, dtype=np.int64)

    every = config.output.vtk_every
    n_track = m.vehicle.offset  # the track's DOFs come first
    snaps: list[tuple[float, np.ndarray]] = []

    def record(i, st):
        if every and i % every == 0:
            snaps.append((st.t, st.u[:n_track].copy()))
        F[i] = st.coupling_force
        P[i] = tr.pad_forces(st.u, st.v, pads)
        acc[i] = st.a[rail_dof]
        bd[i] = st.u[bogie_dof]
        ba[i] = st.a[bogie_dof]
        iters[i] = st.newton_iterations

    record(0, s)
    from tqdm import tqdm

    with tqdm(total=m.n_steps, disable=not progress, delay=1.0, unit="step",
              desc=f"2D {config.speed_kmh:g} km/h") as bar:
        for i in range(1, n):
            s = integ.step(s, m.gravity)
            record(i, s)
            bar.update()
    runtime = time.perf_counter() - t_start
    t = sim.dt * np.arange(n)
    in_contact = F > 0
    losses = np.sum(in_contact[:-1] & ~in_contact[1:], axis=0)
    extra = {
        "factor_time_s": integ.factor.factor_time,
        "solve_time_s": integ.factor.solve_time,
        "n_solves": integ.factor.n_solves,
        "solves_per_step": integ.factor.n_solves / m.n_steps,
        "newton_iterations_mean": float(iters[1:].mean()),
        "speed_kmh": config.speed_kmh,
        "irregularity": config.irregularity,
    }
    log.info("2D run: %d DOFs, %d steps in %.2f s", m.ndofs, m.n_steps, runtime)
    return Result(
        config=config.to_mapping(),
        time=t,
        position=m.coupling.positions(t[:, None])[:, 0] if nw else t,
        contact_force=F,
        pad_force=P,
        pad_x=tr.sleeper_x[pads],
        rail_acceleration=acc,
        rail_x=rail_x,
        bogie_displacement=bd,
        bogie_acceleration=ba,
        static_wheel_load=float(static.coupling_force.mean()),
        static_pad_force=static_pad_force(m, centre),
        contact_losses=losses,
        dofs=m.ndofs,
        steps=m.n_steps,
        runtime_s=runtime,
        extra=extra,
        acceleration_band_hz=config.output.acceleration_band_hz,
        snapshots=_track_snapshots(tr, snaps) if snaps else None,
    )


def _track_snapshots(tr, snaps) -> dict:
    """Geometry and displacement history of the 2D track for VTK output."""
    nr, ns = tr.rail.n, tr.sleeper.n
    # drawn in the x-y plane: rail at y = 0, sleepers 0.2 m and ballast 0.6 m below
    points = np.zeros((nr + 2 * ns, 3))
    points[:nr, 0] = tr.x
    points[nr:nr + ns, 0] = tr.sleeper_x
    points[nr:nr + ns, 1] = -0.2
    points[nr + ns:, 0] = tr.sleeper_x
    points[nr + ns:, 1] = -0.6
    rail = np.stack([np.arange(nr - 1), np.arange(1, nr)], axis=1)
    pads = np.stack([tr.sleeper_node, nr + np.arange(ns)], axis=1)
    ballast = np.stack([nr + np.arange(ns), nr + ns + np.arange(ns)], axis=1)
    lines = np.concatenate([rail, pads, ballast])
    part = np.concatenate([np.zeros(len(rail)), np.ones(ns), 2 * np.ones(ns)]).astype(int)
    vdofs = np.concatenate([tr.rail.all("v"), tr.sleeper.all("v"), tr.ballast.all("v")])
    times = np.array([t for t, _ in snaps])
    disp = np.zeros((len(snaps), points.shape[0], 3))
    disp[:, :, 1] = np.array([u[vdofs] for _, u in snaps])
    return {"points": points, "lines": lines, "part": part, "time": times,
            "displacement": disp}
