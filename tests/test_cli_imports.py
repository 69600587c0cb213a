"""What the command line costs: ``--help`` imports no numerics, and the run's figures
are drawn cheaply without losing content.

No test here is timed (shared machines are noisy); each checks a cause of the
cost instead: which modules ``--help`` imports, that the light choice lists
equal the enums they stand for, and that the cheaper figures keep their
content (peaks of decimated lines, labels inside the figure, the same pixels
from a reused figure as from a fresh one).
"""

from __future__ import annotations

import inspect
import json
import shutil
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from railvti import choices

HEAVY = ("numpy", "scipy", "matplotlib", "pyvista", "meshio")

# every command's --help, in one fresh interpreter; prints the exit codes and which of
# the modules named in argv (and which analyses/models) got imported
_HELP_SCRIPT = """
import contextlib, io, json, sys
from railvti.cli import COMMANDS, build_parser, main
build_parser()
codes = {}
for argv in [["--help"]] + [[c, "--help"] for c in COMMANDS]:
    with contextlib.redirect_stdout(io.StringIO()):
        try:
            main(argv)
        except SystemExit as exc:
            codes[" ".join(argv)] = exc.code
heavy = sorted(m for m in sys.argv[1:] if m in sys.modules)
models = sorted(m for m in sys.modules if m.startswith(("railvti.analysis", "railvti.mesh.",
                "railvti.track", "railvti.config", "railvti.presets", "railvti.output")))
print(json.dumps({"codes": codes, "heavy": heavy, "models": models}))
"""


def test_help_imports_no_numerics():
    proc = subprocess.run(
        [sys.executable, "-c", _HELP_SCRIPT, *HEAVY], capture_output=True, text=True, check=True
    )
    res = json.loads(proc.stdout.strip().splitlines()[-1])
    assert set(res["codes"].values()) == {0}
    assert res["heavy"] == []
    assert res["models"] == []


def test_console_script_help():
    exe = shutil.which("railvti", path=str(Path(sys.executable).parent))
    if exe is None:
        pytest.skip("railvti console script not installed next to this interpreter")
    proc = subprocess.run([exe, "--help"], capture_output=True, text=True, check=True)
    assert proc.stdout.startswith("usage: railvti")


# ---------------------------------------------------------------- light choices = the enums


def test_choices_equal_their_enums():
    from railvti.contact.irregularity import preset_names
    from railvti.mesh.trackmesh import Boundary, MeshPreset

    from railvti.analysis.static import LoadPoint
    from railvti.config import ModelKind, RunConfig
    from railvti.presets import PRESETS
    from railvti.sweep import PAIRS

    assert choices.MODEL_PAIRS == tuple(PAIRS)
    assert choices.MODEL_KINDS == tuple(m.value for m in ModelKind)
    assert choices.MESH_PRESETS == tuple(m.value for m in MeshPreset)
    assert choices.DEFAULT_MESH_PRESET == MeshPreset.DEFAULT.value
    assert choices.BOUNDARIES == tuple(b.value for b in Boundary)
    assert choices.LOAD_POINTS == tuple(p.value for p in LoadPoint)
    assert choices.IRREGULARITY_PRESETS == preset_names()
    assert choices.PARAMETER_PRESETS == tuple(PRESETS)
    default = inspect.signature(RunConfig.from_preset).parameters["name"].default
    assert choices.DEFAULT_PARAMETER_PRESET == default


def test_parser_offers_the_choices():
    from railvti.cli import build_parser

    parser = build_parser()
    for mesh in choices.MESH_PRESETS:
        assert parser.parse_args(["static", "--mesh", mesh]).mesh == mesh
        assert parser.parse_args(["mesh", "--preset", mesh, "--out", "x"]).preset == mesh
    args = parser.parse_args(["receptance", "--out", "x", "--infinite", *choices.BOUNDARIES])
    assert args.infinite == list(choices.BOUNDARIES)
    for point in choices.LOAD_POINTS:
        assert parser.parse_args(["static", "--point", point]).point == point
    for model in choices.MODEL_KINDS:
        assert parser.parse_args(["run", "--model", model, "--out", "x"]).model == model
    with pytest.raises(SystemExit):
        parser.parse_args(["static", "--mesh", "no-such-mesh"])


# ---------------------------------------------------------------- the run's figures


def test_decimate_keeps_every_bin_extreme():
    from railvti.output.plots import decimate_minmax

    rng = np.random.default_rng(3)
    n, columns = 100_003, 500
    x = np.linspace(0.0, 2.0, n)
    y = rng.standard_normal(n)
    y[12_345] = 40.0  # an isolated spike
    y[77_777] = -35.0
    xd, yd = decimate_minmax(x, y, columns)
    assert len(xd) <= 4 * columns
    assert np.all(np.diff(xd) > 0)  # original order, no duplicates
    assert (xd[0], xd[-1], yd[0], yd[-1]) == (x[0], x[-1], y[0], y[-1])
    assert yd.max() == 40.0 and yd.min() == -35.0
    # each bin's maximum and minimum are kept exactly
    b = np.minimum((x / 2.0 * columns).astype(int), columns - 1)
    bd = np.minimum((xd / 2.0 * columns).astype(int), columns - 1)
    starts = np.flatnonzero(np.r_[True, b[1:] != b[:-1]])
    np.testing.assert_array_equal(
        np.maximum.reduceat(y, starts), [yd[bd == k].max() for k in range(columns)]
    )
    np.testing.assert_array_equal(
        np.minimum.reduceat(y, starts), [yd[bd == k].min() for k in range(columns)]
    )
    # kept samples are samples of the line
    np.testing.assert_array_equal(yd, y[np.searchsorted(x, xd)])


def test_decimate_leaves_short_lines_alone():
    from railvti.output.plots import decimate_minmax

    x = np.arange(2000.0)
    y = np.sin(x)
    xd, yd = decimate_minmax(x, y, 500)
    assert xd is x and yd is y


def _fake_result(n: int = 700) -> types.SimpleNamespace:
    """The attributes plot_result reads, with signals of the run's kinds."""
    rng = np.random.default_rng(0)
    t = np.arange(n) * 2e-4
    wave = np.sin(2 * np.pi * 30 * t)
    return types.SimpleNamespace(
        time=t,
        dt=2e-4,
        config={"speed_kmh": 300.0, "irregularity": "D11"},
        contact_force=85e3 * (1 + 0.3 * wave[:, None] + 0.05 * rng.standard_normal((n, 4))),
        pad_force=30e3 * np.abs(wave[:, None] + 0.1 * rng.standard_normal((n, 5))),
        pad_x=np.array([44.1, 44.7, 45.3, 45.9, 46.5]),
        contact_force_labels=[f"wheel {j}" for j in range(1, 5)],
        pad_force_labels=[f"sleeper at {x}m" for x in (44.1, 44.7, 45.3, 45.9, 46.5)],
        rail_acceleration=300 * rng.standard_normal(n),
        rail_acceleration_band=20 * wave,
        acceleration_band_hz=500.0,
        rail_x=45.0,
        bogie_displacement=-0.085 + 0.003 * wave,
        bogie_acceleration=10 * wave,
    )


def _pixels(path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGBA"))


def test_reused_figure_draws_the_same_pixels_as_fresh_ones(tmp_path):
    from railvti.output.plots import _history_figures, plot_history_and_spectrum, plot_result

    r = _fake_result()
    paths = plot_result(r, tmp_path)
    assert [p.name for p in paths] == [
        "bogie_displacement.png",
        "bogie_acceleration.png",
        "contact_force.png",
        "pad_force.png",
        "rail_acceleration.png",
    ]
    for path, (name, kw) in zip(paths, _history_figures(r), strict=True):
        fresh = plot_history_and_spectrum(path=tmp_path / f"fresh_{name}", **kw)
        np.testing.assert_array_equal(_pixels(path), _pixels(fresh), err_msg=name)


@pytest.mark.parametrize("level", [3e-6, 1.5e-3, 0.45, 37.0, 1234.5, -98765.4, 2.5e7])
def test_history_figure_text_stays_inside_and_apart(level):
    """Tick labels of every length (fixed layout, or tight_layout beyond its budget):
    no text leaves the figure, the panels' texts do not overlap, nor the title."""
    from railvti.output.plots import _HistoryFigure

    t = np.arange(600) * 2e-4
    y = level * (1.0 + 0.01 * np.sin(2 * np.pi * 40 * t)) - 0.3 * level * np.cos(9 * t)
    fig = _HistoryFigure().draw(
        t,
        [y, 0.9 * y],
        ["a", "b"],
        2e-4,
        "quantity (unit)",
        "A title as long as the run's titles (300.0 km/h, D11)",
    )
    renderer = fig.canvas.get_renderer()
    a1, a2 = fig.axes
    b1, b2 = a1.get_tightbbox(renderer), a2.get_tightbbox(renderer)
    title = fig._suptitle.get_window_extent(renderer)
    for bb in (b1, b2, title):
        assert bb.x0 >= -0.5 and bb.y0 >= -0.5
        assert bb.x1 <= fig.bbox.x1 + 0.5 and bb.y1 <= fig.bbox.y1 + 0.5
    assert b1.x1 <= b2.x0
    assert title.y0 >= max(b1.y1, b2.y1)
