"""``railvti mesh``: generate the 3D track mesh, write ``mesh.vtu``, print its size.

Writes ``DIR/mesh.vtu`` (hexahedra with ``material_id`` and ``region_id`` cell
data; optionally ``DIR/mesh.png``) and prints nodes, cells, DOFs (3 per node)
and the number of faces on each outer boundary.
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

from ..choices import DEFAULT_MESH_PRESET, MESH_PRESETS
from ._common import add_box_options, positive
from ._outdir import add_out_option, check_out, output_folder

__all__ = ["register", "run"]


def register(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "mesh",
        help="generate the 3D ballasted-track hexahedral mesh and write mesh.vtu",
        description=(
            "Build the structured, graded hexahedral mesh of the 3D track (sleepers, "
            "ballast with cribs, shoulders and side slopes, subgrade), write it as "
            "DIR/mesh.vtu with material and region ids, and print its size."
        ),
    )
    p.add_argument(
        "--preset",
        default=DEFAULT_MESH_PRESET,
        choices=MESH_PRESETS,
        help="mesh density preset (coarse: 12 m test mesh; default and fine: 90 m)",
    )
    add_out_option(p)
    p.add_argument(
        "--length",
        type=positive,
        default=None,
        metavar="M",
        help="track length in m (a whole number of 0.6 m sleeper bays)",
    )
    add_box_options(p)
    p.add_argument("--no-cribs", action="store_true", help="leave the cribs empty")
    p.add_argument("--png", action="store_true", help="also render DIR/mesh.png off-screen")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    return p


def run(args: argparse.Namespace) -> int:
    check_out(args.out, args.overwrite)  # before the imports: a bad --out fails at once
    from railvti.mesh.trackmesh import MaterialId, Region, preset_mesh
    from railvti.mesh.vtkio import render_mesh_png, write_vtu

    # the same box options as `static`/`receptance --model 3d`: this writes the mesh they solve
    overrides = {"subgrade_depth": args.subgrade_depth, "half_width": args.half_width}
    if args.no_cribs:
        overrides["cribs"] = False
    with output_folder(args.out, args.overwrite) as folder:
        t0 = time.perf_counter()
        mesh = preset_mesh(args.preset, length=args.length, **overrides)
        t_build = time.perf_counter() - t0
        vtu = write_vtu(folder.path / "mesh.vtu", mesh.points, mesh.cells, mesh.cell_data())
        png = render_mesh_png(mesh, folder.path / "mesh.png") if args.png else None
        vtu, png = folder.shown(vtu), png and folder.shown(png)
    summary: dict[str, Any] = dict(mesh.summary())
    summary.update(
        preset=args.preset,
        length_m=mesh.geometry.length,
        sleepers=mesh.geometry.n_sleepers,
        sleeper_height_m=mesh.geometry.sleeper_height,
        generation_s=round(t_build, 4),
        vtu=str(vtu),
        png=str(png) if png else None,
    )
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    g = mesh.geometry
    print(
        f"3D track mesh, preset {args.preset}: {g.length:g} m, {g.n_sleepers} sleepers "
        f"(h_s = {g.sleeper_height:.4f} m), built in {t_build:.3f} s"
    )
    print(f"  nodes {mesh.n_nodes:>10d}")
    print(f"  cells {mesh.n_cells:>10d}")
    print(f"  DOFs  {mesh.n_dofs:>10d}  (3 per node)")
    if mesh.hanging.size:
        print(f"  hanging nodes {mesh.hanging.size:>6d}  (tied along x to the coarser subgrade)")
    print("  boundary faces:")
    for name, n in summary["boundary_faces"].items():
        print(f"    {name:<12s}{n:>8d}")
    print(
        "  cells per region: "
        + ", ".join(f"{r.name.lower()} {int((mesh.region == r).sum())}" for r in Region)
    )
    print(
        "  cells per material: "
        + ", ".join(f"{m.name.lower()} {int((mesh.material == m).sum())}" for m in MaterialId)
    )
    print(f"  wrote {vtu}" + (f" and {png}" if png else ""))
    return 0
