"""Property-based tests of bad input (hypothesis): every invalid number of a run
configuration, in a TOML file given to the CLI, exits 2 with one line naming the key,
before any work; valid perturbations run or fail cleanly, never with a traceback."""

import dataclasses
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from railvti.cli import main
from railvti.config import RunConfig
from railvti.configio import BOUNDS

#: sections of RunConfig whose numbers are fuzzed
SECTIONS = ("vehicle", "track", "rail", "hertz", "simulation", "output", "track3d")


def numeric_fields() -> list[tuple[str, str, dict[str, float], object]]:
    """(section, key, declared bounds, default) of every number of the sections."""
    base = RunConfig()
    out = []
    for section in SECTIONS:
        obj = getattr(base, section)
        for f in dataclasses.fields(obj):
            v = getattr(obj, f.name)
            bounds = {k: b for k, b in f.metadata.items() if k in BOUNDS}
            if v is None and bounds:  # optional numbers (track.length)
                v = 1.0
            is_number = isinstance(v, int | float) and not isinstance(v, bool)
            is_vector = isinstance(v, tuple) and v and all(isinstance(x, float) for x in v)
            if (is_number or is_vector) and f.init:
                out.append((section, f.name, bounds, v))
    return out


FIELDS = numeric_fields()


def outside(bounds: dict[str, float]) -> list[float]:
    """Values outside declared bounds, and the non-finite ones."""
    bad = [math.nan, math.inf, -math.inf]
    for kind, b in bounds.items():
        bad += {"gt": [b, b - 1.0], "ge": [b - 1.0], "lt": [b, b + 1.0], "le": [b + 1.0]}[kind]
    return bad


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return (
            "nan"
            if math.isnan(v)
            else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
        )
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return f'"{v}"'
    return "[" + ", ".join(toml_value(x) for x in v) + "]"


@st.composite
def invalid_entry(draw):
    section, key, bounds, default = draw(st.sampled_from(FIELDS))
    kind = draw(st.sampled_from(["number", "type"]))
    if kind == "type":
        value = draw(
            st.sampled_from(
                ["stiff", True, [1.0, 2.0]] if not isinstance(default, tuple) else ["stiff", 1.0]
            )
        )
    else:
        bad = draw(st.sampled_from(outside(bounds)))
        if isinstance(default, int) and math.isfinite(bad):
            bad = int(bad) if float(int(bad)) == bad else bad
        if isinstance(default, tuple):
            i = draw(st.integers(0, len(default) - 1))
            value = list(default)
            value[i] = bad
        else:
            value = bad
    return section, key, value


#: the number of invalid cases tried (reported in the closing note)
N_INVALID = 300


@settings(
    max_examples=N_INVALID,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(entry=invalid_entry())
def test_every_invalid_number_exits_2_naming_its_key(entry, tmp_path_factory, capsys):
    section, key, value = entry
    d = tmp_path_factory.mktemp("fuzz")
    f = d / "run.toml"
    f.write_text(f"[{section}]\n{key} = {toml_value(value)}\n")
    out = d / "out"
    try:
        rc = main(["run", "--config", str(f), "--out", str(out), "--quiet"])
    except SystemExit as exc:  # pragma: no cover - argparse: not expected here
        rc = exc.code
    err = capsys.readouterr().err.strip()
    assert rc == 2, (section, key, value, err)
    assert len(err.splitlines()) == 1, err
    assert f"'{section}.{key}" in err, (section, key, value, err)  # the dotted key, quoted
    assert not out.exists()


#: geometry that other keys must agree with (whole bays, the monitored pad, the box)
GEOMETRY = {
    "length",
    "sleeper_spacing",
    "bogie_distance",
    "wheelset_distance",
    "stress_angle_deg",
    "ballast_depth",
    "sleeper_width",
    "effective_half_sleeper_length",
    "nu",
    "shear_coefficient",
}


@st.composite
def valid_entry(draw):
    section, key, spec, default = draw(
        st.sampled_from(
            [
                f
                for f in FIELDS
                if f[0] in ("vehicle", "track", "rail", "hertz")
                and isinstance(f[3], float)
                and f[3] > 0
                and f[1] not in GEOMETRY
            ]
        )
    )
    return section, key, default * draw(st.floats(0.5, 2.0))


SHORT = (
    "[track]\nlength = 50.4\n[simulation]\nend_margin = 4.0\n"
    "[output]\nmonitor_x = 24.3\nn_pads = 1\nlead_in = 0.0\n"
)


@pytest.mark.slow
@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(entry=valid_entry())
def test_valid_perturbations_run_or_fail_cleanly(entry, tmp_path_factory, capsys):
    """A mass, stiffness, damping or modulus of the vehicle, track, rail or contact
    between half and twice its value: the passage runs (on the 2D track, 50 m)."""
    section, key, value = entry
    d = tmp_path_factory.mktemp("valid")
    f = d / "run.toml"
    text = SHORT.replace(f"[{section}]\n", f"[{section}]\n{key} = {value!r}\n")
    f.write_text(text if f"{key} =" in text else text + f"[{section}]\n{key} = {value!r}\n")
    rc = main(["run", "--config", str(f), "--out", str(d / "out"), "--quiet", "--no-plots"])
    err = capsys.readouterr().err.strip()
    assert rc == 0, (section, key, value, err)
    assert (d / "out" / "summary.json").exists()
