"""Tests of railvti.configio: nested dataclasses from mappings and TOML."""

from __future__ import annotations

import enum
import re
from dataclasses import dataclass, field, replace
from typing import Optional

import numpy as np
import pytest
from railvti.vehicle.params import VehicleParams

from railvti.configio import from_mapping, load_toml, to_mapping
from railvti.errors import ConfigError
from railvti.track.params import TrackParams


class Law(enum.Enum):
    HERTZ = "hertz"
    LINEAR = "linear"


@dataclass(frozen=True)
class Solver:
    dt: float = 1e-3
    steps: int = 10
    verbose: bool = False
    law: Law = Law.HERTZ


@dataclass(frozen=True)
class Run:
    name: str = "run"
    vehicle: VehicleParams = field(default_factory=VehicleParams)
    track: TrackParams = field(default_factory=TrackParams)
    solver: Solver = field(default_factory=Solver)
    speeds: tuple[float, ...] = (200.0, 300.0)
    seed: Optional[int] = None  # noqa: UP045 - Optional[] spelling is under test
    amplitude: float | None = None


@dataclass(frozen=True)
class Required:
    x: float


def test_round_trip_default_and_modified():
    base = Run()
    changed = replace(
        base,
        name="other",
        vehicle=replace(base.vehicle, k1v=1.0e6, car_inertia=(1.0, 2.0, 3.0)),
        solver=Solver(dt=2e-4, steps=3, verbose=True, law=Law.LINEAR),
        speeds=(250.0,),
        seed=7,
        amplitude=0.5,
    )
    for obj in (base, changed):
        data = to_mapping(obj)
        assert from_mapping(Run, data) == obj
    data = to_mapping(changed)
    # tuples become lists and enums their values: plain TOML-like data
    assert data["vehicle"]["car_inertia"] == [1.0, 2.0, 3.0]
    assert data["speeds"] == [250.0]
    assert data["solver"]["law"] == "linear"


def test_partial_mapping_keeps_defaults_and_accepts_int_for_float():
    run = from_mapping(Run, {"track": {"pad_stiffness": 120_000_000}, "solver": {"law": "linear"}})
    assert run.track.pad_stiffness == 120e6
    assert isinstance(run.track.pad_stiffness, float)
    assert run.track.ballast_stiffness == TrackParams().ballast_stiffness
    assert run.solver.law is Law.LINEAR
    assert run.vehicle == VehicleParams()


def test_unknown_key_suggests_close_match():
    with pytest.raises(ConfigError) as info:
        from_mapping(Run, {"track": {"pad_stifness": 1.0}}, where="run.toml")
    msg = str(info.value)
    assert msg == "run.toml: unknown key 'track.pad_stifness' (did you mean 'pad_stiffness'?)"


def test_unknown_top_level_key_without_close_match_lists_keys():
    with pytest.raises(ConfigError, match=r"unknown key 'zzz'.*has keys: name, vehicle"):
        from_mapping(Run, {"zzz": 1})


def test_wrong_type_names_key_path_expected_and_got():
    with pytest.raises(ConfigError) as info:
        from_mapping(Run, {"vehicle": {"k1v": "abc"}}, where="run.toml")
    assert str(info.value) == (
        "run.toml: key 'vehicle.k1v': expected a number (float), got str 'abc'"
    )


@pytest.mark.parametrize(
    ("data", "fragment"),
    [
        ({"solver": {"steps": 1.5}}, "key 'solver.steps': expected an integer (int), got float"),
        ({"solver": {"steps": True}}, "key 'solver.steps': expected an integer (int), got bool"),
        ({"solver": {"verbose": 1}}, "key 'solver.verbose': expected a boolean"),
        ({"solver": {"dt": True}}, "key 'solver.dt': expected a number (float), got bool"),
        ({"name": 3}, "key 'name': expected a string (str), got int 3"),
        ({"track": 3}, "key 'track': expected a table (TrackParams), got int 3"),
        ({"speeds": 3.0}, "key 'speeds': expected an array"),
        ({"speeds": [1.0, "x"]}, "key 'speeds[1]': expected a number (float), got str 'x'"),
        (
            {"vehicle": {"car_inertia": [1.0, 2.0]}},
            "key 'vehicle.car_inertia': expected an array of 3 items",
        ),
        ({"seed": "x"}, "key 'seed': expected an integer (int), got str 'x'"),
        ({"amplitude": "x"}, "key 'amplitude': expected a number (float)"),
    ],
)
def test_type_errors(data, fragment):
    with pytest.raises(ConfigError) as info:
        from_mapping(Run, data)
    assert fragment in str(info.value)


def test_optional_accepts_none_and_value():
    assert from_mapping(Run, {"seed": None, "amplitude": None}) == Run()
    run = from_mapping(Run, {"seed": 3, "amplitude": 2})
    assert run.seed == 3 and run.amplitude == 2.0


def test_enum_by_value_and_bad_value():
    assert from_mapping(Solver, {"law": "hertz"}).law is Law.HERTZ
    with pytest.raises(ConfigError) as info:
        from_mapping(Run, {"solver": {"law": "herz"}})
    msg = str(info.value)
    assert "key 'solver.law': expected one of 'hertz', 'linear' (Law), got str 'herz'" in msg
    assert "(did you mean 'hertz'?)" in msg


def test_missing_required_key():
    with pytest.raises(ConfigError, match=r"missing key 'x' \(float\)"):
        from_mapping(Required, {})


def test_load_toml(tmp_path):
    path = tmp_path / "run.toml"
    path.write_text(
        'name = "toml"\n'
        "speeds = [200, 220.5]\n"
        "[vehicle]\n"
        "k1v = 9.0e5\n"
        "car_inertia = [1.0, 2, 3.0]\n"
        "[track]\n"
        "pad_stiffness = 1.2e8\n"
        "[solver]\n"
        'law = "linear"\n'
        "steps = 5\n",
        encoding="utf-8",
    )
    run = load_toml(Run, path)
    assert run.name == "toml"
    assert run.speeds == (200.0, 220.5)
    assert run.vehicle.k1v == 9.0e5
    assert run.vehicle.car_inertia == (1.0, 2.0, 3.0)
    assert run.track.pad_stiffness == 1.2e8
    assert run.solver == Solver(steps=5, law=Law.LINEAR)


def test_load_toml_errors_name_the_file(tmp_path):
    bad_key = tmp_path / "bad.toml"
    bad_key.write_text("[vehicle]\nk1v = 'abc'\n", encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_toml(Run, bad_key)
    expected = f"{bad_key}: key 'vehicle.k1v': expected a number (float), got str 'abc'"
    assert str(info.value) == expected

    broken = tmp_path / "broken.toml"
    broken.write_text("[vehicle\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="invalid TOML"):
        load_toml(Run, broken)
    with pytest.raises(ConfigError, match="cannot read"):
        load_toml(Run, tmp_path / "missing.toml")


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "+nan"])
def test_non_finite_numbers_are_refused_with_their_key(tmp_path, value):
    """TOML has nan and inf; no option of railvti means either."""
    f = tmp_path / "nan.toml"
    f.write_text(f"[vehicle]\nk1v = {value}\n", encoding="utf-8")
    with pytest.raises(
        ConfigError,
        match=r"key 'vehicle\.k1v': expected a finite number, "
        r"got float (nan|inf|-inf)",
    ):
        load_toml(Run, f)


@pytest.mark.parametrize(
    ("toml", "message"),
    [
        ("[track]\npad_stiffness = 0", "key 'track.pad_stiffness': expected a value > 0, got 0.0"),
        ("[track]\npad_damping = -1", "key 'track.pad_damping': expected a value >= 0, got -1.0"),
        (
            "[vehicle]\ncar_inertia = [1e5, -1, 1e6]",
            "key 'vehicle.car_inertia': expected a value > 0, got -1.0",
        ),
        (
            "[track]\nstress_angle_deg = 90",
            "key 'track.stress_angle_deg': expected a value in (0, 90), got 90.0",
        ),
        ("[simulation]\nnewton_tol = 0", "key 'simulation.newton_tol': expected a value > 0"),
        ("seed = -3", "key 'seed': expected a value >= 0, got -3"),
    ],
)
def test_physical_ranges_are_checked_before_any_work(tmp_path, toml, message):
    """Values a model cannot mean (a zero pad stiffness, a negative inertia) are
    refused when the configuration is made, naming the key: not as a failed Newton
    or a singular factor later."""
    from railvti.config import load_config

    p = tmp_path / "run.toml"
    p.write_text(toml + "\n")
    with pytest.raises(ConfigError, match=re.escape(message)):
        load_config(p)


def test_python_api_gets_the_ranges_and_messages_of_a_file(tmp_path):
    """One check of the declared ranges: a configuration built in Python is refused
    with the message a TOML file gets (less the file name)."""
    from railvti.config import OutputOptions, RunConfig, load_config

    p = tmp_path / "run.toml"
    p.write_text("[output]\nlead_in = -0.5\n")
    with pytest.raises(ConfigError) as from_file:
        load_config(p)
    with pytest.raises(ConfigError) as from_python:
        RunConfig(output=OutputOptions(lead_in=-0.5))
    assert str(from_file.value) == f"{p}: {from_python.value}"
    assert str(from_python.value) == "key 'output.lead_in': expected a value >= 0, got -0.5"
    with pytest.raises(ConfigError, match=r"key 'speed_kmh': expected a value > 0, got 0"):
        RunConfig(speed_kmh=0)


def test_track3d_options_are_checked_as_configuration():
    """The [track3d] section raises ConfigError naming its key, as every section does;
    Python gives enumeration members (a value is refused with the member to use)."""
    from railvti.mesh.trackmesh import Boundary, MeshPreset

    from railvti.config import RunConfig, Track3DOptions

    with pytest.raises(ConfigError, match=r"key 'track3d\.infinite_boundaries': .*each face once"):
        Track3DOptions(infinite_boundaries=(Boundary.BOTTOM, Boundary.BOTTOM))
    with pytest.raises(ConfigError, match=r"key 'track3d\.half_width': expected a value > 0"):
        RunConfig(track3d=Track3DOptions(half_width=-1.0))
    with pytest.raises(
        ConfigError,
        match=r"key 'track3d\.mesh': expected a MeshPreset member, got str 'coarse' "
        r"\(e\.g\. MeshPreset\('coarse'\)\)",
    ):
        RunConfig(track3d=Track3DOptions(mesh="coarse"))
    with pytest.raises(ConfigError, match=r"key 'track3d\.infinite_boundaries': .*Boundary"):
        RunConfig(track3d=Track3DOptions(infinite_boundaries=(Boundary.BOTTOM, "left_side")))
    assert RunConfig(track3d=Track3DOptions(mesh=MeshPreset.COARSE)).track3d.mesh.value == "coarse"


def test_optional_enumeration_fields_hold_members_or_none():
    """A field typed ``Kind | None`` (no member as its default) is checked from its type:
    a string there would otherwise pass and compare unequal to every member."""
    from railvti.config import ModelKind, RunConfig

    with pytest.raises(ConfigError, match=r"key 'vehicle_model': expected a ModelKind member"):
        RunConfig(vehicle_model="3d")
    with pytest.raises(ConfigError, match=r"key 'track_model': expected a ModelKind member"):
        RunConfig(track_model="2d")
    cfg = RunConfig(vehicle_model=ModelKind.THREE_D, track_model=None)
    assert cfg.vehicle_kind is ModelKind.THREE_D


def test_non_dataclass_arguments_are_programming_errors():
    with pytest.raises(TypeError):
        from_mapping(dict, {})
    with pytest.raises(TypeError):
        to_mapping({"a": 1})


def test_track3d_section_round_trips_and_names_bad_faces(tmp_path):
    from railvti.mesh.trackmesh import Boundary, MeshPreset

    from railvti.config import RunConfig, load_config

    p = tmp_path / "run.toml"
    p.write_text(
        'model = "3d"\n[track]\nlength = 30.0\n[track3d]\nmesh = "coarse"\n'
        'infinite_boundaries = ["left_side", "right_side", "bottom", "start_end"]\n'
    )
    cfg = load_config(p)
    assert cfg.track3d.mesh is MeshPreset.COARSE and cfg.track.length == 30.0
    assert cfg.track3d.infinite_boundaries[-1] is Boundary.START_END
    assert RunConfig.from_mapping(cfg.to_mapping()) == cfg
    p.write_text('[track3d]\ninfinite_boundaries = ["left_side", "top"]\n')
    with pytest.raises(ConfigError, match=r"track3d\.infinite_boundaries\[1\].*top"):
        load_config(p)
    p.write_text("[track]\nlength = -6.0\n")
    with pytest.raises(ConfigError, match=r"key 'track\.length': expected a value > 0"):
        load_config(p)
    p.write_text("[track3d]\nsubgrade_depth = 0.0\n")
    with pytest.raises(ConfigError, match=r"key 'track3d\.subgrade_depth': expected a value > 0"):
        load_config(p)


def test_track_length_is_one_key_for_both_models(tmp_path):
    """[track] length is the track's length on the 2D and the 3D track; unset, each model
    takes its own (the paper's 90 m in 2D, the mesh preset's in 3D); the 3D-only key of
    before is refused, naming the key to use."""
    from railvti.config import ModelKind, load_config
    from railvti.model import track_length

    p = tmp_path / "run.toml"
    p.write_text('[track]\nlength = 48.0\n[track3d]\nmesh = "coarse"\n')
    cfg = load_config(p)
    for kind in ModelKind:
        assert track_length(cfg.as_model(kind)) == 48.0
    assert cfg.track3d.build_mesh(cfg.track).geometry.length == 48.0
    p.write_text('[track3d]\nmesh = "coarse"\n')
    cfg = load_config(p)
    assert track_length(cfg.as_model(ModelKind.TWO_D)) == 90.0
    assert track_length(cfg.as_model(ModelKind.THREE_D)) == 12.0  # the coarse preset's
    p.write_text("[track3d]\nlength = 48.0\n")
    with pytest.raises(
        ConfigError, match=r"unknown key 'track3d\.length' \(did you mean 'track\.length'\?\)"
    ):
        load_config(p)


def test_track3d_box_size_reaches_the_mesh(tmp_path):
    from railvti.config import load_config

    p = tmp_path / "run.toml"
    p.write_text('[track3d]\nmesh = "coarse"\nsubgrade_depth = 2.0\nhalf_width = 4.0\n')
    m = load_config(p).track3d.build_mesh()
    g = m.geometry
    assert g.subgrade_depth == 2.0 and g.half_width == 4.0
    assert m.points[:, 1].min() == pytest.approx(g.formation_y - 2.0, abs=1e-12)
    assert np.abs(m.points[:, 2]).max() == pytest.approx(4.0, abs=1e-12)


@pytest.mark.parametrize(
    ("toml", "message"),
    [
        ("dt = 0.0", "key 'simulation.dt': expected a positive time step, got 0.0"),
        ("dt = -1e-4", "key 'simulation.dt': expected a positive time step, got -0.0001"),
        ("hht_alpha = -0.5", "key 'simulation.hht_alpha': expected a value in [-1/3, 0], got -0.5"),
        ("hht_alpha = 0.1", "key 'simulation.hht_alpha': expected a value in [-1/3, 0], got 0.1"),
    ],
)
def test_simulation_dt_and_alpha_name_the_key(tmp_path, toml, message):
    from railvti.fem.errors import FemError

    from railvti.config import load_config

    p = tmp_path / "run.toml"
    p.write_text(f"[simulation]\n{toml}\n")
    with pytest.raises(ConfigError) as info:
        load_config(p)
    assert message in str(info.value)
    # the check itself is the integrator's (railvti.fem.hht), re-worded with the key
    assert isinstance(info.value.__cause__, FemError)


def test_simulation_accepts_the_alpha_range_ends():
    from railvti.config import SimulationOptions

    assert SimulationOptions(hht_alpha=0.0).hht_alpha == 0.0
    assert SimulationOptions(hht_alpha=-1 / 3).hht_alpha == -1 / 3


@pytest.mark.parametrize("length", [84.3, 1.2, 0.6])
def test_track_length_is_whole_bays_in_either_model(length):
    """[track] length is one key for both models, and both build whole sleeper bays
    (at least three): the configuration refuses another length, naming the key."""
    from railvti.config import RunConfig
    from railvti.track.params import TrackParams

    with pytest.raises(ConfigError, match=r"key 'track\.length': expected a whole number"):
        RunConfig(track=TrackParams(length=length))
    assert RunConfig(track=TrackParams(length=84.0)).track.length == 84.0
