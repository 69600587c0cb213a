"""The series combination of the contact law with the local rail flexibility."""

import numpy as np
import pytest
from railvti.contact.hertz import HertzLaw, LinearHertzLaw
from railvti.contact.wheel_rail import series_force

C_H = 9.351e10


def test_zero_compliance_is_the_law_itself():
    law = HertzLaw(C_H)
    g = np.array([-1e-5, 0.0, 5e-5, 1e-4])
    F0, d0 = law.force(g)
    F, d = series_force(law, np.zeros(4), g)
    np.testing.assert_array_equal(F, F0)
    np.testing.assert_array_equal(d, d0)


@pytest.mark.parametrize("law", [HertzLaw(C_H), LinearHertzLaw.about(C_H, 83e3)])
def test_series_force_satisfies_the_split_and_its_derivative(law):
    f = np.array([1.5e-10, 5e-11, 1e-10])
    g = np.array([8e-5, 1.2e-4, 3e-5])
    F, dF = series_force(law, f, g)
    # the Hertz approach plus the compliance share add up to g (to the 1e-15 m tolerance)
    delta = g - f * F
    np.testing.assert_allclose(law.force(delta)[0], F, rtol=1e-9)
    # dF/dg by central differences; h = 1e-10 m keeps truncation below 1e-7 relative
    h = 1e-10
    fd = (series_force(law, f, g + h)[0] - series_force(law, f, g - h)[0]) / (2 * h)
    np.testing.assert_allclose(dF, fd, rtol=1e-5)
    # a series compliance softens the contact: smaller tangent everywhere
    assert np.all(dF < law.force(g)[1])


def test_loss_of_contact_gives_zero_force():
    F, dF = series_force(HertzLaw(C_H), np.array([1e-10]), np.array([-2e-5]))
    assert F[0] == 0.0 and dF[0] == 0.0
