"""The one transient driver (railvti.analysis.transient) against a reference run of the 2D model.

``tests/data/run2d_reference.npz`` holds the histories of two 2D runs (the paper's
D11 case at 300 km/h, and 340 km/h on a smooth track with discrete ballast masses),
recorded by a separate implementation of the 2D model (a driver written for the 2D
model alone, ``simulate.run2d``, since removed; the file's ``commit`` names its
source). The driver must give the same numbers to round-off: the
operations are the same, only the order of a few sums differs (e.g. a pad force
``k u_s - k u_r`` instead of ``k (u_s - u_r)``) and the series contact solve starts
from the last approach (converged to 1e-15 m either way), so agreement to 1e-9 of
each signal's range is asked. The reference runs start released at rest
(``simulation.start = "rest"``) with 20 m end margins; the moving start and the
lead-in are tested in ``test_start.py``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from railvti.fem.hht import HHTParameters

from railvti.config import RunConfig, StartState
from railvti.track.track2d import BallastMass, Track2DOptions

DATA = Path(__file__).parent / "data" / "run2d_reference.npz"


def _then(cfg: RunConfig) -> RunConfig:
    """``cfg`` with the reference runs' start: at rest, 20 m end margins."""
    return cfg.replace(
        simulation=dataclasses.replace(cfg.simulation, start=StartState.REST, end_margin=20.0),
        output=dataclasses.replace(cfg.output, lead_in=0.0),
    )


CASES = {
    "d11_300": _then(RunConfig()),
    "smooth_340_discrete": _then(
        RunConfig(
            speed_kmh=340,
            irregularity="smooth",
            track2d=Track2DOptions(ballast_mass=BallastMass.DISCRETE),
        )
    ),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_driver_reproduces_the_recorded_2d_run(name):
    from railvti.analysis.transient import run

    ref = np.load(DATA)
    r = run(CASES[name])
    for key in (
        "contact_force",
        "pad_force",
        "rail_acceleration",
        "bogie_displacement",
        "bogie_acceleration",
        "time",
        "position",
    ):
        want = ref[f"{name}/{key}"]
        got = getattr(r, key)
        assert got.shape == want.shape, key
        # 1e-9 of the signal's range, or 1e-10 of its size where it hardly varies (the
        # bogie on a smooth track: 0.086 m static deflection, 50 um range, where round-off
        # of a changed summation order accumulates over the steps in the lightly damped
        # body modes); displacements also to the contact Newton's tolerance on the gaps
        # (simulation.newton_tol = 1e-12 m): two iterates converged to it may differ by
        # that much, and accelerations, a = (u_n+1 - u_pred) / (beta dt^2), by that over
        # beta dt^2
        sim = CASES[name].simulation
        floor = {
            "displacement": sim.newton_tol,
            "acceleration": sim.newton_tol / (HHTParameters(sim.hht_alpha).beta * sim.dt**2),
        }
        atol = max(
            1e-9 * np.ptp(want),
            1e-10 * np.max(np.abs(want)),
            floor.get(key.rsplit("_", 1)[-1], 0.0),
        )
        np.testing.assert_allclose(got, want, rtol=0, atol=atol, err_msg=key)
    assert r.static_wheel_load == pytest.approx(float(ref[f"{name}/static_wheel_load"]), rel=1e-12)
    assert r.static_pad_force == pytest.approx(float(ref[f"{name}/static_pad_force"]), rel=1e-9)


def test_the_driver_overwrites_its_states_unless_an_interrupt_may_checkpoint_them(
    monkeypatch, tmp_path
):
    """A step writes over the last one's arrays (HHT.step_many(overwrite=True)) unless
    an interrupt may write that state as a checkpoint midway; the results are the same
    bits either way."""
    from railvti.fem.hht import HHT

    from railvti.analysis.transient import run
    from railvti.checkpoint import Checkpointing

    seen = []
    step_many = HHT.step_many

    def spy(self, *args, overwrite=False, **kw):
        seen.append(overwrite)
        return step_many(self, *args, overwrite=overwrite, **kw)

    monkeypatch.setattr(HHT, "step_many", spy)
    cfg = _then(RunConfig(speed_kmh=360.0))
    results = {}
    for name, out, policy, expected in (
        ("no folder", None, None, True),
        ("default", tmp_path / "a", None, False),  # on_interrupt by default
        ("off", tmp_path / "b", Checkpointing.off(), True),
        (
            "periodic, kept",
            tmp_path / "c",
            Checkpointing(every_steps=50, on_interrupt=False, keep_final=True),
            True,
        ),
        ("kept, on interrupt", tmp_path / "d", Checkpointing(keep_final=True), False),
    ):
        seen.clear()
        results[name] = run(cfg, out=out, checkpointing=policy)
        assert seen and set(seen) == {expected}, name
    for name, r in results.items():
        np.testing.assert_array_equal(r.data, results["default"].data, err_msg=name)
    # the final checkpoint of an overwriting run holds its last state, whole
    from railvti.checkpoint import read_checkpoint

    mine, theirs = (read_checkpoint(tmp_path / d).state for d in "cd")
    assert mine.step == theirs.step == results["off"].steps
    for name in ("t", "u", "v", "a", "products", "coupling_force", "gaps"):
        np.testing.assert_array_equal(getattr(mine, name), getattr(theirs, name), err_msg=name)
