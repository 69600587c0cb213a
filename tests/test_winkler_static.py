"""Static point load on a long beam on a Winkler foundation.

Euler-Bernoulli reference (Hetenyi 1946):
    w(x) = P beta / (2 k) exp(-beta |x|) (cos beta x + sin beta |x|),
    beta = (k / (4 EI))^(1/4).

Timoshenko reference (derived here). Stationarity of
    Pi = int [EI psi'^2 / 2 + kGA (w' - psi)^2 / 2 + k w^2 / 2] dx - P w(0)
gives, for x != 0, EI psi'' + Q = 0 and Q' = k w with Q = kGA (w' - psi);
eliminating psi:
    EI w'''' - (EI k / kGA) w'' + k w = 0.
With s = k / kGA the decaying roots of EI l^4 - EI s l^2 + k = 0 are
    l = -a + i b,  a = sqrt(beta^2 + s/4),  b = sqrt(beta^2 - s/4),
so for x > 0 w = Re(C e^{l x}), Q = Re(k C e^{l x} / l) (Q -> 0 at infinity)
and psi = w' - Q / kGA = Re(C (l - s / l) e^{l x}). Symmetry and the load
jump give psi(0) = 0 and Q(0+) = -P/2: two real equations for complex C.
As kGA -> inf, s -> 0, a = b = beta and the solution becomes Hetenyi's.
"""

import numpy as np
import pytest
from railvti.fem.assembly import ElementGroup, Pattern
from railvti.fem.dofs import DofMap
from railvti.fem.elements import timoshenko2d_stiffness, timoshenko_phi, winkler2d_stiffness
from railvti.fem.solvers import factorize

from railvti.track.params import UIC60

EI = UIC60.E * UIC60.I_vertical
KGA = UIC60.shear_coefficient * UIC60.G * UIC60.area
P = 1.0e5  # N
K_SOFT = 5.0e7  # N/m^2, ballasted-track support modulus
K_STIFF = 1.0e9  # N/m^2, slab-like support: shear deformation matters more


def hetenyi(x, k, ei=EI, p=P):
    beta = (k / (4 * ei)) ** 0.25
    ax = np.abs(x)
    w = p * beta / (2 * k) * np.exp(-beta * ax) * (np.cos(beta * x) + np.sin(beta * ax))
    # slope dw/dx
    dw = -p * beta**2 / k * np.exp(-beta * ax) * np.sin(beta * ax) * np.sign(x)
    return w, dw


def timoshenko_winkler(x, k, ei=EI, kga=KGA, p=P):
    """Closed-form deflection w and section rotation psi (see module docstring)."""
    beta = (k / (4 * ei)) ** 0.25
    s = k / kga
    if s / 4 >= beta**2:
        raise ValueError("overdamped case (s/4 >= beta^2) not covered")
    lam = -np.sqrt(beta**2 + s / 4) + 1j * np.sqrt(beta**2 - s / 4)
    z1 = lam - s / lam
    z2 = 1.0 / lam
    A = np.array([[z1.real, -z1.imag], [z2.real, -z2.imag]])
    cr, ci = np.linalg.solve(A, [0.0, -p / (2 * k)])
    C = cr + 1j * ci
    ax = np.abs(x)
    e = np.exp(lam * ax)
    return (C * e).real, (C * z1 * e).real * np.sign(x)


def fe_winkler(h, k, G, half_length=15.0):
    """Nodal (x, v, theta) of a beam on consistent Winkler foundation, load at x = 0."""
    ne = 2 * round(half_length / h)
    x = np.linspace(-half_length, half_length, ne + 1)
    le = np.diff(x)
    dm = DofMap()
    rail = dm.add("rail", ne + 1, ("v", "rz"))
    nodes = np.arange(ne)
    g = ElementGroup(np.concatenate([rail.dofs(nodes), rail.dofs(nodes + 1)], axis=1), "rail")
    pat = Pattern(dm.ndofs, [g])
    rail_props = (UIC60.E, G, UIC60.area, UIC60.I_vertical, UIC60.shear_coefficient)
    phi = timoshenko_phi(*rail_props, le)
    data = pat.scatter(g, timoshenko2d_stiffness(*rail_props, le))
    pat.scatter(g, winkler2d_stiffness(k, le, phi), out=data)
    f = np.zeros(dm.ndofs)
    f[rail.dof(ne // 2, "v")] = P
    u = factorize(pat.matrix(data)).solve(f)
    return x, u[rail.all("v")], u[rail.all("rz")]


def test_timoshenko_closed_form_tends_to_hetenyi():
    x = np.linspace(-6, 6, 121)
    wh, dwh = hetenyi(x, K_SOFT)
    wt, pt = timoshenko_winkler(x, K_SOFT, kga=KGA * 1e8)
    # s ~ 1e-9 relative perturbation: agreement to ~1e-8 of the peak
    assert np.abs(wt - wh).max() < 1e-7 * wh.max()
    assert np.abs(pt - dwh).max() < 1e-7 * np.abs(dwh).max()
    # with the real rail shear stiffness the solutions differ clearly
    w_real, _ = timoshenko_winkler(x, K_STIFF)
    assert (w_real.max() - hetenyi(0.0, K_STIFF)[0]) / w_real.max() > 0.05


def test_timoshenko_closed_form_satisfies_ode():
    # finite-difference residual of EI w'''' - EI s w'' + k w on x > 0
    k, s = K_STIFF, K_STIFF / KGA
    h = 2e-3
    x = np.linspace(0.2, 2.0, 10)
    w = [timoshenko_winkler(x + j * h, k)[0] for j in range(-2, 3)]
    d2 = (w[1] - 2 * w[2] + w[3]) / h**2
    d4 = (w[0] - 4 * w[1] + 6 * w[2] - 4 * w[3] + w[4]) / h**4
    res = EI * d4 - EI * s * d2 + k * w[2]
    # O(h^2) truncation relative to the k w term: 1e-4 is ample at h = 2 mm
    assert np.abs(res).max() < 1e-4 * k * np.abs(w[2]).max()


@pytest.mark.parametrize("k", [K_SOFT, K_STIFF], ids=["soft", "stiff"])
def test_euler_bernoulli_fe_matches_hetenyi(k):
    x, v, th = fe_winkler(0.05, k, G=np.inf)
    w, dw = hetenyi(x, k)
    # Hermite elements, beta h <= 0.2: measured error < 1e-6 of the peak
    assert np.abs(v - w).max() < 1e-5 * w.max()
    assert np.abs(th - dw).max() < 1e-5 * np.abs(dw).max()


# measured errors: 3.1e-5 (soft, h = 5 cm) and 1.4e-4 (stiff, h = 2.5 cm); the
# element converges as h^2 here (see below), tolerances give a factor ~3 margin
# while the Timoshenko-vs-Hetenyi difference is 5 % (soft) and 19 % (stiff)
@pytest.mark.parametrize(
    "k, h, tol", [(K_SOFT, 0.05, 1e-4), (K_STIFF, 0.025, 5e-4)], ids=["soft", "stiff"]
)
def test_timoshenko_fe_matches_closed_form(k, h, tol):
    x, v, th = fe_winkler(h, k, G=UIC60.G)
    w, psi = timoshenko_winkler(x, k)
    wh, _ = hetenyi(x, k)
    err = np.abs(v - w).max() / w.max()
    assert err < tol
    assert np.abs(wh - w).max() / w.max() > 100 * tol  # the test tells EB from Timoshenko
    assert np.abs(th - psi).max() < tol * np.abs(psi).max()
    # equilibrium: the foundation carries the load, k int w dx = P; the trapezoid
    # rule is exact here up to end-slope terms (ends at rest): round-off level
    assert abs(k * np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(x)) - P) < 1e-8 * P


def test_timoshenko_fe_converges():
    errs = []
    for h in (0.4, 0.2, 0.1):
        x, v, _ = fe_winkler(h, K_STIFF, G=UIC60.G)
        w, _ = timoshenko_winkler(x, K_STIFF)
        errs.append(np.abs(v - w).max() / w.max())
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    # errors must fall with an observed order of at least 2 (consistent element)
    assert np.all(rates > 1.8), (errs, rates)
