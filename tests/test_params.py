"""Derived parameters of the nguyen2014 preset against the paper's published values.

The derived values are computed from the Table 3 inputs by the paper's
formulas; the references are the numbers the paper publishes (Table 1,
Table 3, text), so each comparison is an independent check of both the
formula implementation and the stored inputs. Where the paper publishes no
formula value (Eq. 3, 4 and the wheel load; Table 3 lists other values for
m_ba and k_c), the reference is the formula written out below with the
Table 3 inputs, independently of :mod:`railvti.track.params`.
"""

from __future__ import annotations

import json
import math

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

# Table 3 inputs of Eq. 3, 4 and 6 (SI), typed from the paper
RHO_B, H_B, L_S, L_B, L_E, PHI_B = 1800.0, 0.4, 0.6, 0.3, 0.95, math.radians(35.0)
E_F, K_B = 90e6, 100e6
# Table 3 masses (kg) of the static wheel load, and the vehicle's g (m/s^2)
M_C, M_B, M_W, GRAVITY = 53_500.0, 3_500.0, 1_800.0, 9.81


def eq3_ballast_mass() -> float:
    """Eq. 3, ballast vibrating mass under one half sleeper (kg).

    m_ba = rho_b [l_b h_b (l_e + h_b t) + l_e (h_b^2 - h_0^2) t + 4/3 (h_b^3 - h_0^3) t^2]
    with t = tan(phi_b), h_0 = h_b - (l_s - l_b) / (2 t).
    """
    t = math.tan(PHI_B)
    h0 = H_B - (L_S - L_B) / (2 * t)
    return RHO_B * (
        L_B * H_B * (L_E + H_B * t) + L_E * (H_B**2 - h0**2) * t + 4 / 3 * (H_B**3 - h0**3) * t**2
    )


def eq4_subgrade_stiffness() -> float:
    """Eq. 4: k_c = l_s (l_e + 2 h_b t) E_f."""
    return L_S * (L_E + 2 * H_B * math.tan(PHI_B)) * E_F


def eq6_ballast_modulus() -> float:
    """Eq. 6: E_b = (a1 + a2) / (a1 a2) k_b."""
    t = math.tan(PHI_B)
    a1 = 2 * (L_E - L_B) * t / math.log((L_E * L_S) / (L_B * (L_E + L_S - L_B)))
    a2 = L_S * (L_S - L_B + 2 * L_E + 2 * H_B * t) * t / (L_B - L_S + 2 * H_B * t)
    return (a1 + a2) / (a1 * a2) * K_B


#: 1e-12 relative: the same closed form evaluated in double precision in another
#: order; no subtraction loses more than a digit (h_0 = 0.19 m against h_b = 0.4 m,
#: the logarithm's argument is 1.52), so only a few ulps of round-off can differ
FORMULA_RTOL = 1e-12

# Published facts: name -> (value in SI, relative tolerance, justification)
FACTS = {
    # Eq. 15, text: "9.351e10 N/m^3/2", 4 significant digits -> half a unit of the 4th digit
    "hertz_coefficient": (9.351e10, 0.0005e10 / 9.351e10),
    # Eq. 6, Table 3: E_b = 68.44 MN/m^2; the formula gives 68.434, 0.6 of a unit of the
    # last printed digit below it (the paper's rounding): one unit of that digit
    "ballast_modulus": (68.44e6, 0.01e6 / 68.44e6),
    # Eq. 7, text: alpha = 23.445 (5 digits) -> half a unit of the last digit
    "rayleigh_alpha": (23.445, 0.0005 / 23.445),
    # Eq. 7, text: beta = 9.9502e-5 (5 digits) -> half a unit of the last digit
    "rayleigh_beta": (9.9502e-5, 0.00005e-5 / 9.9502e-5),
    # Eq. 5, Table 3: c_b = 0.0253 MN s/m (3 digits) -> half a unit of the last digit
    "ballast_damping": (25.3e3, 0.05e3 / 25.3e3),
    # Eq. 5, Table 3: c_c = 0.0455 MN s/m (3 digits) -> half a unit of the last digit
    "subgrade_damping": (45.5e3, 0.05e3 / 45.5e3),
    # Table 1 (5 digits); 0.1 %: the paper's eigen-solver and rounding are unknown
    "car_body_frequency": (0.79107, 1e-3),
    "bogie_frequency": (5.59980, 1e-3),
}

# Formula values the paper does not publish: name -> (independent evaluation, rtol)
FORMULAS = {
    # Eq. 3 (Table 3 itself lists 646 kg)
    "ballast_mass": (eq3_ballast_mass(), FORMULA_RTOL),
    # Eq. 4 (Table 3 itself lists 80 MN/m)
    "subgrade_stiffness": (eq4_subgrade_stiffness(), FORMULA_RTOL),
    # Eq. 6 (Table 3 prints it rounded, see FACTS)
    "ballast_modulus": (eq6_ballast_modulus(), FORMULA_RTOL),
    # (M_c + 2 M_b + 4 M_w) g / 8 (the paper quotes other loads, see the note)
    "static_wheel_load": ((M_C + 2 * M_B + 4 * M_W) * GRAVITY / 8, FORMULA_RTOL),
}

#: every checked value: (name, reference, rtol)
CHECKS = [(n, v, r) for n, (v, r) in FACTS.items()] + [(n, v, r) for n, (v, r) in FORMULAS.items()]


@pytest.fixture(scope="module")
def quantities():
    return {q.name: q for q in derived_quantities(get_preset("nguyen2014"))}


def test_all_facts_are_reported(quantities):
    assert set(FACTS) | set(FORMULAS) <= set(quantities)


@pytest.mark.parametrize("name", sorted(FACTS))
def test_derived_value_matches_published(quantities, name):
    value, rtol = FACTS[name]
    # tolerance: see the justification next to each entry of FACTS
    np.testing.assert_allclose(quantities[name].derived, value, rtol=rtol)


@pytest.mark.parametrize("name", sorted(FORMULAS))
def test_derived_value_matches_independent_formula(quantities, name):
    value, rtol = FORMULAS[name]
    # tolerance: FORMULA_RTOL, round-off of two evaluations of one closed form
    np.testing.assert_allclose(quantities[name].derived, value, rtol=rtol)


def test_table_values_and_honest_notes(quantities):
    q = quantities["ballast_mass"]
    assert q.table == 646.0
    assert f"{eq3_ballast_mass():.1f} kg" in q.note and "646 kg" in q.note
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
        ({"dt": 0.0}, "preset 'x': key 'dt': expected a positive time step, got 0.0"),
        ({"dt": float("nan")}, "preset 'x': key 'dt': expected a positive time step, got nan"),
        (
            {"hht_alpha": -0.4},
            r"preset 'x': key 'hht_alpha': expected a value in \[-1/3, 0\], got -0.4",
        ),
        (
            {"hht_alpha": 0.05},
            r"preset 'x': key 'hht_alpha': expected a value in \[-1/3, 0\], got 0.05",
        ),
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
    for name, value, rtol in CHECKS:
        entry = data[name]
        assert set(entry) >= {"table", "derived", "unit"}
        # same tolerances as the FACTS and FORMULAS tests (JSON is SI, full precision)
        np.testing.assert_allclose(entry["derived"], value, rtol=rtol)
    assert data["ballast_mass"]["table"] == 646.0
    assert data["static_wheel_load"]["table"] is None
    assert data["hertz_coefficient"]["unit"] == "N/m^1.5"


def test_cli_params_table(capsys):
    assert railvti.cli.main(["params", "--preset", "nguyen2014"]) == 0
    out = capsys.readouterr().out
    header = out.splitlines()[1].split()
    assert header == ["quantity", "symbol", "table", "formula", "unit", "equation"]
    assert "Notes:" in out and f"{eq3_ballast_mass():.2f}" in out and "MN/m" in out


def test_cli_params_unknown_preset_exits_2(capsys):
    assert railvti.cli.main(["params", "--preset", "nope"]) == 2
    assert "unknown preset 'nope'" in capsys.readouterr().err
