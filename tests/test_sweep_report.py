"""The 2D-vs-3D report of a sweep (railvti.sweep_report, ``railvti compare``)."""

import csv
import json

import numpy as np
import pytest
from test_studies import short_config
from test_sweep import read_rows

from railvti.analysis.transient import run
from railvti.cli import main
from railvti.paper_case import CONTACT_FREQUENCY, case_figures
from railvti.sweep import Study, SweepOptions, run_sweep
from railvti.sweep_report import compare_sweep, load_sweep_cases, vehicle_track_split

SPEEDS = (200.0, 280.0, 360.0)


@pytest.fixture(scope="module")
def keys() -> list[str]:
    """The compared quantities, from a real run."""
    return list(case_figures(run(short_config().replace(irregularity="smooth"))))


def write_sweep(folder, records) -> None:
    """A sweep folder as railvti.sweep writes it, from (pair, speed, figures)."""
    (folder / "cases").mkdir(parents=True)
    (folder / "sweep.json").write_text(json.dumps({"code_version": "synthetic"}))
    rows = []
    for pair, speed, figures in records:
        name = f"{pair}_D11_{speed:g}kmh"
        (folder / "cases" / name).mkdir()
        row = {
            "case": name,
            "status": "ok",
            "pair": pair,
            "profile": "D11",
            "speed_kmh": speed,
            "digest": f"digest of {name}",
        }
        (folder / "cases" / name / "case.json").write_text(
            json.dumps(
                {
                    "pair": pair,
                    "varied": {},
                    "figures": figures,
                    "digest": row["digest"],
                    "row": row,
                }
            )
        )
        rows.append(row)
    with open(folder / "cases.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def figures(keys, base: float, **over) -> dict:
    f = dict.fromkeys(keys, base)
    f["spectral resolution 1/T (Hz)"] = 0.5
    f.update(over)
    return f


def findings(md: str) -> dict[str, str]:
    """The verdict of each finding of report.md: its bold title -> agrees/differs."""
    out = {}
    for line in md.splitlines():
        if not line.startswith("- **"):
            continue
        if "**agrees**" in line:
            out[line.split("**")[1]] = "agrees"
        elif "**differs**" in line:
            out[line.split("**")[1]] = "differs"
    return out


def test_the_verdicts_follow_the_numbers(tmp_path, keys):
    """Data built to agree with each finding of the paper, then to contradict each."""
    sleeper = "contact force at sleeper passing, leading wheelset, amplitude (kN)"
    daf = "contact-force DAF, all wheels"
    agree, differ = tmp_path / "agree", tmp_path / "differ"
    # amplitudes 20 % apart, frequencies equal, the sleeper peak stronger in 2D, DAFs 5 %
    write_sweep(
        agree,
        [
            (
                m,
                v,
                figures(
                    keys,
                    10.0,
                    **{
                        sleeper: 5.0 if m == "2d" else 4.0,
                        daf: 1.5 if m == "2d" else 1.575,
                        CONTACT_FREQUENCY: 80.0,
                        "bogie dominant frequency (Hz)": 5.0,
                        **(
                            {}
                            if m == "2d"
                            else {k: 12.0 for k in keys if "kN" in k and k != sleeper}
                        ),
                    },
                ),
            )
            for m in ("2d", "3d")
            for v in SPEEDS
        ],
    )
    # amplitudes equal, frequencies 50 % apart, the sleeper peak stronger in 3D, DAFs 20 %
    write_sweep(
        differ,
        [
            (
                m,
                v,
                figures(
                    keys,
                    10.0,
                    **{
                        sleeper: 4.0 if m == "2d" else 5.0,
                        daf: 1.5 if m == "2d" else 1.8,
                        CONTACT_FREQUENCY: 80.0 if m == "2d" else 120.0,
                        "bogie dominant frequency (Hz)": 4.0 if m == "2d" else 6.0,
                    },
                ),
            )
            for m in ("2d", "3d")
            for v in SPEEDS
        ],
    )
    titles = (
        "Amplitudes differ more than frequencies",
        "The sleeper-passing peak is stronger in 2D",
        "The 2D model predicts the dynamic increments with sufficient accuracy",
    )
    for folder, verdict in ((agree, "agrees"), (differ, "differs")):
        paths = compare_sweep(folder, plots=False)
        got = findings(paths[0].read_text())
        assert {t: got[t] for t in titles} == dict.fromkeys(titles, verdict), folder.name
        assert paths[1].read_text().startswith("<!DOCTYPE html>")


def test_the_vehicle_and_track_parts_add_up(tmp_path, keys):
    daf = "contact-force DAF, all wheels"
    values = {"2d": 1.0, "3d-on-2d": 1.5, "2d-on-3d": 1.2, "3d": 2.0}
    write_sweep(
        tmp_path,
        [(m, v, figures(keys, 3.0, **{daf: x})) for m, x in values.items() for v in SPEEDS],
    )
    split = vehicle_track_split(load_sweep_cases(tmp_path))
    d = split[daf]
    # vehicle: (1.5 - 1.0 + 2.0 - 1.2) / 2, track: (1.2 - 1.0 + 2.0 - 1.5) / 2
    assert (d["total"], d["vehicle"], d["track"]) == pytest.approx((1.0, 0.65, 0.35), abs=1e-15)
    assert split["railpad DAF, monitored pads"]["total"] == 0.0
    md = compare_sweep(tmp_path, plots=False)[0].read_text()
    assert "What comes from the vehicle and what from the track" in md
    assert f"| {daf} | 1 | 2 | 1 | 0.65 | 0.35 | 65 % |" in md


def test_report_of_a_real_sweep_and_its_cli(tmp_path, capsys):
    study = Study(
        short_config(),
        SweepOptions(pairs=("2d", "3d-on-2d"), speeds_kmh=(250.0, 330.0), profiles=("D11",)),
    )
    run_sweep(study, tmp_path, scheduler="serial")
    assert main(["compare", str(tmp_path), "--against", "3d-on-2d"]) == 0
    assert "report.html" in capsys.readouterr().out
    md = (tmp_path / "report.md").read_text()
    rows = {
        (r["pair"], float(r["speed_kmh"])): float(r["contact_force_daf_max"])
        for r in read_rows(tmp_path / "cases.csv")
    }
    for v in (250.0, 330.0):
        a, b = rows[("2d", v)], rows[("3d-on-2d", v)]
        assert f"| D11 | {v:g} | {a:.4g} | {b:.4g} | {b / a:.4g} |" in md
    page = (tmp_path / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 3
    assert (tmp_path / "report_ratios.png").exists()
    # the default comparison needs 3d cases; a folder that is no sweep
    assert main(["compare", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "no complete case of pair '3d'" in err and len(err.strip().splitlines()) == 1
    assert main(["compare", str(tmp_path / "cases")]) == 2
    assert "not a sweep folder" in capsys.readouterr().err
    assert main(["compare", str(tmp_path), "--against", "2d"]) == 2
    assert "must differ" in capsys.readouterr().err
    # a case folder rewritten by another study is not this sweep's
    meta = tmp_path / "cases" / "2d_D11_250kmh" / "case.json"
    meta.write_text(meta.read_text().replace(rows_digest(tmp_path, "2d_D11_250kmh"), "other"))
    assert main(["compare", str(tmp_path), "--against", "3d-on-2d"]) == 2
    assert "holds another run than cases.csv" in capsys.readouterr().err


def rows_digest(folder, case) -> str:
    return next(r["digest"] for r in read_rows(folder / "cases.csv") if r["case"] == case)


@pytest.mark.slow
def test_all_four_pairs_through_the_cli_on_the_coarse_3d_track(tmp_path, capsys):
    """``railvti envelope --pairs all`` on a short coarse 3D track, then ``railvti
    compare``: the report splits every difference and the parts add up."""
    base = short_config()
    f = tmp_path / "study.toml"
    f.write_text(
        f"[track]\nlength = {base.track.length}\n"
        '[track3d]\nmesh = "coarse"\n'
        "[simulation]\ndt = 1e-3\nend_margin = 4.0\n"
        "[output]\nmonitor_x = 24.3\nn_pads = 1\nlead_in = 0.0\n"
        '[sweep]\nspeeds_kmh = [330]\nprofiles = ["D11"]\n'
    )
    out = tmp_path / "sweep"
    assert (
        main(
            [
                "envelope",
                "--config",
                str(f),
                "--pairs",
                "all",
                "--scheduler",
                "serial",
                "--out",
                str(out),
                "--quiet",
            ]
        )
        == 0
    )
    assert "4 cases: 4 run" in capsys.readouterr().out
    assert main(["compare", str(out)]) == 0
    md = (out / "report.md").read_text()
    assert "What comes from the vehicle and what from the track" in md
    split = vehicle_track_split(load_sweep_cases(out))
    for k, d in split.items():
        assert d["vehicle"] + d["track"] == pytest.approx(
            d["total"], rel=1e-12, abs=1e-12 * abs(d["2d"])
        ), k
        assert np.isfinite(d["total"]), k
