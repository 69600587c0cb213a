"""HHT-alpha against its amplification-matrix theory, convergence and coupling checks."""

from dataclasses import replace

import numpy as np
import pytest
import scipy.sparse as sp
from hht_loop import advance
from railvti.fem.coupling import CouplingGeometry
from railvti.fem.errors import ConvergenceError, FemError
from railvti.fem.hht import (
    HHT,
    HHTParameters,
    HHTState,
    RayleighSplit,
    effective_matrix,
    validate_dt,
)
from railvti.fem.kernels import update_many
from railvti.fem.static import solve_static
from scipy.integrate import solve_ivp

ALPHAS = [0.0, -0.05, -0.1, -1.0 / 3.0]
RATIOS = [0.01, 0.05, 0.1, 0.2]


def amplification_matrix(alpha: float, Omega: float) -> np.ndarray:
    """One-step map of (u, dt v, dt^2 a) for an undamped SDOF, from the HHT definition.

    Unknowns of step n+1 solve: Newmark's two updates and the alpha-weighted
    equation a_{n+1} + (1+alpha) w^2 u_{n+1} - alpha w^2 u_n = 0 (dt = 1 scaling,
    Omega = w dt).
    """
    be, ga = (1 - alpha) ** 2 / 4, (1 - 2 * alpha) / 2
    w2 = Omega**2
    # rows: [u1 - beta a1 = u0 + v0 + (1/2 - beta) a0], [v1 - gamma a1 = v0 + (1-gamma) a0],
    #       [(1+alpha) w2 u1 + a1 = alpha w2 u0]
    L = np.array([[1, 0, -be], [0, 1, -ga], [(1 + alpha) * w2, 0, 1]])
    R = np.array([[1, 1, 0.5 - be], [0, 1, 1 - ga], [alpha * w2, 0, 0]])
    return np.linalg.solve(L, R)


def principal_root(roots: np.ndarray) -> complex:
    cplx = roots[np.abs(roots.imag) > 1e-12]
    return cplx[np.argmax(cplx.imag)]


def sdof_series(alpha: float, ratio: float, n_steps: int) -> np.ndarray:
    w = 2 * np.pi  # T = 1 s
    dt = ratio
    one = sp.identity(1, format="csc")
    integ = HHT(one, 0 * one, w**2 * one, dt, HHTParameters(alpha))
    s = integ.initial_state(np.array([1.0]), np.array([0.3]))
    out = [s.u[0]]
    for _ in range(n_steps):
        s = integ.step(s)
        out.append(s.u[0])
    return np.array(out)


def prony_roots(u: np.ndarray, order: int = 3) -> np.ndarray:
    rows = np.array([u[i : i + order] for i in range(len(u) - order)])
    c, *_ = np.linalg.lstsq(rows, u[order:], rcond=None)
    return np.roots(np.r_[1.0, -c[::-1]])


@pytest.mark.parametrize("alpha", ALPHAS)
@pytest.mark.parametrize("ratio", RATIOS)
def test_period_elongation_and_damping_match_theory(alpha, ratio):
    A = amplification_matrix(alpha, 2 * np.pi * ratio)
    lam_theory = principal_root(np.linalg.eigvals(A))
    lam_run = principal_root(prony_roots(sdof_series(alpha, ratio, 60)))

    # period ratio Tbar/T and algorithmic damping ratio from the principal root
    def period_damping(lam):
        phase = np.angle(lam)
        return 2 * np.pi * ratio / phase, -np.log(np.abs(lam)) / phase

    Tr, xi = period_damping(lam_theory)
    Tr_run, xi_run = period_damping(lam_run)
    # round-off only: Prony on 60 exact-arithmetic samples recovers roots to ~1e-9
    assert Tr_run == pytest.approx(Tr, rel=1e-7)
    assert xi_run == pytest.approx(xi, abs=1e-7)
    assert Tr >= 1.0  # HHT lengthens periods
    if alpha == 0.0:
        assert abs(xi) < 1e-10  # trapezoidal rule conserves energy


@pytest.mark.parametrize("alpha", ALPHAS)
def test_spectral_radius_at_infinity(alpha):
    rho_inf = (1 + alpha) / (1 - alpha)
    # dt/T = 1e6: |lambda| - rho_inf = O(T/dt), and for alpha = -1/3 the double
    # root is sensitive as sqrt(perturbation), so 1e-3 is the honest tolerance
    rho_theory = np.max(np.abs(np.linalg.eigvals(amplification_matrix(alpha, 2 * np.pi * 1e6))))
    assert rho_theory == pytest.approx(rho_inf, rel=1e-3)
    # the implementation decays at the same rate: Prony roots of its response
    u = sdof_series(alpha, 1e6, 20)
    rho_run = np.max(np.abs(prony_roots(u / np.abs(u).max())))
    assert rho_run == pytest.approx(rho_inf, rel=1e-3)


@pytest.mark.parametrize("alpha", [-0.05, -0.3])
def test_second_order_convergence(alpha):
    w, c, t_end = 2 * np.pi, 0.4, 1.0
    one = sp.identity(1, format="csc")

    def exact(t):
        # u'' + c u' + w^2 u = 0, u(0) = 1, u'(0) = 0
        wd = np.sqrt(w**2 - c**2 / 4)
        return np.exp(-c * t / 2) * (np.cos(wd * t) + c / (2 * wd) * np.sin(wd * t))

    errs, dts = [], [1 / 100, 1 / 200, 1 / 400, 1 / 800, 1 / 1600]
    for dt in dts:
        integ = HHT(one, c * one, w**2 * one, dt, HHTParameters(alpha))
        s = integ.initial_state(np.array([1.0]))
        s = advance(integ, s, round(t_end / dt))
        errs.append(abs(s.u[0] - exact(t_end)))
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    # second order: the observed rate tends to 2 as dt -> 0 (the O(dt^3) terms
    # are large for alpha = -0.3 at 100 steps per period, hence the loose first rates)
    assert np.all(np.abs(rates - 2.0) < 0.25), rates
    assert abs(rates[-1] - 2.0) < 0.05, rates


def test_alpha_out_of_range_rejected():
    with pytest.raises(FemError, match="alpha"):
        HHTParameters(-0.5)
    with pytest.raises(FemError, match=r"alpha must lie in \[-1/3, 0\], got 0.1"):
        HHTParameters(0.1)
    with pytest.raises(FemError, match="alpha"):
        HHTParameters(float("nan"))


@pytest.mark.parametrize("dt", [0.0, -1e-4, float("nan")])
def test_non_positive_time_step_rejected(dt):
    with pytest.raises(FemError, match="time step must be positive"):
        validate_dt(dt)
    one = sp.identity(1, format="csc")
    with pytest.raises(FemError, match="time step must be positive"):
        HHT(one, one, one, dt)
    with pytest.raises(FemError, match="time step must be positive"):
        effective_matrix(one, one, one, dt)
    assert validate_dt(2e-4) == 2e-4


def test_products_use_the_symmetric_matrices_without_a_copy_and_refuse_asymmetric_ones():
    K = sp.csc_matrix(np.array([[2.0, -1.0, 0.0], [-1.0, 2.0, -1.0], [0.0, -1.0, 2.0]]))
    M = sp.identity(3, format="csc")
    h = HHT(M, 0.1 * K, K, 1e-3)
    assert h.K.format == "csr" and np.shares_memory(h.K.data, K.data)
    # a gyroscopic-like term breaks the symmetry the Cholesky factor of A needs
    C = sp.csc_matrix(0.1 * K.toarray() + np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 0]]))
    with pytest.raises(FemError, match="C is not symmetric"):
        HHT(M, C, K, 1e-3)


def test_effective_matrix_is_the_factorised_one():
    rng = np.random.default_rng(1)
    M, C, K = (sp.csc_matrix(X @ X.T + 3 * np.eye(3)) for X in rng.random((3, 3, 3)))
    alpha, dt = -0.1, 1e-3
    # independent reference: the formula of the module docstring, with
    # beta = (1 - alpha)^2 / 4 and gamma = (1 - 2 alpha) / 2 written out
    beta, gamma = (1 - alpha) ** 2 / 4, (1 - 2 * alpha) / 2
    A_ref = (
        M.toarray() / (beta * dt**2)
        + (1 + alpha) * gamma / (beta * dt) * C.toarray()
        + (1 + alpha) * K.toarray()
    )
    A = effective_matrix(M, C, K, dt, HHTParameters(alpha))
    assert sp.issparse(A) and A.format == "csc"
    # 1e-14 relative: three scaled additions, only round-off differs
    np.testing.assert_allclose(A.toarray(), A_ref, rtol=1e-14)
    # HHT factorises that matrix: A^{-1} A b = b
    b = rng.random(3)
    integ = HHT(M, C, K, dt, HHTParameters(alpha))
    np.testing.assert_allclose(integ.factor.solve(A_ref @ b), b, rtol=1e-10)
    with pytest.raises(FemError, match="shapes differ"):
        effective_matrix(M, C, sp.identity(2, format="csc"), dt)


class HertzOnGround:
    """A mass resting on a Hertz spring over a moving bump: gap = r(t) - u_mass."""

    def __init__(self, C_H, dof, bump):
        self.C_H, self.dof, self.bump = C_H, dof, bump

    def geometry(self, t):
        return CouplingGeometry(
            np.array([[self.dof]]), np.array([[-1.0]]), np.array([self.bump(t)])
        )

    def force(self, g):
        gp = np.maximum(g, 0.0)
        return self.C_H * gp**1.5, 1.5 * self.C_H * np.sqrt(gp)

    def reference_stiffness(self):
        return np.array([1e8])


def _two_mass_system():
    # sprung mass m2 on a spring k over an unsprung mass m1 resting on a Hertz contact
    m1, m2, k, c = 900.0, 6000.0, 1.0e6, 2.0e4
    M = sp.diags([m1, m2]).tocsc()
    K = sp.csc_matrix(np.array([[k, -k], [-k, k]]))
    C = sp.csc_matrix(np.array([[c, -c], [-c, c]]))
    f = -9.81 * np.array([m1, m2])
    return m1, m2, k, c, M, C, K, f


_BUMP_C_H = 9.351e10


def _bump_coupling(v: float, amp: float = 2e-4, lam: float = 1.0) -> HertzOnGround:
    """The two-mass system's Hertz contact over one cosine dip (amp, lam in m)
    passing at ``v`` m/s."""

    def bump(t):
        return amp * (1 - np.cos(2 * np.pi * v * t / lam)) / 2 if v * t < lam else 0.0

    return HertzOnGround(_BUMP_C_H, 0, bump)


def test_static_hertz_equilibrium():
    m1, m2, k, c, M, C, K, f = _two_mass_system()
    C_H = 9.351e10
    cp = HertzOnGround(C_H, 0, lambda t: 0.0)
    sol = solve_static(K, f, cp)
    W = 9.81 * (m1 + m2)
    assert sol.coupling_force[0] == pytest.approx(W, rel=1e-10)
    assert sol.gaps[0] == pytest.approx((W / C_H) ** (2 / 3), rel=1e-8)


def test_hertz_coupled_run_matches_ode_reference_and_restarts():
    m1, m2, k, c, M, C, K, f = _two_mass_system()
    C_H = 9.351e10
    amp, lam, v = 2e-4, 1.0, 20.0  # a 0.2 mm cosine dip passing at 20 m/s: 20 Hz

    def bump(t):
        return amp * (1 - np.cos(2 * np.pi * v * t / lam)) / 2 if v * t < lam else 0.0

    cp = HertzOnGround(C_H, 0, bump)
    st = solve_static(K, f, cp)
    dt = 2e-5
    integ = HHT(M, C, K, dt, HHTParameters(-0.05), cp, newton_tol=1e-14)
    s = integ.initial_state(st.u, a0=np.zeros(2), load=f)
    n = round(0.1 / dt)
    forces = []
    half = None
    for i in range(n):
        s = integ.step(s, f)
        forces.append(s.coupling_force[0])
        if i == n // 2 - 1:
            half = HHTState.from_dict(s.to_dict())

    def rhs(t, y):
        u1, u2, v1, v2 = y
        g = bump(t) - u1
        F = C_H * max(g, 0) ** 1.5
        a1 = (F - k * (u1 - u2) - c * (v1 - v2) + f[0]) / m1
        a2 = (-k * (u2 - u1) - c * (v2 - v1) + f[1]) / m2
        return [v1, v2, a1, a2]

    t_eval = dt * np.arange(1, n + 1)
    ref = solve_ivp(
        rhs,
        (0, t_eval[-1]),
        [*st.u, 0, 0],
        t_eval=t_eval,
        rtol=1e-10,
        atol=1e-14,
        method="DOP853",
        max_step=dt,
    )
    Fref = C_H * np.maximum(np.array([bump(t) for t in t_eval]) - ref.y[0], 0) ** 1.5
    Fmax_ref = Fref.max()
    # dt = 2e-5 s resolves the ~250 Hz contact resonance with ~200 steps per period:
    # the HHT phase and amplitude error on the peak force is below 0.5 %
    assert max(forces) == pytest.approx(Fmax_ref, rel=5e-3)
    assert np.max(np.abs(np.array(forces) - Fref)) < 0.02 * Fmax_ref

    # restart from the mid-run checkpoint reproduces the second half bit for bit
    s2 = half
    for _ in range(n - n // 2):
        s2 = integ.step(s2, f)
    np.testing.assert_array_equal(s2.u, s.u)


@pytest.mark.parametrize("alpha", [0.0, -0.05])
def test_carried_products_keep_the_hht_equation_to_round_off_over_many_steps(alpha):
    """The step carries M u, M v, M a, C u, C v, C a, K u by recursion; at alpha = 0 their
    round-off grows linearly (a Jordan block at -1), so they are refreshed every
    REFRESH_PRODUCTS steps. The HHT equation, evaluated with fresh products, holds to
    round-off after 20 000 steps."""
    import scipy.sparse as sp
    from railvti.fem.hht import REFRESH_PRODUCTS

    n = 40
    k = 1e6 * sp.diags([-np.ones(n - 1), 2 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1])
    M = sp.diags(np.linspace(1.0, 2.0, n))
    C = 1e-4 * k + 0.5 * M
    dt = 1e-5  # dt/T from 1e-4 to ~3e-2 over the chain's modes
    integ = HHT(M, C, k, dt, HHTParameters(alpha))
    rng = np.random.default_rng(0)
    f0 = rng.standard_normal(n)

    def load(t):
        return f0 * np.cos(2e3 * t)

    s = integ.initial_state(rng.standard_normal(n) * 1e-6, load=load)
    prev = s
    steps = 20_000
    assert steps > 100 * REFRESH_PRODUCTS
    for _ in range(steps):
        prev, s = s, integ.step(s, load)
    Mk, Ck = M.tocsr(), C.tocsr()
    r = (
        Mk @ s.a
        + (1 + alpha) * (Ck @ s.v + k @ s.u)
        - alpha * (Ck @ prev.v + k @ prev.u)
        - (1 + alpha) * s.f
        + alpha * prev.f
    )
    scale = np.max(np.abs(Mk @ s.a)) + np.max(np.abs(k @ s.u)) + np.max(np.abs(s.f))
    # measured: 3e-12 with products recomputed at every step, 4e-10 (alpha = 0) and 8e-11
    # (-0.05) carried with the refresh, 8e-6 at alpha = 0 without it. K u taken from
    # b - c0 M u loses log10(c0 M / K) ~ 3 digits in this chain (dt/T down to 1e-4; in
    # the 3D track c0 M / K ~ 10); 1e-9 bounds the refreshed drift with a margin of 2.5
    assert np.max(np.abs(r)) < 1e-9 * scale


def test_systems_stepped_in_lockstep_equal_separate_runs():
    """Three systems on one factor (the two-mass system over bumps passing at 10, 20
    and 30 m/s), one leaving the batch early: step_many gives each the states of its
    own run to round-off (one multi-RHS solve against three single ones)."""
    m1, m2, k, c, M, C, K, f = _two_mass_system()
    dt = 2e-5
    coupling = _bump_coupling

    speeds, n_steps = (10.0, 20.0, 30.0), (2000, 1500, 2000)
    st = solve_static(K, f, coupling(1.0))
    solo = []
    for v, n in zip(speeds, n_steps):
        cp = coupling(v)
        integ = HHT(M, C, K, dt, HHTParameters(-0.05), cp, newton_tol=1e-14)
        s = integ.initial_state(st.u, a0=np.zeros(2), load=f)
        for _ in range(n):
            s = integ.step(s, f)
        solo.append(s)
    integ = HHT(M, C, K, dt, HHTParameters(-0.05), newton_tol=1e-14)
    cps = [coupling(v) for v in speeds]
    states = [integ.initial_state(st.u, a0=np.zeros(2), load=f, coupling=cp) for cp in cps]
    active = [0, 1, 2]
    for i in range(max(n_steps)):
        active = [j for j in active if n_steps[j] > i]
        for j in {0, 1, 2} - set(active):
            integ.release(cps[j])
        new = integ.step_many(
            [states[j] for j in active], [f] * len(active), [cps[j] for j in active]
        )
        for j, s in zip(active, new):
            states[j] = s
        assert integ.cache.n_slots == len(active)  # a case that left freed its columns
    for a, b in zip(states, solo):
        assert a.step == b.step
        # a few ulps of the displacement (~1e-4 m): round-off of the solves only
        np.testing.assert_allclose(a.u, b.u, rtol=1e-12, atol=0)
        np.testing.assert_allclose(a.coupling_force, b.coupling_force, rtol=1e-9)
    with pytest.raises(FemError, match="one of each per system"):
        integ.step_many(states, [f], cps)
    # the couplings (the caller's models) outlive the integrator: they must not keep it,
    # and its factor, alive (a benchmark holding 9 models grew to 23 GB)
    import gc
    import weakref

    ref = weakref.ref(integ)
    del integ
    gc.collect()
    assert ref() is None and all(cp is not None for cp in cps)


def _rayleigh_system(n: int = 60, seed: int = 20):
    """M, C, K with C = a M_D + b K_D + C0: a damped part and a rest (M0, K0, C0)."""
    rng = np.random.default_rng(seed)

    def spd(scale):
        B = sp.random(n, n, density=0.08, random_state=rng)
        return sp.csc_matrix(scale * (B @ B.T + 0.1 * n * sp.eye(n)))

    a, b = 23.445, 9.95e-5
    MD, M0 = (sp.csc_matrix(sp.diags(rng.uniform(lo, lo + 1, n))) for lo in (1.0, 0.0))
    KD, K0, C0 = spd(1e4), spd(1e3), spd(1.0)
    return MD + M0, a * MD + b * KD + C0, KD + K0, RayleighSplit(a, b, M0, K0, C0)


def test_a_rayleigh_split_steps_as_the_full_damping_matrix():
    M, C, K, split = _rayleigh_system()
    f = np.random.default_rng(21).standard_normal(M.shape[0])
    runs = []
    for r in (None, split):
        integ = HHT(M, C, K, 1e-3, HHTParameters(-0.05), rayleigh=r)
        runs.append(advance(integ, integ.initial_state(np.zeros(M.shape[0]), load=f), 150, f))
    exact = HHT(M, C, K, 1e-3).products(runs[1].u, runs[1].v, runs[1].a)
    for x in ("u", "v", "a"):
        ref = getattr(runs[0], x)
        # the same scheme; K u1 and C u1 come from the step's equation in both, by other
        # sums: round-off, carried over 150 steps and one refresh of the products
        np.testing.assert_allclose(getattr(runs[1], x), ref, rtol=0, atol=1e-10 * np.abs(ref).max())
    # the carried products are those of the state (the recursion holds with the split)
    scale = np.abs(exact).max(axis=1, keepdims=True)
    assert np.all(np.abs(runs[1].products - exact) <= 1e-8 * scale)


def test_a_rayleigh_split_of_another_system_is_refused():
    M, C, K, split = _rayleigh_system()
    wrong = RayleighSplit(split.alpha, 2 * split.beta, split.M0, split.K0, split.C0)
    with pytest.raises(FemError, match="alpha \\(M - M0\\) \\+ beta \\(K - K0\\) \\+ C0 is not C"):
        HHT(M, C, K, 1e-3, rayleigh=wrong)


def test_the_split_products_solve_the_step_equation_with_a_coupling_force():
    # A u1 = b - (1+al) G^T F: given u1 and G^T F, K u1 and C u1 from M u1 and the rest's
    # products equal the exact ones (the coupling force's sign and the 1 + c1 bR
    # division enter here; the run above has no coupling)
    M, C, K, split = _rayleigh_system(seed=22)
    params, dt = HHTParameters(-0.1), 2e-4
    integ = HHT(M, C, K, dt, params, rayleigh=split)
    n = M.shape[0]
    rng = np.random.default_rng(23)
    u1, fc1 = rng.standard_normal((2, n))
    A = effective_matrix(M, C, K, dt, params)
    b = A @ u1 + (1 - 0.1) * fc1
    X, B = u1[:, None].copy(order="F"), b[:, None].copy(order="F")
    rest = tuple((R @ u1)[:, None] for R in (split.M0, split.K0, split.C0))
    zero = np.zeros(n)
    out = [(np.empty(n), np.empty(n), np.empty(n), np.empty((7, n)))]
    h = dt * dt * (0.5 - params.beta)
    update_many(
        X,
        (M @ u1)[:, None],
        rest,
        B,
        [(zero, zero, zero, np.zeros((7, n)))],
        [fc1],
        out,
        np.array(
            [integ._c0, dt, h, params.gamma, params.alpha, split.alpha, split.beta, integ._c1]
        ),
    )
    Cu1, Ku1 = out[0][3][3], out[0][3][6]
    # b is c0 M u1 ~ 2.6e7 |u1| against K u1 ~ 1e4 |u1|: round-off of b, ~1e-16 x 2.6e7
    # / 1e4, is what K u1 and C u1 can hold (1e-11 relative)
    np.testing.assert_allclose(Ku1, K @ u1, rtol=0, atol=1e-9 * np.abs(K @ u1).max())
    np.testing.assert_allclose(Cu1, C @ u1, rtol=0, atol=1e-9 * np.abs(C @ u1).max())


def test_overwrite_steps_the_same_bits_in_the_states_own_arrays():
    """step_many(overwrite=True) writes the new states into the old ones' arrays, with
    the bits of a step into new arrays; a step whose coupling fails writes nothing."""
    m1, m2, k, c, M, C, K, f = _two_mass_system()
    dt = 2e-5
    coupling = _bump_coupling

    st = solve_static(K, f, coupling(1.0))
    runs = []
    for overwrite in (False, True):
        integ = HHT(M, C, K, dt, HHTParameters(-0.05), newton_tol=1e-14)
        cps = [coupling(v) for v in (10.0, 20.0)]
        states = [integ.initial_state(st.u, a0=np.zeros(2), load=f, coupling=cp) for cp in cps]
        for _ in range(700):
            old = states
            states = integ.step_many(states, [f, f], cps, overwrite=overwrite)
            for a, b in zip(old, states):
                shared = [x is y for x, y in zip((a.u, a.v, a.a), (b.u, b.v, b.a))]
                assert shared == [overwrite] * 3
        runs.append(states)
    for a, b in zip(*runs):
        for name in ("u", "v", "a", "products", "coupling_force", "gaps"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))

    with pytest.raises(FemError, match=r"states\[1\]\.\w+ shares memory with states\[0\]"):
        integ.step_many([states[0], states[0]], [f, f], cps, overwrite=True)
    one = states[0]
    with pytest.raises(FemError, match=r"states\[0\]\.[uv] shares memory with states\[0\]"):
        integ.step_many([replace(one, v=one.u)], [f], cps[:1], overwrite=True)
    with pytest.raises(FemError, match=r"states\[0\]\.u: the kernels fill .* read-only"):
        ro = one.u.copy()
        ro.flags.writeable = False
        integ.step_many([replace(one, u=ro)], [f], cps[:1], overwrite=True)

    class Diverging(HertzOnGround):
        def force(self, g):  # NaN: Newton cannot converge
            return np.full_like(g, np.nan), np.full_like(g, np.nan)

    integ = HHT(M, C, K, dt, HHTParameters(-0.05), newton_tol=1e-14)
    cps = [coupling(10.0), Diverging(_BUMP_C_H, 0, lambda t: 0.0)]
    states = [integ.initial_state(st.u, a0=np.zeros(2), load=f, coupling=cp) for cp in cps]
    before = [(s.u.copy(), s.v.copy(), s.a.copy(), s.products.copy()) for s in states]
    with pytest.raises(ConvergenceError, match="system 1 of 2"):
        integ.step_many(states, [f, f], cps, overwrite=True)
    for s, (u, v, a, P) in zip(states, before):
        for x, y in zip((s.u, s.v, s.a, s.products), (u, v, a, P)):
            np.testing.assert_array_equal(x, y)
