"""``railvti params``: the preset's derived quantities next to the paper's values.

Prints a table (quantity, symbol, table value, formula value, unit,
equation) in engineering units followed by notes; ``--json`` prints
``{name: {"table", "derived", "unit", "symbol", "equation", "note"}}`` in SI.
"""

from __future__ import annotations

import argparse
import json
import math
import textwrap
from typing import TYPE_CHECKING

from ..choices import DEFAULT_PARAMETER_PRESET, PARAMETER_PRESETS

if TYPE_CHECKING:  # pragma: no cover
    from ..presets import DerivedParameter

__all__ = ["register", "run", "format_table", "as_json"]

_PREFIXES = ((1e9, "G"), (1e6, "M"), (1e3, "k"), (1.0, ""))


def register(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "params",
        help="derived parameters of a preset vs. the published values",
        description=(
            "Recompute the quantities the reference paper derives by formula "
            "(ballast mass, subgrade stiffness and damping, ballast modulus, Rayleigh "
            "coefficients, Hertz coefficient, static wheel load, 1/8-car frequencies) "
            "and list them next to the published values."
        ),
    )
    p.add_argument(
        "--preset",
        default=DEFAULT_PARAMETER_PRESET,
        metavar="NAME",
        help=f"parameter preset (available: {', '.join(sorted(PARAMETER_PRESETS))}; "
        f"default {DEFAULT_PARAMETER_PRESET})",
    )
    p.add_argument("--json", action="store_true", help="print JSON (SI units) instead of a table")
    return p


def _scale(q: DerivedParameter) -> tuple[float, str]:
    """Engineering prefix for force-based units (N..., Pa); others stay SI."""
    if not (q.unit.startswith("N") or q.unit == "Pa"):
        return 1.0, q.unit
    ref = abs(q.table if q.table is not None else q.derived)
    for factor, prefix in _PREFIXES:
        if ref >= factor:
            return factor, prefix + q.unit
    return 1.0, q.unit


def _num(x: float | None, factor: float) -> str:
    if x is None:
        return "-"
    if not math.isfinite(x):
        return str(x)
    return f"{x / factor:.5g}"


def format_table(quantities: list[DerivedParameter]) -> str:
    """Text table of ``quantities`` with numbered notes below."""
    header = ("quantity", "symbol", "table", "formula", "unit", "equation")
    rows = []
    for q in quantities:
        factor, unit = _scale(q)
        rows.append(
            (q.name, q.symbol, _num(q.table, factor), _num(q.derived, factor), unit, q.equation)
        )
    widths = [max(len(r[i]) for r in (header, *rows)) for i in range(len(header))]
    right = {2, 3}

    def line(cells) -> str:
        out = [
            c.rjust(w) if i in right else c.ljust(w)
            for i, (c, w) in enumerate(zip(cells, widths, strict=True))
        ]
        return "  ".join(out).rstrip()

    lines = [line(header), line(tuple("-" * w for w in widths))]
    lines += [line(r) for r in rows]
    notes = [(q.name, q.note) for q in quantities if q.note]
    if notes:
        lines += ["", "Notes:"]
        for name, note in notes:
            lines += textwrap.wrap(
                f"{name}: {note}", width=100, initial_indent="  ", subsequent_indent="    "
            )
    return "\n".join(lines)


def as_json(quantities: list[DerivedParameter]) -> dict:
    """JSON-ready mapping of ``quantities`` (SI values)."""
    return {
        q.name: {
            "table": q.table,
            "derived": q.derived,
            "unit": q.unit,
            "symbol": q.symbol,
            "equation": q.equation,
            "note": q.note,
        }
        for q in quantities
    }


def run(args: argparse.Namespace) -> int:
    from ..presets import derived_quantities, get_preset

    quantities = derived_quantities(get_preset(args.preset))
    if args.json:
        print(json.dumps(as_json(quantities), indent=2))
    else:
        print(f"preset {args.preset}")
        print(format_table(quantities))
    return 0
