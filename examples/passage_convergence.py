"""Convergence of what a user reads from a 3D passage: mesh, time step and box.

``python -m examples.passage_convergence [--mesh default] [--refine] [--small] [--out DIR]``

One case, the 27-DOF vehicle on the 3D track at 300 km/h on D11, on a track just
long enough for every wheel to pass the monitored pads after the lead-in (60 m,
4 m end margins, 0.05 s lead-in, 3 pads; the track ends do not matter there,
``tests/test_run3d.py``), and variants that change one thing each:

* ``dt/2``: the time step halved (0.2 -> 0.1 ms);
* ``depth x1.5``: the subgrade box 3 -> 4.5 m deep;
* ``half-width x1.5``: the box's half-width 5 -> 7.5 m;
* ``mesh <finer>`` (``--refine``): the next mesh preset (coarse -> default ->
  fine; ``fine`` splits every element in two in each direction).

Per case the peak contact force, the contact-force DAF, the railpad DAF and the
peak 0-500 Hz rail acceleration, and each variant's change against the base
case. ``--small``: the ``coarse`` mesh with dt = 1 ms (the smoke test).
Writes ``passage_convergence.json`` and ``passage_convergence.md`` to ``--out``.
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from railvti.mesh.trackmesh import MeshPreset, preset_geometry

from railvti.analysis.transient import run
from railvti.config import ModelKind, RunConfig, Track3DOptions
from railvti.output.tables import write_json
from railvti.track.params import TrackParams

__all__ = ["main", "base_case", "VARIANTS", "QUANTITIES", "passage_figures"]

log = logging.getLogger(__name__)

#: the figures compared: key -> (label, unit)
QUANTITIES = {
    "contact_force_peak_N": ("peak contact force", "kN"),
    "contact_force_daf": ("contact-force DAF", ""),
    "pad_force_daf": ("railpad DAF", ""),
    "rail_acceleration_peak_m_s2": ("rail acceleration 0-500 Hz", "m/s²"),
}

_FINER = {MeshPreset.COARSE: MeshPreset.DEFAULT, MeshPreset.DEFAULT: MeshPreset.FINE}


def base_case(mesh: str = "default", dt: float = 2e-4) -> RunConfig:
    """The base passage (see the module's docstring)."""
    cfg = RunConfig(
        model=ModelKind.THREE_D,
        speed_kmh=300.0,
        irregularity="D11",
        track=TrackParams(length=60.0),
        track3d=Track3DOptions(mesh=MeshPreset(mesh)),
    )
    return cfg.replace(
        simulation=dataclasses.replace(cfg.simulation, dt=dt, end_margin=4.0),
        output=dataclasses.replace(cfg.output, n_pads=3, lead_in=0.05),
    )


def _box(cfg: RunConfig, depth: float = 1.0, width: float = 1.0) -> RunConfig:
    """``cfg`` with the subgrade box ``depth`` times deeper and ``width`` times wider."""
    t3 = cfg.track3d
    g = preset_geometry(t3.mesh, subgrade_depth=t3.subgrade_depth, half_width=t3.half_width)
    return cfg.replace(
        track3d=dataclasses.replace(
            t3, subgrade_depth=g.subgrade_depth * depth, half_width=g.half_width * width
        )
    )


#: variant name -> the base case changed
VARIANTS: dict[str, Callable[[RunConfig], RunConfig]] = {
    "dt/2": lambda c: c.replace(
        simulation=dataclasses.replace(c.simulation, dt=c.simulation.dt / 2)
    ),
    "depth x1.5": lambda c: _box(c, depth=1.5),
    "half-width x1.5": lambda c: _box(c, width=1.5),
    "mesh finer": lambda c: c.replace(
        track3d=dataclasses.replace(c.track3d, mesh=_FINER[c.track3d.mesh])
    ),
}


def passage_figures(config: RunConfig) -> dict:
    """Run ``config`` and return the compared figures, DOFs and wall time."""
    t0 = time.perf_counter()
    r = run(config)
    s = r.summary()
    return {
        "contact_force_peak_N": float(r.contact_force[r.stats_start :].max()),
        "contact_force_daf": float(s["contact_force_daf_max"]),
        "pad_force_daf": float(s["pad_force_daf_max"]),
        "rail_acceleration_peak_m_s2": float(s["rail_acceleration_peak_m_s2"]),
        "dofs": int(r.dofs),
        "steps": int(r.steps),
        "wall_s": time.perf_counter() - t0,
    }


def markdown(result: dict) -> str:
    """The table of :func:`main`'s result: figures per case, change against the base."""
    names = list(result["cases"])
    head = (
        "| case | DOFs | steps | wall (s) | "
        + " | ".join(f"{lab} ({u})" if u else lab for lab, u in QUANTITIES.values())
        + " |"
    )
    lines = [head, "|---" * (4 + len(QUANTITIES)) + "|"]
    base = result["cases"][names[0]]
    for name in names:
        c = result["cases"][name]
        cells = []
        for k, (_, unit) in QUANTITIES.items():
            v = c[k] / (1e3 if unit == "kN" else 1.0)
            cells.append(
                f"{v:.4g}" if name == names[0] else f"{v:.4g} ({100 * (c[k] / base[k] - 1):+.2f} %)"
            )
        lines.append(
            f"| {name} | {c['dofs']} | {c['steps']} | {c['wall_s']:.0f} | "
            + " | ".join(cells)
            + " |"
        )
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> dict:
    """Run the base case and its variants; returns ``{"cases": {name: figures}, "changes":
    {variant: {quantity: relative change}}}`` and writes the JSON and Markdown table."""
    ap = argparse.ArgumentParser(
        prog="examples.passage_convergence",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--mesh", default="default", choices=[m.value for m in MeshPreset])
    ap.add_argument("--refine", action="store_true", help="add the next finer mesh preset")
    ap.add_argument("--small", action="store_true", help="coarse mesh, dt = 1 ms")
    ap.add_argument(
        "--variants",
        nargs="+",
        choices=list(VARIANTS),
        help="variants to run (default: all but 'mesh finer' unless --refine)",
    )
    ap.add_argument("--out", default="out/passage_convergence", help="output folder")
    args = ap.parse_args(argv)
    base = base_case("coarse", 1e-3) if args.small else base_case(args.mesh)
    if args.refine and base.track3d.mesh not in _FINER:
        ap.error(f"--refine: no preset finer than {base.track3d.mesh.value!r}")
    names = args.variants or [v for v in VARIANTS if v != "mesh finer" or args.refine]
    cases = {"base": passage_figures(base)}
    log.info("base: %s", cases["base"])
    for name in names:
        cases[name] = passage_figures(VARIANTS[name](base))
        log.info("%s: %s", name, cases[name])
    changes = {n: {k: cases[n][k] / cases["base"][k] - 1.0 for k in QUANTITIES} for n in names}
    result = {
        "base": base.to_mapping(),
        "cases": cases,
        "changes": changes,
        "largest_change": float(
            max((abs(v) for c in changes.values() for v in c.values()), default=0.0)
        ),
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "passage_convergence.json", result)
    (out / "passage_convergence.md").write_text(markdown(result))
    return result


if __name__ == "__main__":  # pragma: no cover
    logging.basicConfig(level=logging.INFO)
    print(markdown(main()), end="")
