"""Guards of a run: warnings where a legal input makes the answer doubtful, and a
stop, saying where, when the state leaves the model's range."""

import dataclasses
import logging

import numpy as np
import pytest
import railvti.fem.hht as hht
from test_studies import short_config

from railvti.analysis.transient import MAX_DISPLACEMENT_M, run
from railvti.config import CHOPRA_DT_OVER_T, plausibility_warnings
from railvti.errors import SimulationError


def with_sim(cfg, **kw):
    return cfg.replace(simulation=dataclasses.replace(cfg.simulation, **kw))


def test_time_steps_too_coarse_for_the_output_band_are_warned():
    cfg = short_config()
    assert plausibility_warnings(cfg) == []  # the paper's 0.2 ms and 500 Hz: dt/T = 0.1
    assert cfg.simulation.dt * cfg.output.acceleration_band_hz == pytest.approx(
        CHOPRA_DT_OVER_T)
    (w,) = plausibility_warnings(with_sim(cfg, dt=5e-4))
    assert "dt/T = 0.25 > 0.1" in w and "use dt <= 0.0002 s" in w
    (w,) = plausibility_warnings(with_sim(cfg, dt=1e-2))
    assert "Nyquist" in w and "50 Hz" in w


def test_the_warning_reaches_the_summary_and_the_log(caplog):
    with caplog.at_level(logging.WARNING, logger="railvti.analysis.transient"):
        r = run(with_sim(short_config(), dt=1e-2))
    (w,) = r.summary()["warnings"]
    assert "Nyquist" in w and w in caplog.text


def test_a_pad_of_one_newton_per_metre_stops_at_the_static_start():
    cfg = short_config()
    cfg = cfg.replace(track=dataclasses.replace(cfg.track, pad_stiffness=1.0))
    with pytest.raises(SimulationError, match=r"static deflection of the track of .* m "
                                              r"\(> 1 m\) at step 0 \(t = 0 s, leading "
                                              r"wheel at x = .*check the track's stiff"):
        run(cfg)


def test_a_soft_vehicle_sagging_far_is_no_divergence():
    """The vehicle's DOFs count from unloaded springs: a secondary suspension a
    sixteenth as stiff sags the car body by 16 x 0.40 m; the run goes through."""
    cfg = short_config()
    cfg = cfg.replace(vehicle=dataclasses.replace(cfg.vehicle, k2v=cfg.vehicle.k2v / 16))
    r = run(cfg)
    assert np.all(np.isfinite(r.contact_force))
    assert MAX_DISPLACEMENT_M < 16 * 0.40


def test_a_non_finite_state_stops_the_run_where_it_happens(monkeypatch):
    """A NaN injected into the state at step 5 (as a diverging integration would
    leave it) stops the run there, naming the step, the time and the position."""
    real = hht.HHT.step_many
    calls = []

    def step_many(self, states, loads, couplings):
        new = real(self, states, loads, couplings)
        calls.append(1)
        if len(calls) == 5:
            new[0].u[3] = np.nan
        return new

    monkeypatch.setattr(hht.HHT, "step_many", step_many)
    with pytest.raises(SimulationError, match=r"non-finite state at step 5 \(t = 0\.001 s"):
        run(short_config())
