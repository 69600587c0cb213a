"""railvti.analysis.convergence: resonance picking and the convergence study (small)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from railvti.cli import main as cli_main
from railvti.signals import RESONANCE_BANDS, band_peaks


def _sdof_sum(f, modes):
    """|H| of a sum of damped single-DOF receptances (m/N)."""
    H = np.zeros(f.size, complex)
    for fn, zeta, k in modes:
        r = f / fn
        H += 1.0 / (k * (1 - r**2 + 2j * zeta * r))
    return np.abs(H)


def test_band_peaks_find_the_most_prominent_resonance_per_band():
    f = np.arange(20.0, 1400.0, 2.0)
    # three well separated resonances plus a weak ripple in the first band
    modes = [(74.3, 0.3, 1.2e8), (112.0, 0.02, 3e10), (273.1, 0.15, 2e8), (1051.7, 0.01, 2e9)]
    pk = band_peaks(f, _sdof_sum(f, modes))
    assert set(pk) == set(RESONANCE_BANDS)
    # reference: the maximum of |H| in each band on a 0.01 Hz grid
    fd = np.arange(20.0, 1400.0, 0.01)
    Hd = _sdof_sum(fd, modes)
    for name, (lo, hi) in RESONANCE_BANDS.items():
        sel = (fd >= lo) & (fd < hi)
        # the ripple at 112 Hz is a local maximum too, but far less prominent than the
        # broad resonance, whose maximum is pulled to ~61 Hz by its stiffer neighbours
        if name == "first":
            sel &= fd < 100.0
        ref = fd[sel][np.argmax(Hd[sel])]
        # 2 Hz samples: the parabola through three samples of log|H| finds a sharp peak
        # to a fraction of the step (0.3 Hz) and the broad first one (zeta 0.3, an
        # asymmetric top) to 1 Hz
        assert pk[name] == pytest.approx(ref, abs=1.0 if name == "first" else 0.3), name
    # a band without a local maximum reports nan
    mono = band_peaks(f, 1.0 / f)
    assert all(np.isnan(v) for v in mono.values())


@pytest.mark.slow
def test_convergence_cli_writes_table_and_curves(tmp_path, capsys):
    # coarse vs default on a 6 m track in 2 Hz steps: the files and the table, ~1 min
    rc = cli_main(
        [
            "convergence",
            "--meshes",
            "coarse",
            "default",
            "--length",
            "6",
            "--fmin",
            "40",
            "--fmax",
            "1300",
            "--df",
            "2",
            "--out",
            str(tmp_path),
        ]
    )
    assert rc == 0
    out = capsys.readouterr().out
    assert out.startswith("| resonance | coarse (Hz) | default (Hz) |")
    data = json.loads((tmp_path / "convergence.json").read_text())
    assert data["meshes"] == ["coarse", "default"] and data["length_m"] == 6.0
    pp = [data["peaks_hz"][m]["pinned_pinned"] for m in data["meshes"]]
    # the pinned-pinned resonance is a rail property: the soil mesh moves it < 2 %
    assert abs(pp[1] - pp[0]) / pp[1] < 0.02
    dh = data["receptance_change_to_finest"]["coarse"]
    assert set(dh) == set(RESONANCE_BANDS) and all(v >= 0 for v in dh.values())
    curves = np.loadtxt(tmp_path / "convergence.csv", delimiter=",", skiprows=1)
    # the curve change is the largest ratio of the two written curves in the band
    sel = (curves[:, 0] >= 800.0) & (curves[:, 0] < 1400.0)
    ratio = np.max(np.abs(curves[sel, 1] / curves[sel, 2] - 1.0))
    assert dh["pinned_pinned"] == pytest.approx(ratio, rel=1e-6)
    assert curves.shape[1] == 3 and np.all(curves[:, 1:] > 0)
    assert (tmp_path / "convergence.png").stat().st_size > 0


def test_study_changes_table_and_strict_json(tmp_path):
    from railvti.analysis.convergence import ConvergenceStudy

    f = np.arange(20.0, 1400.0, 0.5)
    base = [(74.0, 0.1, 1e8), (273.0, 0.1, 2e8), (1050.0, 0.02, 2e9)]
    # the "fine" mesh: every resonance 3 % lower (a stiffness 6 % lower)
    finer = [(fn * 0.97, z, k) for fn, z, k in base]
    amps = np.vstack([_sdof_sum(f, base), _sdof_sum(f, finer)])
    st = ConvergenceStudy(
        ("default", "fine"),
        30.0,
        f,
        amps,
        [band_peaks(f, a) for a in amps],
        [{"dofs": 1}, {"dofs": 8}],
    )
    (ch,) = st.changes()
    # each peak of |H| moves with its natural frequency; its neighbours shift it by less
    # than 0.1 % of the 3 % (separated, lightly damped modes)
    for v in ch.values():
        assert v == pytest.approx(-0.03, abs=1e-3)
    (dh,) = st.curve_changes()
    assert all(v > 0.03 for v in dh.values())  # a 3 % shift of a peak changes |H| more
    # a resonance missing on one mesh: nan in Python, null in strict JSON
    st.peaks[1]["first"] = float("nan")
    data = json.loads(json.dumps(st.summary(), allow_nan=False))
    assert data["peaks_hz"]["fine"]["first"] is None
    assert data["change_to_finest"]["default"]["first"] is None
    table = st.markdown_table().splitlines()
    assert table[0] == "| resonance | default (Hz) | fine (Hz) | default → fine |"
    assert table[3].startswith("| second |") and table[3].endswith("| -3.0% |")
    paths = st.to_dir(tmp_path, plots=False)
    assert [p.name for p in paths] == ["convergence.json", "convergence.csv", "convergence.md"]


@pytest.mark.parametrize(
    "kw, key",
    [
        ({"meshes": ("default", "finest")}, "meshes"),
        ({"boundaries": ("bottom", "top")}, "boundaries"),
    ],
)
def test_unknown_mesh_or_face_is_a_config_error_naming_the_argument(kw, key):
    """Checked before any model is built: the message names the argument, the bad value
    and the accepted ones."""
    from railvti.analysis.convergence import receptance_convergence
    from railvti.errors import ConfigError

    with pytest.raises(
        ConfigError, match=rf"^argument '{key}': expected one of .*got str '(finest|top)'"
    ):
        receptance_convergence(**kw)


def test_study_warns_where_it_replaces_the_configurations_length_and_faces(caplog):
    """The study sets the track's length and the faces with infinite elements itself; a
    configuration that set others is told so (a logged warning), the default one is not."""
    import logging

    from railvti.mesh.trackmesh import Boundary

    from railvti.analysis.convergence import receptance_convergence
    from railvti.config import RunConfig, Track3DOptions
    from railvti.errors import ConfigError
    from railvti.track.params import TrackParams

    cfg = RunConfig(
        track=TrackParams(length=48.0),
        track3d=Track3DOptions(infinite_boundaries=(Boundary.BOTTOM,)),
    )
    # one mesh: refused after the warning, before any model is built
    with caplog.at_level(logging.WARNING, logger="railvti.analysis.convergence"):
        with pytest.raises(ConfigError, match="at least two meshes"):
            receptance_convergence(cfg, meshes=("coarse",), length=6.0)
        (record,) = caplog.records
        assert "track.length = 48 m by 6 m" in record.message
        assert "track3d.infinite_boundaries = ['bottom'] by ['left_side'" in record.message
        caplog.clear()
        with pytest.raises(ConfigError, match="at least two meshes"):
            receptance_convergence(RunConfig(), meshes=("coarse",), length=6.0)
        assert not caplog.records


def test_convergence_help_says_what_it_replaces(capsys):
    with pytest.raises(SystemExit):
        cli_main(["convergence", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "[track] length and [track3d] infinite_boundaries are replaced" in text
