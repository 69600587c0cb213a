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
4. with an output folder, writes a checkpoint (:mod:`railvti.checkpoint`) as
   :class:`~railvti.checkpoint.Checkpointing` says and on an interrupt, from which
   :func:`resume` continues bit for bit;
5. returns a :class:`~railvti.results.Result` with the named channels.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railvti.fem.errors import ConvergenceError
from railvti.fem.hht import HHT, HHTParameters, HHTState
from railvti.fem.kernels import max_abs_difference

from ..atomic import temporary_sibling
from ..checkpoint import (
    CHECKPOINT_FILE,
    Checkpoint,
    Checkpointing,
    config_differences,
    default_checkpointing,
    platform,
    read_checkpoint,
    write_checkpoint,
)
from ..config import RunConfig, StartState
from ..errors import CheckpointError, CheckpointMismatch, ConfigError, SimulationError
from ..model import CoupledModel, build_model
from ..provenance import code_version
from ..results import Result

__all__ = ["run", "simulate", "simulate_many", "resume", "moving_start", "integration_key"]

log = logging.getLogger(__name__)


def run(
    config: RunConfig | None = None,
    *,
    out: str | Path | None = None,
    progress: bool = False,
    checkpointing: Checkpointing | None = None,
) -> Result:
    """Simulate one vehicle passage.

    Parameters
    ----------
    config : RunConfig, optional
        The run (default: the paper's 2D case at 300 km/h on profile D11);
        ``model = "3d"``: the 27-DOF vehicle on the 3D track.
    out : path, optional
        Folder for the files written during the run (``probes.npy``, VTK frames
        with ``output.vtk_every``, ``checkpoint.npz``); required when frames are
        asked for.
    progress : bool
        Show a tqdm progress bar on stderr for runs longer than a second.
    checkpointing : Checkpointing, optional
        With ``out``: when to write ``<out>/checkpoint.npz`` (default:
        :func:`~railvti.checkpoint.default_checkpointing`); see :func:`simulate`.

    Returns
    -------
    Result
    """
    config = RunConfig() if config is None else config
    return simulate(build_model(config), out=out, progress=progress, checkpointing=checkpointing)


def simulate(
    model: CoupledModel,
    *,
    out: str | Path | None = None,
    progress: bool = False,
    checkpointing: Checkpointing | None = None,
) -> Result:
    """Integrate a coupled model from static equilibrium over ``model.n_steps`` steps.

    Parameters
    ----------
    model : CoupledModel
        Any track with a vehicle or with moving loads
        (:func:`railvti.model.build_model`).
    out : path, optional
        Folder of the files written while the run goes: ``probes.npy``, with
        ``model.config.output.vtk_every > 0`` the VTK frames, and the checkpoint.
    progress : bool
        tqdm progress bar on stderr.
    checkpointing : Checkpointing, optional
        With ``out``: when to write ``<out>/checkpoint.npz`` (default:
        :func:`~railvti.checkpoint.default_checkpointing`: every minute on the 3D
        track, and on an interrupt). A run that ends removes it (unless
        ``keep_final``); an interrupted one (Ctrl-C, SIGTERM) writes the last
        completed step's before it stops, and :func:`resume` goes on from there.
        Ignored without ``out``.

    Notes
    -----
    Once the static start is computed, the run drops the factors the model keeps
    (:meth:`~railvti.model.CoupledModel.release_factors`, for every model on the same
    system) to make room for the HHT factor; a later static call factorises again.
    """
    policy = None if out is None else (checkpointing or default_checkpointing(model.config))
    return _integrate([model], [out], progress, policy, None)[0]


def resume(
    folder: str | Path,
    *,
    config: RunConfig | None = None,
    progress: bool = False,
    checkpointing: Checkpointing | None = None,
) -> Result:
    """Continue an interrupted run from ``folder/checkpoint.npz``.

    The run ends as the uninterrupted one would have: its channels, statistics and
    files are equal bit for bit, but for the timings and solve counts (the columns
    of ``A^{-1}`` that the checkpoint does not hold are solved for again).

    Parameters
    ----------
    folder : path
        The interrupted run's output folder (``out`` of :func:`run`): it holds
        ``checkpoint.npz`` and ``probes.npy``.
    config : RunConfig, optional
        The configuration the caller means to resume; refused unless it is the
        checkpoint's (default: the checkpoint's).
    progress : bool
        tqdm progress bar on stderr.
    checkpointing : Checkpointing, optional
        As for :func:`simulate` (default: the stopped run's).

    Returns
    -------
    Result

    Raises
    ------
    CheckpointError
        No readable checkpoint; written by another code version; another
        configuration than ``config``; or ``probes.npy`` is missing or does not fit.
    """
    folder = Path(folder)
    ckpt = read_checkpoint(folder)
    where = folder / CHECKPOINT_FILE
    if ckpt.code_version != code_version():
        raise CheckpointError(
            f"{where}: written by railvti {ckpt.code_version}, this is "
            f"{code_version()}; a run resumes only with the code that "
            "started it: start it again"
        )
    if config is not None:
        diff = config_differences(config.to_mapping(), ckpt.config)
        if diff:
            raise CheckpointMismatch(
                f"{where}: the checkpoint is of another configuration "
                f"(keys {', '.join(diff)} differ); resume it without "
                "changing the configuration, or start afresh"
            )
    try:
        saved = RunConfig.from_mapping(ckpt.config)
    except ConfigError as exc:
        raise CheckpointError(f"{where}: invalid configuration ({exc})") from exc
    model = build_model(saved)
    if model.n_steps != ckpt.n_steps or model.n_dofs != ckpt.u0.size:
        raise CheckpointError(
            f"{where}: {ckpt.n_steps} steps of {ckpt.u0.size} DOFs, but its "
            f"configuration gives {model.n_steps} of {model.n_dofs}"
        )
    here = platform()
    if ckpt.platform != here:
        log.warning(
            "%s was written with %s, this process has %s: the resumed steps give the "
            "same answer, but not necessarily the same bits",
            where,
            ckpt.platform,
            here,
        )
    log.info("resuming %s at step %d of %d", folder, ckpt.step, ckpt.n_steps)
    return _integrate([model], [folder], progress, checkpointing or ckpt.policy, ckpt)[0]


def integration_key(config: RunConfig) -> tuple:
    """What cases in one batch must share besides the system: dt, HHT alpha, Newton tolerance."""
    sim = config.simulation
    return sim.dt, sim.hht_alpha, sim.newton_tol


def simulate_many(
    models: Sequence[CoupledModel],
    *,
    outs: Sequence[str | Path | None] | None = None,
    progress: bool = False,
) -> list[Result]:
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
    ``n_solves``, ``solves_per_step``, ``cache_fill_s``, ``stepping_s``,
    ``solve_ratio``) are the batch's, and ``batch_size`` says how many cases shared
    them. ``cache_fill_s`` is the wall time of the cache's warm-up before the first
    step (:meth:`~railvti.fem.hht.HHT.warm_cache`), which ``stepping_s``,
    ``solve_ratio`` and ``solves_per_step`` leave out as they leave out the
    factorisation; ``n_solves`` counts its columns.

    Notes
    -----
    As :func:`simulate`, the run drops the factors the models keep once their
    static starts are computed. A batch writes no checkpoint (a sweep resumes case
    by case).
    """
    return _integrate(list(models), outs, progress, None, None)


def _integrate(
    models: list[CoupledModel],
    outs: Sequence[str | Path | None] | None,
    progress: bool,
    policy: Checkpointing | None,
    restart: Checkpoint | None,
) -> list[Result]:
    """:func:`simulate_many`, and for one model with a folder its checkpoints
    (``policy``) and its continuation from ``restart``."""
    if not models:
        return []
    outs = _check_batch(models, outs, policy, restart)
    # the code that runs is the code at the start (a source edited meanwhile is not it)
    version = code_version() if policy is not None else ""
    cases = _start(models, outs, restart)
    t_start = time.perf_counter()
    integ = _integrator(models)
    states = _initial_states(integ, cases, restart)
    setup = _SetUp()
    saver = (
        None
        if policy is None
        else _Checkpointer(policy, cases[0], integ, restart, t_start, version, setup)
    )
    # the last completed step's arrays become the next step's, unless an interrupt
    # may write them as a checkpoint midway (periodic and final checkpoints are
    # written between steps)
    steps = _Lockstep(integ, cases, states, saver, setup, policy is None or not policy.on_interrupt)
    steps.run(1 if restart is None else restart.step + 1, progress)
    work = _work(integ, time.perf_counter() - t_start, steps.stepping_s, restart, setup)
    batch = _batch_statistics(integ, work, setup, steps.n_max, len(models))
    runtime = work["runtime_s"]
    log.info("%s: %d DOFs, %d steps in %.2f s", steps.desc, models[0].n_dofs, steps.n_max, runtime)
    return [c.result(batch, runtime) for c in cases]


def _check_batch(
    models: list[CoupledModel],
    outs: Sequence[str | Path | None] | None,
    policy: Checkpointing | None,
    restart: Checkpoint | None,
) -> list[str | Path | None]:
    """Each model's output folder (None without one), after checking that the models
    can run as one batch: one system and integration key, a folder per model where
    frames are asked for, no folder twice, checkpoints only for one run with a folder."""
    folders: list[str | Path | None] = [None] * len(models) if outs is None else list(outs)
    if len(folders) != len(models):
        raise ConfigError(
            f"simulate_many: {len(models)} models and {len(folders)} output "
            "folders; give one folder (or None) per model"
        )
    for m, o in zip(models, folders):
        if m.config.output.vtk_every and o is None:
            raise ConfigError(
                "key 'output.vtk_every': VTK frames need an output folder "
                "(run(config, out=...) or --out)"
            )
    resolved = [Path(o).resolve() for o in folders if o is not None]
    if len(set(resolved)) != len(resolved):
        raise ConfigError("simulate_many: two cases share an output folder; give each its own")
    first = models[0]
    for m in models[1:]:
        if m.system is not first.system:
            raise ConfigError(
                "simulate_many: the models do not share one system; build "
                "them with build_models from configurations whose track "
                "and vehicle agree (railvti.model.system_key)"
            )
        if integration_key(m.config) != integration_key(first.config):
            raise ConfigError(
                "simulate_many: keys 'simulation.dt', 'simulation.hht_alpha' and "
                "'simulation.newton_tol' must agree in a batch, got "
                f"{integration_key(first.config)} and {integration_key(m.config)}"
            )
    if (policy is not None or restart is not None) and (len(models) > 1 or folders[0] is None):
        raise ConfigError(
            "checkpoints are written and read for one run with an output folder, not for a batch"
        )
    return folders


def _start(
    models: list[CoupledModel], outs: list[str | Path | None], restart: Checkpoint | None
) -> list[_Case]:
    """The models' cases with their static starts (or ``restart``'s), their warnings
    logged once each; the models' static factors are freed for the HHT factor."""
    warnings = [m.warnings() for m in models]
    for w in dict.fromkeys(w for ws in warnings for w in ws):
        log.warning(w)
    # the probes' static references use the track's factor, the starts the static
    # solver's: one after the other, so that no two large factors live at once
    cases = [_Case(m, o, ws) for m, o, ws in zip(models, outs, warnings)]
    models[0].release_factors()
    for c in cases:
        c.start(restart)
    for m in models:
        m.release_factors()
    return cases


def _integrator(models: list[CoupledModel]) -> HHT:
    """The HHT integrator of the batch's one system, by mirror halves when the coupled
    system has a mirror (:meth:`~railvti.model.CoupledModel.mirror`)."""
    first = models[0]
    sim = first.config.simulation
    coupled = any(m.coupling is not None for m in models)
    return HHT(
        first.M,
        first.C,
        first.K,
        sim.dt,
        HHTParameters(sim.hht_alpha),
        newton_tol=sim.newton_tol,
        rayleigh=first.system.rayleigh,
        mirror=first.mirror() if coupled else None,
    )


def _initial_states(integ: HHT, cases: list[_Case], restart: Checkpoint | None) -> list[HHTState]:
    """Each case's state at step 0, checked and recorded; or ``restart``'s state, its
    coupling's own state put back."""
    if restart is not None:
        coupling = cases[0].model.coupling
        if coupling is not None:
            coupling.load_state_dict(restart.coupling)
        return [restart.state]
    states = [
        integ.initial_state(c.u0, c.v0, c.a0, load=c.model.load, coupling=c.model.coupling)
        for c in cases
    ]
    for c, st in zip(cases, states):
        _guard(c.model, 0, st, c.u0)  # the static start: step 0
        c.record(0, st)
    return states


@dataclass
class _SetUp:
    """Work before (and after) the steps, left out of their mean as the factorisation is.

    ``cache_fill_s`` and ``setup_solves`` (the cache's warm-up time and the solves
    outside the steps) are carried over a restart (:meth:`counters`);
    ``one_solve_s`` is this process's yardstick of a step's cost."""

    cache_fill_s: float = 0.0
    setup_solves: float = 0.0
    one_solve_s: float = np.inf

    def counters(self) -> dict[str, float]:
        """What a checkpoint carries of the set-up."""
        return {"cache_fill_s": self.cache_fill_s, "setup_solves": self.setup_solves}

    def warm_cache(self, integ: HHT, couplings: list, t: float) -> None:
        """The columns of the rail the train already covers, solved before the steps
        (:meth:`~railvti.fem.hht.HHT.warm_cache`), timed and counted."""
        t0, n0 = time.perf_counter(), integ.factor.n_solves
        integ.warm_cache(couplings, t)
        self.cache_fill_s = time.perf_counter() - t0
        self.setup_solves += integ.factor.n_solves - n0

    def yardstick(self, integ: HHT, b: np.ndarray) -> None:
        """The yardstick of a step's cost: one triangular solve of the same factor, with
        the same threads as the steps, the best of three, taken before and after the
        steps (the first after a factorisation also sets up workspace, and a shared
        machine's noise only ever slows a solve down)."""
        n0 = integ.factor.n_solves
        self.one_solve_s = min(self.one_solve_s, _best_solve_time(integ.factor, b))
        self.setup_solves += integ.factor.n_solves - n0


class _Lockstep:
    """The steps of a batch: every model's step in one :meth:`~railvti.fem.hht.HHT.step_many`
    (a model leaves the batch when it ends), each state checked, recorded and, for one
    run, check-pointed; the set-up's warm-up and yardstick around them."""

    def __init__(
        self,
        integ: HHT,
        cases: list[_Case],
        states: list[HHTState],
        saver: _Checkpointer | None,
        setup: _SetUp,
        overwrite: bool,
    ):
        self.integ, self.cases, self.states = integ, cases, states
        self.saver, self.setup, self.overwrite = saver, setup, overwrite
        self.models = [c.model for c in cases]
        self.n_max = max(m.n_steps for m in self.models)
        config = self.models[0].config
        self.desc = (
            f"{config.model.value} {config.speed_kmh:g} km/h"
            if len(cases) == 1
            else f"{len(cases)} cases"
        )
        self.active = list(range(len(cases)))
        self.stepping_s = 0.0

    def run(self, first_step: int, progress: bool) -> None:
        """Steps ``first_step`` to the last; the wall time of the steps in
        :attr:`stepping_s`. An interrupt (Ctrl-C, SIGTERM) writes the last completed
        step's checkpoint (when the policy says so) before it goes on up."""
        from threadpoolctl import threadpool_limits
        from tqdm import tqdm

        saver, setup, integ = self.saver, self.setup, self.integ
        # One BLAS thread while stepping: measured on the 3D coarse track, two threads
        # made the step's single-RHS solve 5x slower (the BLAS threads of the other
        # dense products spin against the triangular solve) and no column batch faster.
        with (
            threadpool_limits(limits=1, user_api="blas"),
            tqdm(
                total=self.n_max,
                initial=first_step - 1,
                disable=not progress,
                delay=1.0,
                unit="step",
                desc=self.desc,
            ) as bar,
        ):
            setup.warm_cache(integ, [m.coupling for m in self.models], self.states[0].t)
            setup.yardstick(integ, self.cases[0].u0)
            t_steps = time.perf_counter()
            try:
                for i in range(first_step, self.n_max + 1):
                    self._leave(i)
                    self._step(i)
                    if saver is not None:
                        saver.completed(i, self.states[0], t_steps)
                    bar.update()
                self.stepping_s = time.perf_counter() - t_steps
                if saver is not None:
                    saver.finished(t_steps)
                setup.yardstick(integ, self.cases[0].u0)
            except BaseException as exc:
                # an interrupt, not an error: the last completed step is a state to go
                # on from; after an error the last periodic checkpoint stays
                if saver is not None and not isinstance(exc, Exception):
                    saver.interrupted(t_steps)
                raise

    def _leave(self, i: int) -> None:
        """The models whose last step is before ``i`` leave the batch."""
        for j in [j for j in self.active if self.models[j].n_steps < i]:
            if (ended := self.models[j].coupling) is not None:
                self.integ.release(ended)
            self.active.remove(j)

    def _step(self, i: int) -> None:
        """Step ``i`` of the active models, checked and recorded; a Newton failure of a
        batch names its case."""
        active, models = self.active, self.models
        try:
            new = self.integ.step_many(
                [self.states[j] for j in active],
                [models[j].load for j in active],
                [models[j].coupling for j in active],
                overwrite=self.overwrite,
            )
        except ConvergenceError as exc:
            if len(active) == 1:
                raise
            failed = models[active[exc.system or 0]].config
            raise ConvergenceError(
                f"case {failed.speed_kmh:g} km/h, {failed.irregularity}: {exc}"
            ) from exc
        for j, st in zip(active, new):
            _guard(models[j], i, st, self.cases[j].u0)
            self.states[j] = st
            self.cases[j].record(i, st)


def _batch_statistics(
    integ: HHT, work: dict[str, float], setup: _SetUp, n_max: int, batch_size: int
) -> dict:
    """The timings and solve counts every result of the batch reports (:func:`simulate_many`)."""
    return {
        # CHOLMOD, or SuperLU where scikit-sparse is missing (fem.solvers)
        "solver": integ.factor.backend.value,
        "factor_time_s": integ.factor.factor_time,
        "solve_time_s": work["solve_time_s"],
        # a mirror factor counts a half's column as half a solve
        "n_solves": round(work["n_solves"]),
        "mirrored_columns": int(work["mirrored_columns"]),
        # the steps' solves (their own and their new columns), the set-up's left out
        "solves_per_step": (work["n_solves"] - work["setup_solves"]) / max(n_max, 1),
        "one_solve_s": setup.one_solve_s,
        "cache_fill_s": work["cache_fill_s"],
        "stepping_s": work["stepping_s"],
        # mean wall time of a whole step of the batch (the factorisation and the
        # cache's warm-up before them left out) over that of one solve (1 is the
        # floor for one case)
        "solve_ratio": work["stepping_s"] / max(n_max, 1) / setup.one_solve_s,
        "batch_size": batch_size,
    }


def _work(
    integ: HHT, runtime: float, stepping: float, restart: Checkpoint | None, setup: _SetUp
) -> dict[str, float]:
    """Wall times and solve counts of the run so far, the part before ``restart`` included
    (with :meth:`_SetUp.counters`: the cache's warm-up time and the solves outside the
    steps)."""
    prior = {} if restart is None else restart.counters
    now = {
        "runtime_s": runtime,
        "stepping_s": stepping,
        "n_solves": integ.factor.n_solves,
        "solve_time_s": integ.factor.solve_time,
        "mirrored_columns": integ.cache.mirrored if integ.cache is not None else 0,
        **setup.counters(),
    }
    return {k: float(v) + prior.get(k, 0.0) for k, v in now.items()}


class _Checkpointer:
    """Writes one run's checkpoints: when :class:`Checkpointing` says and on an interrupt."""

    def __init__(
        self,
        policy: Checkpointing,
        case: _Case,
        integ: HHT,
        restart: Checkpoint | None,
        t_start: float,
        version: str,
        setup: _SetUp,
    ):
        self.policy, self.case, self.integ = policy, case, integ
        if case.out is None:  # _integrate refuses checkpoints without an out
            raise ValueError("checkpoints need an output folder")
        self.out = Path(case.out)
        self.restart, self.t_start, self.version = restart, t_start, version
        self.setup = setup  # filled in before the steps
        self.last: tuple[int, HHTState, dict] | None = None
        # the step of the last attempt and when (the next is due from there), and the
        # step the checkpoint on disk holds
        self.written = (0 if restart is None else restart.step, time.perf_counter())
        self.saved: int | None = None if restart is None else restart.step
        self.platform = platform()

    def completed(self, i: int, state: HHTState, t_steps: float) -> None:
        """Step ``i`` is recorded: it is the one to go on from; write it if due."""
        c = self.case.model.coupling
        # one assignment: an interrupt sees the previous step whole, or this one
        self.last = (i, state, {} if c is None else c.state_dict())
        step, at = self.written
        if self.policy.due(i - step, time.perf_counter() - at):
            self.write(t_steps)

    def interrupted(self, t_steps: float) -> None:
        if self.policy.on_interrupt:
            self.write(t_steps)

    def finished(self, t_steps: float) -> None:
        """The run is complete: keep the last step's checkpoint, or remove it."""
        if self.policy.keep_final:
            self.write(t_steps)
        else:
            (self.out / CHECKPOINT_FILE).unlink(missing_ok=True)
            self.saved = None

    def write(self, t_steps: float) -> None:
        """Write the checkpoint of the last completed step (unless it is on disk
        already); a failed write (a full disk) is logged, and the previous checkpoint
        stays."""
        if self.last is None or self.last[0] == self.saved:
            return
        i, state, coupling = self.last
        case = self.case
        now = time.perf_counter()
        try:
            case.flush()  # the channels up to step i are on disk before the checkpoint
            write_checkpoint(
                self.out,
                Checkpoint(
                    step=i,
                    n_steps=case.model.n_steps,
                    state=state,
                    coupling=coupling,
                    u0=case.u0,
                    iterations=case.iters[: i + 1].copy(),
                    frames=case.frame_steps(i),
                    config=case.model.config.to_mapping(),
                    code_version=self.version,
                    counters=_work(
                        self.integ, now - self.t_start, now - t_steps, self.restart, self.setup
                    ),
                    policy=self.policy,
                    platform=self.platform,
                ),
            )
        except (CheckpointError, OSError) as exc:
            log.warning("%s; the previous checkpoint stays (the next is tried when due)", exc)
        else:
            self.saved = i
            log.info("checkpoint at step %d of %d", i, case.model.n_steps)
        self.written = (i, time.perf_counter())


class _Case:
    """One model of a :func:`simulate_many` batch: its start, its records and files."""

    def __init__(self, model: CoupledModel, out: str | Path | None, warnings: list[str]):
        self.model, self.out, self.warnings = model, out, warnings
        self.every = model.config.output.vtk_every
        self.probes = model.probes()

    def start(self, restart: Checkpoint | None = None) -> None:
        """The static start (or ``restart``'s), the arrays and files of the records."""
        model, out = self.model, self.out
        sim = model.config.simulation
        n = model.n_steps + 1
        shape = (n, len(self.probes.channels))
        if restart is None:
            self.u0 = model.static(0.0)
            if sim.start is StartState.MOVING:
                self.v0, self.a0 = moving_start(model, self.u0, sim.dt)
            else:
                self.v0, self.a0 = np.zeros(model.n_dofs), np.zeros(model.n_dofs)
        else:
            self.u0 = restart.u0
        if out is None:
            self.data = np.empty(shape)
        elif restart is None:  # the channels go to disk as the run goes: one row per step
            Path(out).mkdir(parents=True, exist_ok=True)
            # an earlier run's checkpoint would resume into this run's channels
            ckpt = Path(out) / CHECKPOINT_FILE
            for path in (ckpt, temporary_sibling(ckpt)):
                path.unlink(missing_ok=True)
            self.data = np.lib.format.open_memmap(Path(out) / "probes.npy", mode="w+", shape=shape)
        else:
            path = Path(out) / "probes.npy"
            try:
                self.data = np.lib.format.open_memmap(path, mode="r+")
            except (OSError, ValueError) as exc:
                raise CheckpointError(
                    f"{path}: the channels recorded before the checkpoint "
                    f"cannot be read ({exc}); start the run again"
                ) from exc
            if self.data.shape != shape:
                raise CheckpointError(
                    f"{path}: expected {shape[0]} steps of {shape[1]} "
                    f"channels, got shape {self.data.shape}"
                )
        self.iters = np.zeros(n, dtype=np.int64)
        if restart is not None:
            self.iters[: restart.step + 1] = restart.iterations
        self.frames = (
            _FrameWriter(model, Path(out), None if restart is None else restart.frames)
            if self.every and out is not None  # frames need an out: simulate_many says so
            else None
        )

    def flush(self) -> None:
        """Write the recorded channels through to ``probes.npy``."""
        if isinstance(self.data, np.memmap):
            self.data.flush()

    def frame_steps(self, i: int) -> list[list[tuple[float, str]]]:
        """Per VTK series, the frames of steps 0 to ``i``."""
        if self.frames is None:
            return []
        return [w.steps[: i // self.every + 1] for w in self.frames.writers]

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
            self.flush()
            files.append(Path(out) / "probes.npy")
        n = model.n_steps + 1
        t = sim.dt * np.arange(n)
        stats_start = min(int(np.ceil(opts.lead_in / sim.dt - 1e-9)), n - 1)
        # counted after the lead-in, as every statistic
        in_contact = data[stats_start:, : self.probes.n_contact] > 0
        losses = np.sum(in_contact[:-1] & ~in_contact[1:], axis=0)
        extra = dict(batch)
        extra.update(
            {
                "warnings": self.warnings,
                "newton_iterations_mean": float(self.iters[1:].mean()) if n > 1 else 0.0,
                "speed_kmh": config.speed_kmh,
                "irregularity": config.irregularity,
            }
        )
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
    # every step of every case: one pass over u, no temporaries
    if i == 0:
        peak = float(np.max(np.abs(st.u[: model.n_track])))
    else:
        peak = max_abs_difference(st.u, u0)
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
    raise SimulationError(
        f"{case}: {what} at step {i} (t = {t:.4g} s, leading wheel at x = {x:.2f} m); check {hint}"
    )


def _best_solve_time(factor, b: np.ndarray, repeat: int = 3) -> float:
    """Shortest wall time (s) of ``repeat`` solves of ``factor`` with ``b``."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        factor.solve(b)
        best = min(best, time.perf_counter() - t0)
    return best


def moving_start(model: CoupledModel, u0: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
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

    def __init__(
        self, model: CoupledModel, out: Path, steps: list[list[tuple[float, str]]] | None = None
    ):
        from railvti.mesh.vtkio import PVDWriter

        self.spec = model.track.frames()
        self.paths = [out / "track.pvd"]
        self.writers = [
            PVDWriter(self.paths[0], self.spec.points, self.spec.cells, self.spec.cell_data)
        ]
        self.boxes = None if model.vehicle is None else model.vehicle.boxes
        if self.boxes is not None:
            c, vehicle = model.coupling, model.vehicle
            assert c is not None and vehicle is not None  # boxes come with a vehicle
            centre0 = float(np.mean(c.x0 - vehicle.wheel_x))  # the car centre at t = 0
            points = self.boxes.points + np.array([centre0, 0.0, 0.0])
            self.speed = c.speed
            self.paths.append(out / "vehicle.pvd")
            self.writers.append(
                PVDWriter(
                    self.paths[1],
                    points,
                    [("hexahedron", self.boxes.cells)],
                    {"body_id": [np.arange(len(self.boxes.names))]},
                )
            )
        if steps is not None:  # a resumed run: the frames written before its checkpoint
            if len(steps) != len(self.writers):
                raise CheckpointError(
                    f"{out}: the checkpoint lists {len(steps)} VTK series, "
                    f"the run writes {len(self.writers)}"
                )
            for w, s in zip(self.writers, steps):
                w.steps = list(s)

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
        files = [
            p
            for w, path in zip(self.writers, self.paths, strict=True)
            for p in [path] + [path.parent / name for _, name in w.steps]
        ]
        if self.boxes is not None and self.writers[0].steps:
            import importlib.util

            if importlib.util.find_spec("pyvista") is None:  # the optional 'viz' extra
                log.info("pyvista is not installed: no passage.png")
                return files
            from railvti.mesh.vtkio import render_frames_png

            last = [
                path.parent / w.steps[-1][1]
                for w, path in zip(self.writers, self.paths, strict=True)
            ]
            files.append(render_frames_png(last, self.paths[0].parent / "passage.png"))
        return files
