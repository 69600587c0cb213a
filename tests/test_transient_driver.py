"""The one transient driver (railvti.analysis.transient) against the run before the re-layering.

``tests/data/run2d_before_relayering.npz`` holds the histories of two 2D runs
recorded at commit e58f918, before the driver, the coupled model and the
named channels replaced ``simulate.run2d`` (issue 10). The driver must give
the same numbers to round-off: the operations are the same, only the order of
a few sums changed (e.g. a pad force ``k u_s - k u_r`` instead of
``k (u_s - u_r)``), so agreement to 1e-9 of each signal's range is asked.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from railvti.config import RunConfig
from railvti.track.track2d import BallastMass, Track2DOptions

DATA = Path(__file__).parent / "data" / "run2d_before_relayering.npz"

CASES = {
    "d11_300": RunConfig(),
    "smooth_340_discrete": RunConfig(speed_kmh=340, irregularity="smooth",
                                     track2d=Track2DOptions(ballast_mass=BallastMass.DISCRETE)),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_driver_reproduces_the_recorded_2d_run(name):
    from railvti.analysis.transient import run

    ref = np.load(DATA)
    r = run(CASES[name])
    for key in ("contact_force", "pad_force", "rail_acceleration", "bogie_displacement",
                "bogie_acceleration", "time", "position"):
        want = ref[f"{name}/{key}"]
        got = getattr(r, key)
        assert got.shape == want.shape, key
        scale = np.ptp(want) if np.ptp(want) > 0 else np.max(np.abs(want))
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * scale, err_msg=key)
    assert r.static_wheel_load == pytest.approx(float(ref[f"{name}/static_wheel_load"]),
                                                rel=1e-12)
    assert r.static_pad_force == pytest.approx(float(ref[f"{name}/static_pad_force"]), rel=1e-9)
