"""Writers of tables and JSON: CSV columns, strict JSON (no NaN or Infinity) and the
cells of the Markdown reports."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

__all__ = ["null_nan", "write_json", "write_columns", "figure_text"]


def null_nan(obj):
    """``obj`` with every non-finite float (NaN, +-inf) replaced by None and tuples by
    lists: strict JSON has neither."""
    if isinstance(obj, dict):
        return {k: null_nan(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [null_nan(v) for v in obj]
    if isinstance(obj, float | np.floating) and not np.isfinite(obj):
        return None
    return obj


def write_json(path: str | Path, obj) -> Path:
    """Write ``obj`` as strict JSON (NaN and infinities become ``null``)."""
    path = Path(path)
    path.write_text(json.dumps(null_nan(obj), indent=2, allow_nan=False))
    return path


def write_columns(path: str | Path, cols: dict[str, np.ndarray]) -> Path:
    """CSV with one header row of column names and ``%.9g`` values."""
    path = Path(path)
    names = list(cols)
    data = np.column_stack([cols[n] for n in names])
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        w.writerows(np.char.mod("%.9g", data).tolist())
    return path


def figure_text(v: float | None, digits: int = 4) -> str:
    """A figure as a report's table cell: ``digits`` significant digits, or an en
    dash where there is none (None, NaN or an infinity)."""
    return "–" if v is None or not np.isfinite(v) else f"{v:.{digits}g}"
