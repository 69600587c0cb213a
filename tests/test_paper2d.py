"""2D results against the paper (Nguyen, Goicolea & Galbadon 2014), Figs. 15-18.

The figure data are not in the text we have; what is used:

* Fig. 17a (2D contact-force DAF envelope over the profiles D11-D13,
  200-360 km/h): an approximate reading of the plot spans roughly 1.2-1.8.
  This is a reading, not a tabulated value, hence the wide band.
* The text (Figs. 15-16, 2D, profile D13): peak rail acceleration 167 m/s^2 at
  200 km/h and 306 m/s^2 at 360 km/h.

The irregularity realisations cannot be the paper's: its random phases are not
published, so peak values of single runs can only agree within the spread
between realisations.
"""

import numpy as np
import pytest

from railvti.analysis.transient import run
from railvti.config import RunConfig

#: approximate reading of the paper's Fig. 17a, 2D envelope (see module docstring)
DAF_ENVELOPE_READING = (1.2, 1.8)

#: paper text, 2D model, D13 profile (m/s^2)
RAIL_ACCELERATION_PAPER = {200: 167.0, 360: 306.0}


def test_contact_force_daf_300kmh_d11_in_paper_envelope():
    r = run(RunConfig(speed_kmh=300, irregularity="D11"))
    daf = r.contact_force.max() / r.static_wheel_load  # Eq. 16
    lo, hi = DAF_ENVELOPE_READING
    # band: the envelope read off Fig. 17a (approximate), no finer claim possible
    assert lo <= daf <= hi
    # the pads see less amplification than the contact (paper Fig. 18 vs 17)
    pad_daf = r.pad_force.max() / r.static_pad_force
    assert 1.0 < pad_daf < daf


@pytest.fixture(scope="module")
def d13_runs():
    return {v: run(RunConfig(speed_kmh=v, irregularity="D13")) for v in (200, 360)}


def test_rail_acceleration_grows_with_speed(d13_runs):
    # the paper: "very sensitive to the vehicle speed", 167 -> 306 m/s^2 (x 1.83)
    lo, hi = d13_runs[200], d13_runs[360]
    assert hi.summary()["rail_acceleration_peak_m_s2"] > lo.summary()["rail_acceleration_peak_m_s2"]
    assert np.abs(hi.rail_acceleration).max() > np.abs(lo.rail_acceleration).max()


@pytest.mark.xfail(
    strict=True,
    reason=(
        "measured on the default mesh (4 el./bay, dt = 0.2 ms), D13: peak rail acceleration "
        "low-passed at the paper's 500 Hz band is 29 / 95 m/s^2 at 200 / 360 km/h "
        "(paper 167 / 306); unfiltered it is 312 / 524 m/s^2 but not converged (content near "
        "and above the 1.08 kHz pinned-pinned resonance; 1115 / 1531 m/s^2 with 16 el./bay at "
        "dt = 0.1 ms); low-passed at 1 kHz it is 146 / 264 and converged (133 / 236 at 8 and "
        "16 el./bay). Which band the paper's figure shows is not stated"
    ),
)
@pytest.mark.parametrize("speed_kmh", [200, 360])
def test_rail_acceleration_d13_magnitude(speed_kmh, d13_runs):
    peak = d13_runs[speed_kmh].summary()["rail_acceleration_peak_m_s2"]
    ref = RAIL_ACCELERATION_PAPER[speed_kmh]
    # +-40 %: different D13 realisations (unpublished phases); seeds 1-4 spread
    # about +-10 % at 200 km/h and +-25 % at 360 km/h
    assert abs(peak / ref - 1) < 0.4
