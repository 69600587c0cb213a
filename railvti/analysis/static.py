"""Static track response (Fig. 5a): rail deflection under a point load, 2D and 3D.

The load acts on the rail alone, with no vehicle: at the mid-span between two
sleepers (the paper's case) or above a sleeper. The 3D model is loaded by an
*axle*, the same vertical load on both rails at the mid-span (or sleeper)
nearest the centre ``x = L/2``; by symmetry each rail then carries its wheel
load as in the 2D model (one rail, half sleepers), so the left-rail deflection
under 85 kN per rail is compared with the 2D deflection under 85 kN.

Measured (85 kN per rail at the centre mid-span): coarse 1.2028 mm (18 468
DOFs), default 1.1882 mm (247 881 DOFs), against 1.0546 mm of the 2D model.
"""

from __future__ import annotations

import enum
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from railvti.fem.solvers import factorize
from railvti.mesh.trackmesh import Rail
from railvti.track.track2d import Track2D
from railvti.track.track3d import Track3D

from ..config import ModelKind, RunConfig
from ..model import TrackModel, build_track_model
from ..output.tables import write_json

__all__ = [
    "LoadPoint",
    "StaticResponse",
    "StaticResponse3D",
    "static2d",
    "static3d",
    "build_track3d_model",
    "axle_load",
]

log = logging.getLogger(__name__)


def _track2d(model: TrackModel) -> Track2D:
    """The track of a model built with ``ModelKind.TWO_D``, as its class."""
    if not isinstance(model.track, Track2D):
        raise TypeError(f"expected the 2D track, got a {type(model.track).__name__}")
    return model.track


def _track3d(model: TrackModel) -> Track3D:
    """The track of a model built with ``ModelKind.THREE_D``, as its class."""
    if not isinstance(model.track, Track3D):
        raise TypeError(f"expected the 3D track, got a {type(model.track).__name__}")
    return model.track


class LoadPoint(enum.Enum):
    """Where the rail is loaded."""

    MIDSPAN = "midspan"
    SLEEPER = "sleeper"


def _load_node(track: Track2D, point: LoadPoint) -> tuple[int, float]:
    """Rail node and position (m) of the load at the centre of the 2D track."""
    centre = 0.5 * track.length
    pads = track.pads[0]
    x = pads.midspan(centre) if point is LoadPoint.MIDSPAN else float(pads.x[pads.nearest(centre)])
    return track.rails[0].node_at(x), x


@dataclass
class StaticResponse:
    """Static rail deflection under a point load (Fig. 5a).

    Attributes
    ----------
    x : ndarray, shape (n,)
        Rail node positions (m).
    deflection : ndarray, shape (n,)
        Vertical rail displacement (m, upward positive).
    load : float
        Load (N, downward).
    load_x : float
        Load position (m).
    max_deflection : float
        Deflection under the load (m, positive downward).
    pad_forces : ndarray, shape (n_sleepers,)
        Railpad forces (N).
    sleeper_x : ndarray, shape (n_sleepers,)
        Sleeper positions (m).
    model : ModelKind
        The track model that computed it.
    extra : dict
        Model-specific figures for ``summary.json`` (JSON-ready values).
    """

    x: np.ndarray
    deflection: np.ndarray
    load: float
    load_x: float
    max_deflection: float
    pad_forces: np.ndarray
    sleeper_x: np.ndarray
    model: ModelKind = ModelKind.TWO_D
    extra: dict = field(default_factory=dict)

    def summary(self) -> dict:
        return {
            "model": self.model.value,
            "load_N": self.load,
            "load_x_m": self.load_x,
            "deflection_under_load_m": self.max_deflection,
            "max_pad_force_N": float(self.pad_forces.max()),
            **self.extra,
        }

    def to_dir(self, out: str | Path, *, plots: bool = True) -> list[Path]:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        paths = [out / "summary.json", out / "static.csv"]
        write_json(paths[0], self.summary())
        np.savetxt(
            paths[1],
            np.column_stack([self.x, self.deflection]),
            delimiter=",",
            header="x_m,deflection_m",
            comments="",
            fmt="%.9g",
        )
        if plots:
            from ..output.plots import plot_static

            paths.append(plot_static(self, out / "static.png"))
        return paths


def static2d(
    config: RunConfig | None = None, load: float = 85e3, point: LoadPoint = LoadPoint.MIDSPAN
) -> StaticResponse:
    """Static deflection of the 2D track under ``load`` (N) at the centre of the track."""
    config = RunConfig() if config is None else config
    model = build_track_model(config.as_model(ModelKind.TWO_D))
    track, K = _track2d(model), model.K
    node, x = _load_node(track, point)
    f = np.zeros(K.shape[0])
    f[track.rail.dof(node, "v")] = -load
    u = factorize(K).solve(f)
    w = u[track.rail.all("v")]
    return StaticResponse(
        track.x,
        w,
        load,
        x,
        float(-w[node]),
        track.pads[0].forces(u, np.zeros_like(u)),
        track.sleeper_x,
    )


def build_track3d_model(config: RunConfig) -> TrackModel:
    """The 3D track of ``config`` alone, assembled (mesh of ``config.track3d``, Table 3
    parameters of ``config.track`` and ``config.rail``); ``track.timings`` records
    ``mesh_and_build_s``."""
    t0 = time.perf_counter()
    model = build_track_model(config.as_model(ModelKind.THREE_D))
    _track3d(model).timings["mesh_and_build_s"] = time.perf_counter() - t0
    return model


def axle_load(
    model: TrackModel, point: LoadPoint, load: float = 1.0
) -> tuple[np.ndarray, float, int]:
    """Vertical load vector (N, downward ``load`` on both rails) at the centre of the 3D track.

    Returns
    -------
    f : ndarray, shape (n,)
    x : float
        Load position (m).
    dof : int
        The left-rail ``uy`` DOF under the load.
    """
    track = _track3d(model)
    g = track.mesh.geometry
    centre = 0.5 * g.length
    xs = track.mesh.mid_span_x if point is LoadPoint.MIDSPAN else track.mesh.sleeper_x
    x = float(xs[np.abs(np.asarray(xs) - centre).argmin()])
    f = np.zeros(model.n_dofs)
    for r in Rail:
        f[track.rail_block(r).dof(track.rail_node(r, x), "uy")] = -load
    return f, x, int(track.rail_block(Rail.LEFT).dof(track.rail_node(Rail.LEFT, x), "uy"))


# --------------------------------------------------------------------------- static


@dataclass
class StaticResponse3D(StaticResponse):
    """:class:`StaticResponse` plus the 3D field, written as ``static.vtu`` by :meth:`to_dir`."""

    track: Track3D | None = field(default=None, repr=False)
    u: np.ndarray | None = field(default=None, repr=False)

    def write_static_vtu(self, path: str | Path) -> Path:
        """Mesh with ``displacement_m`` (point) and ``stress_Pa`` (cell, Voigt) data."""
        from railvti.mesh.vtkio import field_name, write_vtu

        tr, u = self.track, self.u
        if tr is None or u is None:
            raise ValueError("no 3D field kept: static3d(out_fields=False)")
        data = tr.mesh.cell_data()
        data[field_name("stress", "Pa")] = tr.cell_stress(u)
        return write_vtu(
            path,
            tr.mesh.points,
            tr.mesh.cells,
            cell_data=data,
            point_data={field_name("displacement", "m"): tr.soil_displacement(u)},
        )

    def to_dir(self, out: str | Path, *, plots: bool = True) -> list[Path]:
        paths = super().to_dir(out, plots=plots)
        if self.track is not None and self.u is not None:
            paths.append(self.write_static_vtu(Path(out) / "static.vtu"))
        return paths


def static3d(
    config: RunConfig | None = None,
    load: float = 85e3,
    point: LoadPoint = LoadPoint.MIDSPAN,
    out_fields: bool = True,
) -> StaticResponse3D:
    """Static deflection of the 3D track under ``load`` (N) on *each* rail (an axle).

    ``extra`` holds ``deflection_2d_m`` (2D model, ``load`` on its single rail),
    ``ratio_3d_2d``, ``dofs``, ``solver`` (the back-end, ``"cholmod"`` or ``"superlu"``),
    ``factor_time_s`` and the build time.
    With ``out_fields`` the displacement vector is kept for ``static.vtu``.
    """
    config = RunConfig() if config is None else config
    model = build_track3d_model(config)
    track = _track3d(model)
    f, x, d = axle_load(model, point, load)
    F = factorize(model.K)
    u = F.solve(f)
    w = track.rail_vertical(u, Rail.LEFT)
    d2 = static2d(config, load=load, point=point).max_deflection
    wmax = float(-u[d])
    extra = {
        "mesh_preset": config.track3d.mesh.value,
        "length_m": track.mesh.geometry.length,
        "load_per_rail_N": load,
        "deflection_right_rail_m": float(
            -track.rail_vertical(u, Rail.RIGHT)[track.rail_node(Rail.RIGHT, x)]
        ),
        "deflection_2d_m": float(d2),
        "ratio_3d_2d": wmax / float(d2),
        "dofs": model.n_dofs,
        "solver": F.backend.value,
        "factor_time_s": F.factor_time,
        "build_time_s": track.timings.get("mesh_and_build_s"),
    }
    log.info(
        "3D static: %.4f mm (2D %.4f mm), %d DOFs, factor %.2f s",
        wmax * 1e3,
        d2 * 1e3,
        model.n_dofs,
        F.factor_time,
    )
    return StaticResponse3D(
        track.rail_x,
        w,
        load,
        x,
        wmax,
        track.pad_forces(u, Rail.LEFT),
        np.asarray(track.mesh.sleeper_x),
        model=ModelKind.THREE_D,
        extra=extra,
        track=track if out_fields else None,
        u=u if out_fields else None,
    )
