"""``python -m benchmarks [--small] [--out DIR] [names...]``: run the benchmarks,
write one JSON per benchmark and ``summary.md`` (a Markdown table) to DIR.

``bench_3d`` also adds its per-preset table and target check to ``summary.md``."""

from __future__ import annotations

import argparse
import importlib
from pathlib import Path

from . import BENCHMARKS, RESULTS_DIR

#: (key, header, format) of the summary table's columns
COLUMNS = (
    ("dofs", "DOFs", "{:d}"),
    ("steps", "steps", "{:d}"),
    ("wall_s", "wall (s)", "{:.3f}"),
    ("s_per_step", "s/step", "{:.2e}"),
    ("hht_step_s", "HHT step (s)", "{:.2e}"),
    ("factor_s", "factor (s)", "{:.2e}"),
    ("solve_s", "solve (s)", "{:.2e}"),
    ("solve_share", "solve share", "{:.1%}"),
    ("baseline_s", "baseline (s)", "{:.4f}"),
    ("wall_ratio", "wall / baseline", "{:.1f}"),
    ("hht_step_ratio", "step / baseline", "{:.3f}"),
)


def markdown_table(results: dict[str, dict]) -> str:
    """One row per benchmark; '-' where a benchmark has no such figure."""
    lines = [
        "| benchmark | " + " | ".join(h for _, h, _ in COLUMNS) + " |",
        "|---" * (len(COLUMNS) + 1) + "|",
    ]
    for name, res in results.items():
        cells = [fmt.format(res[k]) if k in res else "-" for k, _, fmt in COLUMNS]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> dict[str, dict]:
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__)
    ap.add_argument(
        "names",
        nargs="*",
        choices=[[], *BENCHMARKS],
        default=[],
        help=f"benchmarks to run (default all: {', '.join(BENCHMARKS)})",
    )
    ap.add_argument("--small", action="store_true", help="fast smoke run")
    ap.add_argument("--out", default=str(RESULTS_DIR), help="output directory")
    args = ap.parse_args(argv)
    out = Path(args.out)
    results = {}
    for name in args.names or BENCHMARKS:
        mod = importlib.import_module(f"{__package__}.{name}")
        results[name] = mod.main(["--out", str(out)], small=args.small)
    out.mkdir(parents=True, exist_ok=True)
    text = markdown_table(results)
    if "bench_3d" in results:
        from .bench_3d import markdown_table as table_3d

        text += "\n## 3D track (bench_3d)\n\n" + table_3d(results["bench_3d"])
    (out / "summary.md").write_text(text)
    return results


if __name__ == "__main__":  # pragma: no cover
    main()
