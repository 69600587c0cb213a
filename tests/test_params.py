"""Derived parameters of the nguyen2014 preset against the paper's published values.

The derived values are computed from the Table 3 inputs by the paper's
formulas; the references are the numbers the paper publishes (Table 1,
Table 3, text), so each comparison is an independent check of both the
formula implementation and the stored inputs.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from railvti.fem.damping import RayleighDamping, rayleigh_coefficients, rayleigh_ratio
from railvti.fem.errors import FemError
from railvti.vehicle.eighth_car import EighthCar

import railvti.cli
from railvti.configio import from_mapping, to_mapping
from railvti.errors import ConfigError
from railvti.presets import (
    BallastMass,
    Preset,
    derived_quantities,
    get_preset,
)

# Published facts: name -> (value in SI, relative tolerance, justification)
FACTS = {
    # Eq. 15, text: "9.351e10 N/m^3/2", 4 significant digits -> half a unit of the 4th digit
    "hertz_coefficient": (9.351e10, 0.0005e10 / 9.351e10),
    # Eq. 6, Table 3 gives 68.44 but the formula gives 68.43(4) MN/m^2: check the 4 digits
    "ballast_modulus": (68.43e6, 0.005e6 / 68.43e6),
    # Eq. 7, text: alpha = 23.445 (5 digits) -> half a unit of the last digit
    "rayleigh_alpha": (23.445, 0.0005 / 23.445),
    # Eq. 7, text: beta = 9.9502e-5 (5 digits) -> half a unit of the last digit
    "rayleigh_beta": (9.9502e-5, 0.00005e-5 / 9.9502e-5),
    # Eq. 5, Table 3: c_b = 0.0253 MN s/m (3 digits) -> half a unit of the last digit
    "ballast_damping": (25.3e3, 0.05e3 / 25.3e3),
    # Eq. 5, Table 3: c_c = 0.0455 MN s/m (3 digits) -> half a unit of the last digit
    "subgrade_damping": (45.5e3, 0.05e3 / 45.5e3),
    # Eq. 3 with Table 3 inputs: 483.7 kg (4 digits; Table 3 itself lists 646 kg)
    "ballast_mass": (483.7, 0.05 / 483.7),
    # Eq. 4 with Table 3 inputs: 81.5 MN/m (3 digits; Table 3 lists 80 MN/m)
    "subgrade_stiffness": (81.5e6, 0.05e6 / 81.5e6),
    # (M_c + 2 M_b + 4 M_w) g / 8 = 83.0 kN (3 digits)
    "static_wheel_load": (83.0e3, 0.05e3 / 83.0e3),
    # Table 1 (5 digits); 0.1 %: the paper's eigen-solver and rounding are unknown
    "car_body_frequency": (0.79107, 1e-3),
    "bogie_frequency": (5.59980, 1e-3),
}


@pytest.fixture(scope="module")
def quantities():
    return {q.name: q for q in derived_quantities(get_preset("nguyen2014"))}


def test_all_facts_are_reported(quantities):
    assert set(FACTS) <= set(quantities)


@pytest.mark.parametrize("name", sorted(FACTS))
def test_derived_value_matches_published(quantities, name):
    value, rtol = FACTS[name]
    # tolerance: see the justification next to each entry of FACTS
    np.testing.assert_allclose(quantities[name].derived, value, rtol=rtol)


def test_table_values_and_honest_notes(quantities):
    q = quantities["ballast_mass"]
    assert q.table == 646.0
    assert "483.7 kg" in q.note and "646 kg" in q.note
    assert "ballast_mass='none'" in q.note and "74/290/1065 Hz" in q.note
    assert quantities["subgrade_stiffness"].table == 80e6
    assert quantities["static_wheel_load"].table is None
    assert "84.86 kN" in quantities["static_wheel_load"].note
    for q in quantities.values():
        assert q.unit and q.equation
        if q.table is not None:
            # every published value within 26 % (the largest gap, m_ba) of its formula
            assert abs(q.relative_difference) < 0.26


def test_eighth_car_frequencies_against_closed_form(quantities):
    v = get_preset("nguyen2014").vehicle
    mc, mb, k2, k1 = v.car_mass / 8, v.bogie_mass / 4, v.k2v / 2, v.k1v
    # independent reference: det(K - w^2 M) = 0 with K = [[k2, -k2], [-k2, k1 + k2]],
    # M = diag(mc, mb) is the quadratic a w^4 + b w^2 + c = 0, solved in closed form
    a, b, c = mc * mb, -(mc * (k1 + k2) + mb * k2), k1 * k2
    root = np.sqrt(b * b - 4 * a * c)
    w2 = np.array([(-b - root) / (2 * a), (-b + root) / (2 * a)])
    f = np.sqrt(w2) / (2 * np.pi)
    # 1e-10 relative: both are direct double-precision solutions of a well-separated
    # pair of eigenvalues (w2[1] / w2[0] ~ 50, no cancellation in either root)
    np.testing.assert_allclose(EighthCar(v).fixed_wheel_frequencies(), f, rtol=1e-10)
    # the preset's Table 1 values come from the vehicle's method
    derived = [quantities["car_body_frequency"].derived, quantities["bogie_frequency"].derived]
    np.testing.assert_allclose(derived, f, rtol=1e-10)


def test_preset_contents():
    p = get_preset("nguyen2014")
    assert p.dt == 0.2e-3
    assert p.hht_alpha == -0.05
    assert (p.track.rayleigh_alpha, p.track.rayleigh_beta) == (23.445, 9.9502e-5)
    assert p.speeds_kmh == tuple(float(v) for v in range(200, 361, 20))
    # SI inside: 360 km/h = 100 m/s; 1e-12 relative: round-off of the 1/3.6 factor
    np.testing.assert_allclose(p.speeds[-1], 100.0, rtol=1e-12)
    assert p.ballast_mass is BallastMass.NONE


def test_preset_round_trips_through_configio():
    p = get_preset("nguyen2014")
    assert from_mapping(Preset, to_mapping(p)) == p


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"dt": 0.0}, "preset 'x': dt must be > 0, got 0.0"),
        ({"dt": float("nan")}, "preset 'x': dt must be > 0, got nan"),
        ({"hht_alpha": -0.4}, r"preset 'x': hht_alpha must lie in \[-1/3, 0\], got -0.4"),
        ({"hht_alpha": 0.05}, r"preset 'x': hht_alpha must lie in \[-1/3, 0\], got 0.05"),
        ({"speeds_kmh": (200.0, 0.0)}, "preset 'x': speeds must be > 0 km/h"),
    ],
)
def test_preset_rejects_bad_integration_parameters(kwargs, message):
    with pytest.raises(ConfigError, match=message) as info:
        Preset(name="x", **kwargs)
    if "speeds_kmh" not in kwargs:
        # the check itself is the integrator's (railvti.fem.hht)
        assert isinstance(info.value.__cause__, FemError)


def test_unknown_preset_names_valid_ones():
    with pytest.raises(ConfigError, match="unknown preset 'nguyen'.*'nguyen2014'"):
        get_preset("nguyen")


def test_rayleigh_ratio_hits_xi_at_band_edges_and_minimum_inside():
    alpha, beta = rayleigh_coefficients(0.1, 125.0, 1885.0)
    # 1e-12: Eq. 7 is exact at the two frequencies; only round-off remains
    np.testing.assert_allclose(rayleigh_ratio(alpha, beta, [125.0, 1885.0]), 0.1, rtol=1e-12)
    # the ratio is below xi strictly inside the band (minimum at sqrt(alpha/beta))
    inside = rayleigh_ratio(alpha, beta, np.linspace(130.0, 1880.0, 50))
    assert np.all(inside < 0.1)
    with pytest.raises(FemError):
        rayleigh_coefficients(0.1, 1885.0, 125.0)


def test_rayleigh_matrix_data_on_element_and_assembled_arrays():
    rng = np.random.default_rng(0)
    M = rng.random((4, 3, 3))
    K = rng.random((4, 3, 3))
    d = RayleighDamping(alpha=2.0, beta=0.5)
    # 1e-15: one multiply-add per entry
    np.testing.assert_allclose(d.matrix_data(M, K), 2.0 * M + 0.5 * K, rtol=1e-15)
    np.testing.assert_allclose(
        d.matrix_data(M.ravel(), K.ravel()), (2.0 * M + 0.5 * K).ravel(), rtol=1e-15
    )
    with pytest.raises(FemError):
        d.matrix_data(M, K[:2])


def test_cli_params_json_reproduces_facts(capsys):
    assert railvti.cli.main(["params", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    for name, (value, rtol) in FACTS.items():
        entry = data[name]
        assert set(entry) >= {"table", "derived", "unit"}
        # same tolerances as test_derived_value_matches_published (JSON is SI, full precision)
        np.testing.assert_allclose(entry["derived"], value, rtol=rtol)
    assert data["ballast_mass"]["table"] == 646.0
    assert data["static_wheel_load"]["table"] is None
    assert data["hertz_coefficient"]["unit"] == "N/m^1.5"


def test_cli_params_table(capsys):
    assert railvti.cli.main(["params", "--preset", "nguyen2014"]) == 0
    out = capsys.readouterr().out
    header = out.splitlines()[1].split()
    assert header == ["quantity", "symbol", "table", "formula", "unit", "equation"]
    assert "Notes:" in out and "483.71" in out and "MN/m" in out


def test_cli_params_unknown_preset_exits_2(capsys):
    assert railvti.cli.main(["params", "--preset", "nope"]) == 2
    assert "unknown preset 'nope'" in capsys.readouterr().err
