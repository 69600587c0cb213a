"""Tests of the Hertz contact laws (contact/hertz.py)."""

from __future__ import annotations

import numpy as np
import pytest
from railvti.contact.hertz import (
    ContactLaw,
    ContactModel,
    HertzLaw,
    HertzParams,
    LinearHertzLaw,
    hertz_coefficient,
    hertz_tangent_stiffness,
)
from railvti.fem.errors import FemError

C_H = hertz_coefficient(HertzParams())
F0 = 83.0e3  # static wheel load order (N)


def test_force_is_power_law_and_vectorised():
    law = HertzLaw(C_H)
    delta = np.array([[1e-5, 4e-5], [1e-4, 9e-4]])
    F, dF = law.force(delta)
    assert F.shape == dF.shape == delta.shape
    # independent reference: scaling delta by 4 multiplies F by 4^1.5 = 8 exactly;
    # 1e-12 relative: floating-point round-off only
    np.testing.assert_allclose(F[0, 1] / F[0, 0], 8.0, rtol=1e-12)
    np.testing.assert_allclose(F, C_H * delta**1.5, rtol=1e-12)


def test_derivative_matches_central_finite_difference():
    law = HertzLaw(C_H)
    delta = np.linspace(2e-5, 2e-4, 7)
    h = 1e-9
    _, dF = law.force(delta)
    fd = (law.force(delta + h)[0] - law.force(delta - h)[0]) / (2 * h)
    # central difference error ~ h^2 F'''/6 relative ~ (h/delta)^2 < 1e-8; round-off
    # ~ eps F / h ~ 1e-16 * 1e3 / 1e-9 relative to dF ~ 1e-7: 1e-6 is a safe bound
    np.testing.assert_allclose(dF, fd, rtol=1e-6)


def test_loss_of_contact_gives_zero_force_and_stiffness():
    law = HertzLaw(C_H)
    F, dF = law.force([-1e-3, -1e-9, 0.0])
    # exact zeros: separation carries no force
    assert np.all(F == 0.0) and np.all(dF == 0.0)


def test_deflection_inverts_force():
    law = HertzLaw(C_H)
    delta = np.array([0.0, 1e-6, 5e-5, 3e-4])
    F, _ = law.force(delta)
    # 1e-12 relative / 1e-20 m absolute: round-off of power and cube root
    np.testing.assert_allclose(law.deflection(F), delta, rtol=1e-12, atol=1e-20)
    with pytest.raises(FemError, match="no tension"):
        law.deflection([-1.0])


def test_linearised_tangent_equals_hertz_tangent_at_F0():
    hertz = HertzLaw(C_H, nominal_load=F0)
    lin = LinearHertzLaw.about(C_H, F0)
    # the linear law passes through the Hertz static point (delta0, F0) ...
    F_h, dF_h = hertz.force(lin.delta0)
    np.testing.assert_allclose(F_h, F0, rtol=1e-12)  # round-off only
    F_l, dF_l = lin.force(lin.delta0)
    np.testing.assert_allclose(F_l, F0, rtol=1e-12)  # round-off only
    # ... with the Hertz tangent there, 1.5 C_H delta0^0.5 evaluated by HertzLaw.force
    np.testing.assert_allclose(dF_l, dF_h, rtol=1e-12)  # round-off only
    np.testing.assert_allclose(lin.k_H, hertz_tangent_stiffness(C_H, F0), rtol=1e-12)
    # reference stiffness of both laws is the tangent at the nominal load
    np.testing.assert_allclose(hertz.reference_stiffness, lin.reference_stiffness, rtol=1e-12)


def test_linear_law_is_always_in_contact_and_inverts():
    lin = LinearHertzLaw.about(C_H, F0)
    delta = np.array([-1e-4, 0.0, lin.delta0 / 3, lin.delta0, 2 * lin.delta0])
    F, dF = lin.force(delta)
    assert np.all(dF == lin.k_H)
    assert F[0] < 0 and F[1] < 0  # tension allowed: never separates
    # zero force at delta0/3 because k_H delta0 = 1.5 F0; 1e-9 N absolute: round-off of F0~1e5
    np.testing.assert_allclose(F[2], 0.0, atol=1e-9)
    np.testing.assert_allclose(lin.deflection(F), delta, rtol=1e-12, atol=1e-18)


def test_protocol_and_enum():
    assert isinstance(HertzLaw(C_H, nominal_load=F0), ContactLaw)
    assert isinstance(LinearHertzLaw.about(C_H, F0), ContactLaw)
    assert ContactModel("hertz") is ContactModel.HERTZ
    assert ContactModel("linear") is ContactModel.LINEAR


def test_invalid_inputs():
    with pytest.raises(FemError):
        HertzLaw(-1.0)
    with pytest.raises(FemError, match="nominal_load"):
        _ = HertzLaw(C_H).reference_stiffness
    with pytest.raises(FemError):
        LinearHertzLaw.about(C_H, 0.0)


def test_hertz_params_bounds_are_checked_by_the_configuration():
    """The fields declare their bounds; a run configuration checks them, naming the key."""
    from railvti.config import RunConfig
    from railvti.errors import ConfigError

    with pytest.raises(ConfigError, match=r"key 'hertz\.nu': expected a value in \(-1, 0\.5\)"):
        RunConfig(hertz=HertzParams(nu=0.5))
    with pytest.raises(ConfigError, match=r"key 'hertz\.wheel_radius': expected a value > 0"):
        RunConfig(hertz=HertzParams(wheel_radius=0.0))
