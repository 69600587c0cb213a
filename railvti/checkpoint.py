"""Checkpoints of a transient run: when to write them, what they hold, written atomically.

A run with an output folder writes ``<out>/checkpoint.npz`` every
:attr:`Checkpointing.every_steps` steps or :attr:`Checkpointing.every_seconds` of
wall time, and when it is interrupted (Ctrl-C, SIGTERM). The file holds what the
next step needs and what the outputs so far do not: the integrator's state
(:class:`railvti.fem.hht.HHTState`), the wheel-rail coupling's own state, the static
start, the Newton iterations per step, the VTK frames written, the resolved
configuration and the :func:`~railvti.provenance.code_version`. The recorded
channels are in ``<out>/probes.npy`` already (flushed before each checkpoint).
:func:`railvti.analysis.transient.resume` continues from it and ends with the
outputs of an uninterrupted run, bit for bit but for the timings and solve counts.

A checkpoint is written into a temporary file in the same folder, flushed to disk
(``fsync``) and renamed over the previous one (:func:`railvti.atomic.atomic_file`),
so that a kill at any moment leaves either the previous checkpoint or the new one,
never half of one.
"""

from __future__ import annotations

import dataclasses
import json
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from railvti.fem.hht import HHTState

from .atomic import atomic_file
from .choices import CHECKPOINT_FILE
from .config import ModelKind, RunConfig
from .configio import check_fields
from .errors import CheckpointError
from .interrupts import signals_deferred
from .output.tables import null_nan

__all__ = [
    "Checkpointing",
    "Checkpoint",
    "CHECKPOINT_FILE",
    "DEFAULT_3D_SECONDS",
    "default_checkpointing",
    "write_checkpoint",
    "read_checkpoint",
    "checkpoint_step",
    "checkpoint_header",
    "config_differences",
    "platform",
]

#: wall time (s) between two checkpoints of a run on the 3D track, by default: a
#: checkpoint of the default mesh (13 vectors of 247 908 DOFs, 26 MB) takes under a second
DEFAULT_3D_SECONDS = 60.0
_FORMAT = 2  # 2: with the policy and the platform


@dataclass(frozen=True)
class Checkpointing:
    """When a run with an output folder writes its checkpoint.

    Attributes
    ----------
    every_steps : int
        Every this many steps (0: not by steps).
    every_seconds : float
        Every this much wall time, s (0: not by time).
    on_interrupt : bool
        On an interrupt (Ctrl-C or SIGTERM: an exception that is not an
        :class:`Exception`), the state of the last completed step.
    keep_final : bool
        Write the last step's checkpoint when the run is complete and keep it, for a
        caller that removes it once it has written the outputs (the CLI: a kill while
        the figures are drawn then loses nothing); by default a complete run
        removes its checkpoint.
    """

    every_steps: int = field(default=0, metadata={"ge": 0.0})
    every_seconds: float = field(default=0.0, metadata={"ge": 0.0})
    on_interrupt: bool = True
    keep_final: bool = False

    def __post_init__(self):
        check_fields(self, "checkpoint.")

    @classmethod
    def off(cls) -> Checkpointing:
        """No checkpoint at all."""
        return cls(on_interrupt=False)

    def due(self, steps_since: int, seconds_since: float) -> bool:
        """Whether a checkpoint is due ``steps_since`` steps and ``seconds_since`` s
        after the last one."""
        return (self.every_steps > 0 and steps_since >= self.every_steps) or (
            self.every_seconds > 0 and seconds_since >= self.every_seconds
        )


def default_checkpointing(config: RunConfig) -> Checkpointing:
    """Every :data:`DEFAULT_3D_SECONDS` of wall time on the 3D track (a run of minutes);
    on an interrupt only on the 2D track (a run of seconds)."""
    if config.track_kind is ModelKind.THREE_D:
        return Checkpointing(every_seconds=DEFAULT_3D_SECONDS)
    return Checkpointing()


@dataclass
class Checkpoint:
    """A run's state after step :attr:`step`.

    Attributes
    ----------
    step : int
        The last completed step.
    n_steps : int
        The run's number of steps.
    state : HHTState
        The integrator's state after :attr:`step`.
    coupling : dict of str to ndarray
        The coupling's own state
        (:meth:`railvti.contact.wheel_rail.WheelRailCoupling.state_dict`).
    u0 : ndarray, shape (n,)
        The static start (m, rad), the reference of the run's guards.
    iterations : ndarray of int, shape (step + 1,)
        Newton iterations per step so far.
    frames : list of list of (float, str)
        Per VTK series, the (time, file) of each frame written so far.
    config : dict
        The resolved configuration (:meth:`RunConfig.to_mapping`).
    code_version : str
        :func:`railvti.provenance.code_version` of the code that wrote it.
    counters : dict of str to float
        Elapsed wall time and solve counts so far (``runtime_s``, ``stepping_s``,
        ``n_solves``, ``solve_time_s``, ``mirrored_columns``).
    policy : Checkpointing
        When the run writes checkpoints: a resumed run goes on as it did.
    platform : dict of str to str
        :func:`platform` of the process that wrote it (a resumed run elsewhere
        gives the same answer, but not necessarily the same bits).
    """

    step: int
    n_steps: int
    state: HHTState
    coupling: dict[str, np.ndarray]
    u0: np.ndarray
    iterations: np.ndarray
    frames: list[list[tuple[float, str]]]
    config: dict
    code_version: str
    counters: dict[str, float]
    policy: Checkpointing = field(default_factory=Checkpointing)
    platform: dict[str, str] = field(default_factory=dict)


def platform() -> dict[str, str]:
    """The numerical libraries a run's bits depend on: numpy, scipy, scikit-sparse and
    the BLAS builds loaded (API, version and the CPU kernels they chose)."""
    from importlib.metadata import PackageNotFoundError, version

    from threadpoolctl import threadpool_info

    out = {}
    for name in ("numpy", "scipy", "scikit-sparse"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "absent"
    blas = sorted(
        {
            f"{i.get('internal_api')} {i.get('version')} {i.get('architecture')}"
            for i in threadpool_info()
            if i.get("user_api") == "blas"
        }
    )
    out["blas"] = "; ".join(blas)
    return out


def write_checkpoint(folder: str | Path, ckpt: Checkpoint) -> Path:
    """Write ``ckpt`` to ``folder/checkpoint.npz`` atomically (temporary file, fsync,
    rename, fsync of the folder), with SIGINT and SIGTERM deferred until it is done (a
    second Ctrl-C must not cut the checkpoint of the first); returns the path.

    Raises
    ------
    CheckpointError
        The file cannot be written (e.g. the disk is full); the previous checkpoint
        is left as it was.
    """
    folder = Path(folder)
    path = folder / CHECKPOINT_FILE
    meta = {
        "format": _FORMAT,
        "step": ckpt.step,
        "n_steps": ckpt.n_steps,
        "frames": ckpt.frames,
        "config": null_nan(ckpt.config),
        "code_version": ckpt.code_version,
        "counters": ckpt.counters,
        "policy": dataclasses.asdict(ckpt.policy),
        "platform": ckpt.platform,
    }
    arrays: dict[str, Any] = {f"state.{k}": v for k, v in ckpt.state.to_dict().items()}
    arrays.update({f"coupling.{k}": np.asarray(v) for k, v in ckpt.coupling.items()})
    arrays.update(
        u0=ckpt.u0, iterations=ckpt.iterations, meta=np.array(json.dumps(meta, allow_nan=False))
    )
    with signals_deferred():
        try:
            with atomic_file(path, "wb") as fh:
                np.savez(fh, **arrays)
        except OSError as exc:
            raise CheckpointError(
                f"{path}: cannot write the checkpoint ({exc.strerror or exc})"
            ) from exc
    return path


def read_checkpoint(folder: str | Path) -> Checkpoint:
    """Read ``folder/checkpoint.npz``.

    Raises
    ------
    CheckpointError
        The file is missing, truncated or corrupt, of another format, or its
        arrays do not fit together; the message names the file and what is wrong.
    """
    path = Path(folder) / CHECKPOINT_FILE
    if not path.is_file():
        raise CheckpointError(f"{path}: no checkpoint here")
    try:
        with np.load(path, allow_pickle=False) as d:
            arrays = {k: d[k] for k in d.files}
        meta = json.loads(str(arrays.pop("meta")))
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        raise CheckpointError(
            f"{path}: not a readable checkpoint (truncated or corrupt: {type(exc).__name__})"
        ) from exc
    if not isinstance(meta, dict) or meta.get("format") != _FORMAT:
        got = meta.get("format") if isinstance(meta, dict) else meta
        raise CheckpointError(f"{path}: expected checkpoint format {_FORMAT}, got {got!r}")
    try:
        state = HHTState.from_dict(
            {k.removeprefix("state."): v for k, v in arrays.items() if k.startswith("state.")}
        )
        ckpt = Checkpoint(
            step=int(meta["step"]),
            n_steps=int(meta["n_steps"]),
            state=state,
            coupling={
                k.removeprefix("coupling."): v
                for k, v in arrays.items()
                if k.startswith("coupling.")
            },
            u0=arrays["u0"],
            iterations=arrays["iterations"],
            frames=[[(float(t), str(n)) for t, n in series] for series in meta["frames"]],
            config=dict(meta["config"]),
            code_version=str(meta["code_version"]),
            counters={k: float(v) for k, v in meta["counters"].items()},
            policy=Checkpointing(**meta["policy"]),
            platform={str(k): str(v) for k, v in meta["platform"].items()},
        )
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise CheckpointError(
            f"{path}: incomplete checkpoint (missing or invalid {type(exc).__name__}: {exc})"
        ) from exc
    st, n = ckpt.state, ckpt.u0.shape
    vectors = all(getattr(st, k).shape == n for k in ("u", "v", "a", "f", "fc"))
    products = st.products.shape in ((7, *n), (0, 0))
    if not (
        st.step == ckpt.step
        and vectors
        and products
        and ckpt.iterations.shape == (ckpt.step + 1,)
        and 0 <= ckpt.step <= ckpt.n_steps
    ):
        raise CheckpointError(
            f"{path}: inconsistent checkpoint (step {ckpt.step} of "
            f"{ckpt.n_steps}, state of step {st.step}, "
            f"{ckpt.iterations.size} iteration counts, state of "
            f"{st.u.size} DOFs and products of shape {st.products.shape} "
            f"for {ckpt.u0.size} DOFs)"
        )
    return ckpt


def checkpoint_header(folder: str | Path) -> dict | None:
    """The header of ``folder``'s checkpoint (step, n_steps, config, ...; not its arrays),
    or None if there is none or it cannot be read."""
    try:
        with np.load(Path(folder) / CHECKPOINT_FILE, allow_pickle=False) as d:
            meta = json.loads(str(d["meta"]))
        int(meta["step"]), int(meta["n_steps"]), dict(meta["config"])
    except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile):
        return None
    return meta


def checkpoint_step(folder: str | Path) -> tuple[int, int] | None:
    """``(step, n_steps)`` of ``folder``'s checkpoint, or None (:func:`checkpoint_header`)."""
    meta = checkpoint_header(folder)
    return None if meta is None else (int(meta["step"]), int(meta["n_steps"]))


def config_differences(a: Mapping, b: Mapping, prefix: str = "") -> list[str]:
    """Dotted keys whose values differ between two configuration mappings."""
    out = []
    for k in sorted(set(a) | set(b)):
        va, vb = a.get(k), b.get(k)
        key = f"{prefix}{k}"
        if isinstance(va, Mapping) and isinstance(vb, Mapping):
            out += config_differences(va, vb, f"{key}.")
        elif null_nan(va) != null_nan(vb):
            out.append(key)
    return out
