"""Which 2D ballast model the paper's Fig. 5 belongs to (the preset's choice)."""

import numpy as np

from railvti.analysis.receptance import receptance2d
from railvti.analysis.static import LoadPoint
from railvti.config import RunConfig
from railvti.track.track2d import BallastMass, Track2DOptions

FREQS = np.arange(20.0, 400.0, 1.0)


def _first_two(ballast):
    cfg = RunConfig(track2d=Track2DOptions(ballast_mass=ballast))
    return receptance2d(cfg, frequencies=FREQS).peaks_hz[:2]


def test_massless_ballast_reproduces_the_paper_and_discrete_does_not():
    paper = np.array([74.0, 290.0])
    massless = _first_two(BallastMass.NONE)
    discrete = _first_two(BallastMass.DISCRETE)
    # 5 %: the tolerance on the paper's receptance peaks
    np.testing.assert_allclose(massless, paper, rtol=0.05)
    # Table 3's 646 kg as a point mass moves both peaks far below the paper's
    # (measured 47 and 127 Hz): more than 25 % off, so it is not the paper's model
    assert np.all(np.abs(discrete / paper - 1) > 0.25)


def test_sleeper_point_has_the_same_low_peaks():
    cfg = RunConfig()
    mid = receptance2d(cfg, frequencies=FREQS).peaks_hz[:2]
    above = receptance2d(cfg, LoadPoint.SLEEPER, frequencies=FREQS).peaks_hz[:2]
    # the rail-sleeper and rail-on-pad modes are global: 1 Hz resolution
    np.testing.assert_allclose(above, mid, atol=1.0)


def test_resonances_per_band_refine_the_detected_peaks():
    # 2D: the three resonances are clear maxima, so the band pick and detect_peaks find the
    # same ones; the parabola refines the 1 Hz samples, staying within half a step
    res = receptance2d(RunConfig(), frequencies=np.arange(20.0, 1400.0, 1.0))
    r = res.resonances_hz
    assert list(r) == ["first", "second", "pinned_pinned"]
    np.testing.assert_allclose(list(r.values()), res.peaks_hz[:3], atol=0.5)
    # the refined values against a 0.05 Hz sweep around each peak: a quarter of the 1 Hz
    # step (log|H| is not a parabola over +-1 Hz at the sharper pinned-pinned peak; 0.15 Hz)
    for f0 in r.values():
        fine = receptance2d(RunConfig(), frequencies=np.arange(f0 - 2.0, f0 + 2.0, 0.05))
        assert abs(fine.frequency[np.argmax(fine.amplitude)] - f0) < 0.25
    assert res.summary()["resonances_hz"] == r
