"""Guards of a run: warnings where a legal input makes the answer doubtful, and a
stop, saying where, when the state leaves the model's range."""

import dataclasses
import logging

import numpy as np
import pytest
import railvti.fem.hht as hht
from test_studies import short_config

from railvti.analysis import transient
from railvti.analysis.transient import MAX_DISPLACEMENT_M, run
from railvti.config import CHOPRA_DT_OVER_T, RunConfig, plausibility_warnings
from railvti.errors import SimulationError


def with_sim(cfg, **kw):
    return cfg.replace(simulation=dataclasses.replace(cfg.simulation, **kw))


def test_time_steps_too_coarse_for_the_output_band_are_warned():
    cfg = short_config()
    assert plausibility_warnings(cfg) == []  # the paper's 0.2 ms and 500 Hz: dt/T = 0.1
    assert cfg.simulation.dt * cfg.output.acceleration_band_hz == pytest.approx(CHOPRA_DT_OVER_T)
    (w,) = plausibility_warnings(with_sim(cfg, dt=5e-4))
    assert "dt/T = 0.25 > 0.1" in w and "use dt <= 0.0002 s" in w
    (w,) = plausibility_warnings(with_sim(cfg, dt=1e-2))
    assert "Nyquist" in w and "50 Hz" in w


def test_the_warning_reaches_the_summary_and_the_log(caplog):
    with caplog.at_level(logging.WARNING, logger="railvti.analysis.transient"):
        r = run(with_sim(short_config(), dt=1e-2))
    (w,) = [w for w in r.summary()["warnings"] if "Nyquist" in w]
    assert w in caplog.text


def test_a_pad_of_one_newton_per_metre_stops_at_the_static_start():
    cfg = short_config()
    cfg = cfg.replace(track=dataclasses.replace(cfg.track, pad_stiffness=1.0))
    with pytest.raises(
        SimulationError,
        match=r"static deflection of the track of .* m "
        r"\(> 1 m\) at step 0 \(t = 0 s, leading "
        r"wheel at x = .*check the track's stiff",
    ):
        run(cfg)


def test_a_soft_vehicle_sagging_far_is_no_divergence(monkeypatch):
    """The vehicle's DOFs count from unloaded springs: a secondary suspension a
    sixteenth as stiff sags the car body by over 5 m (0.41 m with the preset's), far
    beyond :data:`MAX_DISPLACEMENT_M`; the guard measures from the static start, and
    the run goes through."""
    guard = transient._guard
    vehicle_peaks = []  # the largest |u| of the vehicle's DOFs, step by step

    def recording_guard(model, i, st, u0):
        vehicle_peaks.append(float(np.max(np.abs(st.u[model.n_track :]))))
        return guard(model, i, st, u0)

    monkeypatch.setattr(transient, "_guard", recording_guard)
    cfg = short_config()
    cfg = cfg.replace(vehicle=dataclasses.replace(cfg.vehicle, k2v=cfg.vehicle.k2v / 16))
    r = run(cfg)
    assert np.all(np.isfinite(r.contact_force))
    assert len(vehicle_peaks) == r.steps + 1  # the static start (step 0) and every step
    # every step's state lies beyond the limit as counted from unloaded springs
    assert min(vehicle_peaks) > 5 * MAX_DISPLACEMENT_M


def test_a_non_finite_state_stops_the_run_where_it_happens(monkeypatch):
    """A NaN injected into the state at step 5 (as a diverging integration would
    leave it) stops the run there, naming the step, the time and the position."""
    real = hht.HHT.step_many
    calls = []

    def step_many(self, states, loads, couplings, **options):
        new = real(self, states, loads, couplings, **options)
        calls.append(1)
        if len(calls) == 5:
            new[0].u[3] = np.nan
        return new

    monkeypatch.setattr(hht.HHT, "step_many", step_many)
    with pytest.raises(SimulationError, match=r"non-finite state at step 5 \(t = 0\.001 s"):
        run(short_config())


def test_the_winkler_critical_speed_is_the_least_phase_speed_of_the_beam_waves():
    """v_cr = (4 k EI / m^2)^(1/4) is the minimum over wavenumbers of the phase speed
    omega / kappa of an Euler beam on a Winkler foundation, omega^2 = (EI kappa^4 + k) / m."""
    from railvti.track.critical import winkler_critical_speed

    cfg = RunConfig()
    t, r = cfg.track, cfg.rail
    k = 1.0 / (1 / t.pad_stiffness + 1 / t.ballast_stiffness + 1 / t.subgrade_stiffness)
    k /= t.sleeper_spacing
    m = r.density * r.area + (t.half_sleeper_mass + t.ballast_mass) / t.sleeper_spacing
    kappa = np.geomspace(0.01, 10.0, 200_001)
    phase = np.sqrt((r.E * r.I_vertical * kappa**4 + k) / m) / kappa
    # the grid's spacing (3.5e-5 relative) puts its minimum within 1e-8 of the true one
    assert winkler_critical_speed(t, r) == pytest.approx(phase.min(), rel=1e-6)


@pytest.mark.parametrize("nu", [0.2, 0.3, 0.45])
def test_the_rayleigh_wave_speed_solves_the_rayleigh_equation(nu):
    """Viktorov's approximation against the root of (2 - x^2)^2 = 4 sqrt(1 - x^2 cs^2/cp^2)
    sqrt(1 - x^2), x = c_R / c_s; Viktorov quotes it within 0.5 % for 0 <= nu <= 0.5."""
    from railvti.fem.materials import ElasticMaterial
    from scipy.optimize import brentq

    from railvti.track.critical import rayleigh_wave_speed

    mat = ElasticMaterial(90e6, nu, 1800.0)
    cs = np.sqrt(mat.E / (2 * (1 + nu)) / mat.density)
    r2 = (1 - 2 * nu) / (2 * (1 - nu))  # cs^2 / cp^2

    def rayleigh(x):
        return (2 - x * x) ** 2 - 4 * np.sqrt(1 - r2 * x * x) * np.sqrt(1 - x * x)

    x = brentq(rayleigh, 0.5, 0.999)
    assert rayleigh_wave_speed(mat) == pytest.approx(x * cs, rel=5e-3)


def test_speeds_above_the_critical_speed_and_profiles_longer_than_the_run_are_warned():
    from railvti.config import ModelKind
    from railvti.model import build_model

    assert plausibility_warnings(RunConfig(speed_kmh=360.0)) == []
    (w,) = plausibility_warnings(RunConfig(speed_kmh=600.0))
    assert "above the 2D track's critical speed" in w and "(579 km/h)" in w
    assert plausibility_warnings(RunConfig(model=ModelKind.THREE_D, speed_kmh=360.0)) == []
    (w,) = plausibility_warnings(RunConfig(model=ModelKind.THREE_D, speed_kmh=480.0))
    assert "Rayleigh wave speed of the subgrade (462 km/h)" in w
    # the default 2D run sees 46 m of its profile; the short one 22.5 m, less than 25 m
    assert build_model(RunConfig()).warnings() == []
    (w,) = build_model(short_config()).warnings()
    assert "travel 22.5 m" in w and "(25 m)" in w and "lengthen track.length" in w
