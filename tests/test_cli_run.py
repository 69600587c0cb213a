"""The run, static, receptance and modes commands end to end, on a short track."""

import json

import meshio
import pytest

from railvti.cli import main

# every wheel passes the monitored pads (34.8-37.2 m) after the 0.1 s lead-in
SHORT = """
speed_kmh = 300
irregularity = "D12"
[track]
length = 66.0
[simulation]
end_margin = 5.0
[output]
monitor_x = 36.0
"""


@pytest.fixture()
def short_toml(tmp_path):
    p = tmp_path / "run.toml"
    p.write_text(SHORT)
    return p


def test_run_writes_every_file(tmp_path, short_toml, capsys):
    out = tmp_path / "out"
    assert (
        main(
            ["run", "--config", str(short_toml), "--out", str(out), "--quiet", "--vtk-every", "200"]
        )
        == 0
    )
    names = {p.name for p in out.iterdir()}
    expected = {
        "summary.json",
        "history.csv",
        "spectra.csv",
        "track.pvd",
        "contact_force.png",
        "pad_force.png",
        "rail_acceleration.png",
        "bogie_displacement.png",
        "bogie_acceleration.png",
    }
    assert expected <= names
    s = json.loads((out / "summary.json").read_text())
    summary = s["summary"]
    assert s["config"]["irregularity"] == "D12"
    assert set(summary["contact_force_N"]) == {f"wheel_{j}" for j in range(1, 5)}
    for w in summary["contact_force_N"].values():
        assert w["daf"] == pytest.approx(w["max"] / w["static"])
    header = (out / "history.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["time_s", "position_m", "contact_force_w1_N"]
    assert len((out / "history.csv").read_text().splitlines()) == summary["steps"] + 2
    mesh = meshio.read(out / "track_000001.vtu")
    assert "displacement_m" in mesh.point_data
    assert "contact-force DAF" in capsys.readouterr().out


def test_unknown_config_key_is_one_line_exit_2(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text("[track]\npad_stifness = 1e8\n")
    assert main(["run", "--config", str(p), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pad_stifness" in err[0] and "pad_stiffness" in err[0]


def test_static_receptance_modes_commands(tmp_path, capsys):
    assert main(["static", "--out", str(tmp_path / "s")]) == 0
    assert "mm" in capsys.readouterr().out
    assert (
        main(
            [
                "receptance",
                "--fmin",
                "50",
                "--fmax",
                "100",
                "--df",
                "2",
                "--out",
                str(tmp_path / "r"),
            ]
        )
        == 0
    )
    rec = json.loads((tmp_path / "r" / "summary.json").read_text())
    # the first track resonance (74 Hz) lies inside the 50-100 Hz window
    assert any(60 < p < 90 for p in rec["peaks_hz"])
    lines = (tmp_path / "r" / "receptance.csv").read_text().splitlines()
    assert lines[0] == "frequency_hz,receptance_m_per_n,phase_rad"
    capsys.readouterr()
    assert main(["modes", "--vehicle", "2d", "--json"]) == 0
    freqs = json.loads(capsys.readouterr().out)
    # Table 1 of the paper: 0.79107 and 5.59980 Hz (5 digits published)
    assert sorted(freqs.values()) == pytest.approx([0.79107, 5.59980], rel=1e-5)


def test_static_3d_mesh_options_reach_the_model(tmp_path, capsys):
    faces = ["left_side", "right_side", "bottom", "start_end", "finish_end"]
    rc = main(
        [
            "static",
            "--model",
            "3d",
            "--mesh",
            "coarse",
            "--length",
            "6",
            "--infinite",
            *faces,
            "--out",
            str(tmp_path),
        ]
    )
    assert rc == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["mesh_preset"] == "coarse" and s["length_m"] == 6.0
    # infinite ends stiffen a 6 m track against free ends (measured 1.266 vs 1.316 mm, 4 %):
    # the option reached the model; 0.1 % is far above round-off and far below the effect
    rc = main(["static", "--model", "3d", "--mesh", "coarse", "--length", "6"])
    free = float(capsys.readouterr().out.split("(midspan): ")[-1].split(" mm")[0])
    assert free > s["deflection_under_load_m"] * 1e3 * 1.001
    # a shallower subgrade box stiffens the track: the option reached the model
    rc = main(
        ["static", "--model", "3d", "--mesh", "coarse", "--length", "6", "--subgrade-depth", "1.5"]
    )
    shallow = float(capsys.readouterr().out.split("(midspan): ")[-1].split(" mm")[0])
    assert shallow < free * 0.999
    # a length that is not whole bays: one line naming the length, exit code 2
    assert main(["static", "--model", "3d", "--mesh", "coarse", "--length", "6.1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "6.1" in err[0] and "sleeper spacings" in err[0]


@pytest.mark.parametrize("command", ["run", "paper"])
def test_smooth_means_no_irregularity_in_run_and_paper(command, capsys):
    from railvti.cli import build_parser
    from railvti.cli._common import case_overrides

    parser = build_parser()
    args = parser.parse_args([command, "--smooth", "--out", "x"])
    assert case_overrides(args) == {"irregularity": "smooth"}
    with pytest.raises(SystemExit):
        parser.parse_args([command, "--smooth", "--profile", "D11", "--out", "x"])
    assert "not allowed with argument --smooth" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("options", "named"),
    [
        (["--profile", "D99"], "--profile (key 'irregularity'): unknown irregularity profile"),
        (["--length", "3"], "--length (key 'track.length'): 3.0 m leaves no travel"),
        (
            ["--model", "3d", "--infinite", "bottom", "bottom"],
            "--infinite (key 'track3d.infinite_boundaries'): expected each face once",
        ),
    ],
)
def test_a_bad_option_value_is_reported_as_the_option(tmp_path, capsys, options, named):
    """The value came from the command line: the one-line error names the option (and
    the key it sets), not the TOML key alone."""
    assert main(["run", *options, "--out", str(tmp_path / "o")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(f"railvti run: error: {named}"), line
    assert not (tmp_path / "o").exists()


def test_a_bad_toml_value_is_reported_as_the_key(tmp_path, capsys):
    """The same values from a file name the key; an option given beside a bad file does
    not take the file's error."""
    p = tmp_path / "run.toml"
    p.write_text("[track]\nlength = 3.0\n")
    assert main(["run", "--config", str(p), "--out", str(tmp_path / "o")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("railvti run: error: key 'track.length': 3.0 m leaves no travel")
    p.write_text("[track]\nlength = -3.0\n")
    assert main(["run", "--config", str(p), "--length", "30", "--out", str(tmp_path / "o")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line == f"railvti run: error: {p}: key 'track.length': expected a value > 0, got -3.0"
