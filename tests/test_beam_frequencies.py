"""Natural frequencies of simply supported beams: FE against closed forms.

The reference is the exact solution of Timoshenko's equations

    rho A w_tt = kGA (w'' - psi'),   rho I psi_tt = EI psi'' + kGA (w' - psi)

with w = 0 and EI psi' = 0 at both ends. The modes are w = W sin(k_n x),
psi = Psi cos(k_n x), k_n = n pi / L, and the frequencies solve, for each n,

    rho A rho I w^4 - [rho A (EI k^2 + kGA) + rho I kGA k^2] w^2 + kGA EI k^4 = 0

(two branches; Han, Benaroya & Wei 1999, J Sound Vib 225, Eq. 88), plus the
n = 0 thickness-shear mode w^2 = kGA / (rho I) (w = 0, psi = const).
"""

import numpy as np
import pytest
import scipy.linalg as sl
from railvti.fem.assembly import ElementGroup, Pattern
from railvti.fem.dofs import DofMap
from railvti.fem.elements import timoshenko2d_mass, timoshenko2d_stiffness, timoshenko_phi

from railvti.track.params import UIC60

RAIL = dict(
    Lb=3.0,
    E=UIC60.E,
    G=UIC60.G,
    A=UIC60.area,
    I=UIC60.I_vertical,
    kappa=UIC60.shear_coefficient,
    rho=UIC60.density,
)
# steel bar 0.1 m x 0.3 m, 1 m span (L/h = 3.3): shear and rotary inertia dominate
B, H = 0.1, 0.3
STUBBY = dict(Lb=1.0, E=2.1e11, G=2.1e11 / 2.6, A=B * H, I=B * H**3 / 12, kappa=5 / 6, rho=7850.0)


def fe_frequencies(ne, Lb, E, G, A, I, kappa, rho, Irot, nmodes):
    """Lowest angular frequencies (rad/s) of an ne-element simply supported beam."""
    dm = DofMap()
    rail = dm.add("rail", ne + 1, ("v", "rz"))
    nodes = np.arange(ne)
    dofs = np.concatenate([rail.dofs(nodes), rail.dofs(nodes + 1)], axis=1)
    g = ElementGroup(dofs, "rail")
    pat = Pattern(dm.ndofs, [g])
    le = np.full(ne, Lb / ne)
    K = pat.assemble({g: timoshenko2d_stiffness(E, G, A, I, kappa, le)}).toarray()
    phi = timoshenko_phi(E, G, A, I, kappa, le)
    M = pat.assemble({g: timoshenko2d_mass(rho, A, Irot, le, phi)}).toarray()
    fixed = rail.dof(np.array([0, ne]), "v")
    free = np.setdiff1d(np.arange(dm.ndofs), fixed)
    w2 = sl.eigh(
        K[np.ix_(free, free)],
        M[np.ix_(free, free)],
        eigvals_only=True,
        subset_by_index=[0, nmodes - 1],
    )
    return np.sqrt(w2)


def timoshenko_exact(Lb, E, G, A, I, kappa, rho, Irot, nmodes, nmax=30):
    """Sorted exact angular frequencies of both branches (rad/s)."""
    kGA = kappa * G * A
    n = np.arange(1, nmax + 1)
    k = n * np.pi / Lb
    a = rho * A * rho * Irot
    b = rho * A * (E * I * k**2 + kGA) + rho * Irot * kGA * k**2
    c = kGA * E * I * k**4
    disc = np.sqrt(b * b - 4 * a * c)
    low = 2 * c / (b + disc)  # cancellation-free small root
    high = (b + disc) / (2 * a)
    w2 = np.concatenate([low, high, [kGA / (rho * Irot)]])
    return np.sqrt(np.sort(w2)[:nmodes])


def eb_exact(Lb, E, I, rho, A, nmodes):
    k = np.arange(1, nmodes + 1) * np.pi / Lb
    return k**2 * np.sqrt(E * I / (rho * A))


def rayleigh_exact(Lb, E, I, rho, A, nmodes):
    k = np.arange(1, nmodes + 1) * np.pi / Lb
    return np.sqrt(E * I * k**4 / (rho * A + rho * I * k**2))


def _rate(errors):
    """Observed convergence orders for successive mesh halvings."""
    e = np.asarray(errors)
    return np.log2(e[:-1] / e[1:])


def test_reference_limits_are_consistent():
    """The Timoshenko closed form tends to Rayleigh and Euler-Bernoulli."""
    p = dict(RAIL)
    lb, E, I, rho, A = p["Lb"], p["E"], p["I"], p["rho"], p["A"]
    eb = eb_exact(lb, E, I, rho, A, 4)
    ray = rayleigh_exact(lb, E, I, rho, A, 4)
    t_ray = timoshenko_exact(**dict(p, G=p["G"] * 1e9), Irot=p["I"], nmodes=4)
    t_eb = timoshenko_exact(**dict(p, G=p["G"] * 1e9), Irot=p["I"] * 1e-9, nmodes=4)
    # perturbation O(1e-9) in the neglected effect
    assert np.allclose(t_ray, ray, rtol=1e-7)
    assert np.allclose(t_eb, eb, rtol=1e-7)
    # and shear matters for the rail: mode 4 drops by several percent
    t = timoshenko_exact(**p, Irot=p["I"], nmodes=4)
    assert (eb[3] - t[3]) / eb[3] > 0.03


@pytest.mark.parametrize("case, nmodes", [(RAIL, 4), (STUBBY, 6)], ids=["UIC60", "stubby"])
def test_timoshenko_simply_supported(case, nmodes):
    ex = timoshenko_exact(**case, Irot=case["I"], nmodes=nmodes)
    errs = []
    for ne in (8, 16, 32, 64):
        f = fe_frequencies(ne, **case, Irot=case["I"], nmodes=nmodes)
        errs.append(np.abs(f - ex) / ex)
    errs = np.array(errs)
    # 64 elements: measured max error 4.7e-4 (UIC60) and 1.1e-3 (stubby, incl.
    # the n = 0 thickness-shear mode); 2e-3 leaves margin, a missing shear
    # term or rotary inertia would give errors of percent (see the test above)
    assert errs[-1].max() < 2e-3
    # FE frequencies converge from above (consistent mass: Rayleigh quotient bound)
    assert np.all(fe_frequencies(64, **case, Irot=case["I"], nmodes=nmodes) > ex * (1 - 1e-12))
    # errors decrease monotonically; asymptotic order 2 for the interdependent
    # element (phi ~ h^-2 makes its shape functions tend to linear v, theta)
    assert np.all(np.diff(errs, axis=0) < 0)
    rates = _rate(errs[-2:, :])
    assert np.all(rates > 1.9), rates


def test_stubby_beam_includes_shear_branch():
    ex = timoshenko_exact(**STUBBY, Irot=STUBBY["I"], nmodes=6)
    kGA = STUBBY["kappa"] * STUBBY["G"] * STUBBY["A"]
    w_shear = np.sqrt(kGA / (STUBBY["rho"] * STUBBY["I"]))
    # the thickness-shear mode is among the six lowest (1e-12: same formula)
    assert np.any(np.isclose(ex, w_shear, rtol=1e-12))
    f = fe_frequencies(64, **STUBBY, Irot=STUBBY["I"], nmodes=6)
    # found by the FE model to the accuracy of the refinement test above
    assert np.min(np.abs(f - w_shear)) / w_shear < 2e-3


@pytest.mark.parametrize("rotary", [False, True], ids=["Euler-Bernoulli", "Rayleigh"])
def test_shear_rigid_limits(rotary):
    p = dict(RAIL, G=np.inf)  # phi = 0: Hermite element
    lb, E, I, rho, A = p["Lb"], p["E"], p["I"], p["rho"], p["A"]
    ex = (rayleigh_exact if rotary else eb_exact)(lb, E, I, rho, A, 4)
    errs = np.array(
        [
            np.abs(fe_frequencies(ne, **p, Irot=I if rotary else 0.0, nmodes=4) - ex) / ex
            for ne in (8, 16, 32)
        ]
    )
    # Hermite cubics with consistent mass: frequency error O(h^4); measured
    # 1.6e-5 for mode 4 at 32 elements
    assert errs[-1].max() < 5e-5
    rates = _rate(errs)
    assert np.all(rates > 3.8), rates  # theory 4
