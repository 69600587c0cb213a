"""Verification of the 2D vehicle-track model against independent references.

1. Smooth track, 20 km/h: mean contact force = static wheel load (weight).
2. Smooth track, 340 km/h: contact-force spectrum peaks at v / l_s.
3. A constant moving load on the track with dense supports vs the closed-form
   steady state of a Timoshenko beam on a Winkler foundation.
4. Energy balance of the undamped, glued (linear contact), trapezoidal run.
5. Receptance peaks (74 / 290 / pinned-pinned Hz) of ``receptance2d``.
6. Rail ends: moving them further away leaves the peak contact force unchanged.
7. Convergence of the peak contact force in time step and mesh.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hht_loop import advance
from railvti.contact.hertz import ContactModel
from railvti.fem.assembly import assemble_system
from railvti.fem.dofs import DofMap
from railvti.fem.hht import HHT, HHTParameters
from railvti.fem.solvers import factorize
from railvti.fem.static import solve_static
from railvti.vehicle.params import VehicleParams

from railvti.analysis.receptance import receptance2d
from railvti.analysis.transient import run, simulate
from railvti.config import RunConfig, SimulationOptions
from railvti.model import build_model, track_length
from railvti.signals import amplitude_spectrum
from railvti.track.params import UIC60, RailSection, TrackParams
from railvti.track.track2d import Track2DOptions, build_track2d


def weight_per_wheel(p: VehicleParams) -> float:
    """(M_c + 2 M_b + 4 M_w) g / 8 (N), from the parameter set, not from the model."""
    return (p.car_mass + 2 * p.bogie_mass + 4 * p.wheelset_mass) * p.gravity / 8


# ---------------------------------------------------------------------------
# 1. static wheel load
# ---------------------------------------------------------------------------


def test_smooth_low_speed_mean_contact_force_is_the_weight():
    # dt = 1 ms: at 20 km/h the only excitation on the smooth track is the
    # sleeper passage, 5.56 / 0.6 = 9.3 Hz: ~100 steps per period; HHT is
    # unconditionally stable and the mean is a quasi-static quantity.
    cfg = RunConfig(speed_kmh=20, irregularity="smooth", simulation=SimulationOptions(dt=1e-3))
    r = run(cfg)
    F0 = weight_per_wheel(cfg.vehicle)
    assert abs(F0 - 83.0e3) < 0.05e3  # the 83.0 kN: guards the formula itself
    mean = r.contact_force.mean(axis=0)
    # 0.5 %: the tolerance; the time mean of the contact force equals the
    # weight up to the change of the vehicle's momentum over the run (~0)
    np.testing.assert_allclose(mean, F0, rtol=5e-3)
    # the static solution the run starts from carries the same weight
    np.testing.assert_allclose(r.static_wheel_load, F0, rtol=1e-9)  # Newton tol 1e-13 m


# ---------------------------------------------------------------------------
# 2. sleeper-passing frequency
# ---------------------------------------------------------------------------


def _peak_frequency_above(r, f_min: float) -> np.ndarray:
    f, a = amplitude_spectrum(r.contact_force, r.dt)
    sel = f > f_min
    return f[sel][np.argmax(a[sel], axis=0)]


def test_smooth_340kmh_contact_force_peaks_at_sleeper_passing():
    # the default mesh (4 elements per bay, dt = 0.2 ms); the local rail
    # flexibility in series with the Hertz spring removes the element-passing
    # line 4 v / l_s = 630 Hz that otherwise dominates (it was 7.0 kN against
    # 4.0 kN at the sleeper-passing frequency without the correction)
    cfg = RunConfig(speed_kmh=340, irregularity="smooth")
    r = run(cfg)
    f_sleeper = cfg.speed / cfg.track.sleeper_spacing  # 157.4 Hz
    T = r.time[-1] - r.time[0]
    fpk = _peak_frequency_above(r, 60.0)  # 60 Hz: above the P2 / vehicle band
    # one bin 1/T: the FFT resolution of the record (3.1 Hz here)
    np.testing.assert_allclose(fpk, f_sleeper, atol=1.0 / T)
    f, a = amplitude_spectrum(r.contact_force[:, 0], r.dt)
    line = lambda fc: a[np.argmin(np.abs(f - fc))]  # noqa: E731
    # the element-passing line stays well below the sleeper-passing one
    assert line(4 * f_sleeper) < 0.5 * line(f_sleeper)


# ---------------------------------------------------------------------------
# 3. moving constant load vs beam on Winkler foundation
# ---------------------------------------------------------------------------


def timoshenko_winkler_moving(xi, P, v, k, sec: RailSection):
    """Steady state of a Timoshenko beam on a Winkler foundation under a moving load.

    Undamped, in the moving frame xi = x - v t (load P downward at xi = 0).
    With w the deflection (upward), theta the section rotation (shear strain
    w' - theta), the field equations

        rho A w_tt - kGA (w' - theta)' + k w = -P delta(x - v t)
        rho I theta_tt - EI theta'' - kGA (w' - theta) = 0

    become, with d/dt = -v d/dxi and e^{r xi},

        [(rho A v^2 - kGA) r^2 + k] W + kGA r Theta = 0
        -kGA r W + [(rho I v^2 - EI) r^2 + kGA] Theta = 0,

    whose determinant is a quadratic in s = r^2. Below the critical speed the
    four roots are complex; the two with Re r < 0 span xi > 0, the other two
    xi < 0. The jump conditions at the load are [w] = [theta] = [theta'] = 0
    and (rho A v^2 - kGA) [w'] = -P.

    Returns w(xi), theta(xi) (m, rad).
    """
    EI = sec.E * sec.I_vertical
    kGA = sec.shear_coefficient * sec.G * sec.area
    rA, rI = sec.density * sec.area, sec.density * sec.I_vertical
    a, b = rA * v**2 - kGA, rI * v**2 - EI
    s = np.roots([a * b, a * kGA + k * b + kGA**2, k * kGA]).astype(complex)
    r = np.concatenate([np.sqrt(s), -np.sqrt(s)])
    neg, pos = r[r.real < 0], r[r.real > 0]
    assert neg.size == 2 and pos.size == 2, "speed above critical: no decaying solution"

    def h(rr):  # Theta / W of a root
        return kGA * rr / (b * rr**2 + kGA)

    A = np.array(
        [
            [1, 1, -1, -1],
            np.r_[h(neg), -h(pos)],
            np.r_[h(neg) * neg, -h(pos) * pos],
            np.r_[neg, -pos],
        ],
        dtype=complex,
    )
    c = np.linalg.solve(A, np.array([0, 0, 0, -P / a], dtype=complex))
    return _superpose(xi, neg, pos, c, h)


def euler_bernoulli_winkler_moving(xi, P, v, k, sec: RailSection):
    """Same for an Euler-Bernoulli beam: roots of EI r^4 + m v^2 r^2 + k = 0,
    [w] = [w'] = [w''] = 0, EI [w'''] = -P. Returns w(xi), w'(xi)."""
    EI, m = sec.E * sec.I_vertical, sec.density * sec.area
    s = np.roots([EI, m * v**2, k]).astype(complex)
    r = np.concatenate([np.sqrt(s), -np.sqrt(s)])
    neg, pos = r[r.real < 0], r[r.real > 0]
    A = np.array([np.r_[neg**p, -(pos**p)] for p in range(4)], dtype=complex)
    c = np.linalg.solve(A, np.array([0, 0, 0, -P / EI], dtype=complex))
    return _superpose(xi, neg, pos, c, lambda rr: rr)


def _superpose(xi, neg, pos, c, h):
    xi = np.asarray(xi, dtype=float)
    ep = np.exp(np.outer(neg, np.maximum(xi, 0.0)))
    en = np.exp(np.outer(pos, np.minimum(xi, 0.0)))
    w = np.where(xi >= 0, c[:2] @ ep, c[2:] @ en)
    th = np.where(xi >= 0, (c[:2] * h(neg)) @ ep, (c[2:] * h(pos)) @ en)
    assert np.max(np.abs(w.imag)) < 1e-9 * np.max(np.abs(w.real))  # real solution
    return w.real, th.real


PAPER = TrackParams()
#: support stiffness per sleeper of the paper's track: pad, ballast, subgrade in series
K_SUPPORT = 1.0 / (
    1.0 / PAPER.pad_stiffness + 1.0 / PAPER.ballast_stiffness + 1.0 / PAPER.subgrade_stiffness
)
K_WINKLER = K_SUPPORT / PAPER.sleeper_spacing  # 51.3 MN/m^2
DENSE_SPACING = 0.1  # m, 1/53 of the beam-on-foundation wavelength 2 pi / beta = 5.3 m


@pytest.fixture(scope="module")
def dense_track():
    """The 2D track with supports every 0.1 m, the paper's stiffness per metre,
    massless sleepers and no damping: a rail on (nearly) continuous springs."""
    s = DENSE_SPACING / PAPER.sleeper_spacing
    tp = dataclasses.replace(
        PAPER,
        length=60.0,
        sleeper_spacing=DENSE_SPACING,
        pad_stiffness=PAPER.pad_stiffness * s,
        ballast_stiffness=PAPER.ballast_stiffness * s,
        subgrade_stiffness=PAPER.subgrade_stiffness * s,
        pad_damping=0.0,
        ballast_damping=0.0,
        subgrade_damping=0.0,
        half_sleeper_mass=0.0,
    )
    dm = DofMap()
    tr = build_track2d(dm, tp, UIC60, Track2DOptions(elements_per_bay=4))
    M, C, K, _ = assemble_system(dm.ndofs, tr.parts)
    assert C.nnz == 0 or abs(C).max() == 0.0
    return dm.ndofs, tr, M, C, K


def _point_load(n, tr, x, P):
    d, N = tr.rails[0].interpolation(x)
    f = np.zeros(n)
    np.add.at(f, d[0], -P * N[0])  # consistent nodal loads of P downward at x
    return f


def _rail_w(tr, u, x):
    d, N = tr.rails[0].interpolation(x)
    return float(N[0] @ u[d[0]])


def test_dense_supports_behave_as_winkler_foundation(dense_track):
    """Static (v -> 0) check that isolates the discrete-support and FE errors."""
    n, tr, M, C, K = dense_track
    P = 83.0e3
    fac = factorize(K)
    i = tr.sleeper_x.size // 2
    x_on, x_mid = tr.sleeper_x[i], tr.sleeper_x[i] + 0.5 * DENSE_SPACING
    w_on = _rail_w(tr, fac.solve(_point_load(n, tr, x_on, P)), x_on)
    w_mid = _rail_w(tr, fac.solve(_point_load(n, tr, x_mid, P)), x_mid)
    # discrete-support effect: load over a support vs mid-span, < 0.1 % (measured 0.05 %)
    assert abs(w_mid / w_on - 1) < 1e-3
    w_ref, _ = timoshenko_winkler_moving([0.0], P, 1e-3, K_WINKLER, UIC60)
    # 0.2 %: discrete supports (above) plus the smeared foundation
    np.testing.assert_allclose([w_on, w_mid], w_ref[0], rtol=2e-3)
    # shear matters here: Euler-Bernoulli (Hetenyi) is 5 % less flexible, so the
    # comparison above discriminates Timoshenko from Euler-Bernoulli
    beta = (K_WINKLER / (4 * UIC60.E * UIC60.I_vertical)) ** 0.25
    w_eb = -P * beta / (2 * K_WINKLER)
    assert abs(w_ref[0] / w_eb - 1) > 0.03
    w_eb0, _ = euler_bernoulli_winkler_moving([0.0], P, 1e-3, K_WINKLER, UIC60)
    np.testing.assert_allclose(w_eb0[0], w_eb, rtol=1e-9)  # EB closed form -> Hetenyi


@pytest.mark.parametrize("ratio", [0.5, 0.8])
def test_moving_load_steady_state_on_winkler_track(dense_track, ratio):
    """HHT with a load P N(x(t)) on the dense-support track keeps the closed-form
    steady state it starts from.

    Starting from the exact steady state (deflection, rotation and their
    material-derivative velocities) avoids the undamped start-up transient,
    whose waves with group velocity v would otherwise stay with the load. The
    load runs 20 m, from 20 m to 40 m on a 60 m rail: the field decays as
    exp(-1.2 |xi|), so the free ends (20 m away) are invisible (< 1e-10).
    """
    n, tr, M, C, K = dense_track
    P = 83.0e3
    EI, m = UIC60.E * UIC60.I_vertical, UIC60.density * UIC60.area
    v_cr = (4 * K_WINKLER * EI / m**2) ** 0.25  # 776 m/s (Euler-Bernoulli)
    v = ratio * v_cr
    x0, dt = 20.0, 0.05e-3  # 1.9 cm (0.5) / 3.1 cm (0.8) of travel per step
    n_steps = int(round(20.0 / (v * dt)))
    nodes = np.arange(tr.x.size)
    dv, dr = tr.rail.dof(nodes, "v"), tr.rail.dof(nodes, "rz")
    rail = np.r_[dv, dr]
    other = np.setdiff1d(np.arange(n), rail)  # massless sleeper / ballast nodes

    w, th = timoshenko_winkler_moving(tr.x - x0, P, v, K_WINKLER, UIC60)
    h = 1e-4  # central differences of the closed form for d/dxi (error ~1e-8 relative)
    wp = (
        timoshenko_winkler_moving(tr.x - x0 + h, P, v, K_WINKLER, UIC60)[0]
        - timoshenko_winkler_moving(tr.x - x0 - h, P, v, K_WINKLER, UIC60)[0]
    ) / (2 * h)
    thp = (
        timoshenko_winkler_moving(tr.x - x0 + h, P, v, K_WINKLER, UIC60)[1]
        - timoshenko_winkler_moving(tr.x - x0 - h, P, v, K_WINKLER, UIC60)[1]
    ) / (2 * h)
    u0 = np.zeros(n)
    u0[dv], u0[dr] = w, th
    Kc = K.tocsr()
    u0[other] = factorize(Kc[other][:, other]).solve(-(Kc[other][:, rail] @ u0[rail]))
    v0 = np.zeros(n)
    v0[dv], v0[dr] = -v * wp, -v * thp
    f0 = _point_load(n, tr, x0, P)
    a0 = np.zeros(n)
    a0[rail] = factorize(M.tocsr()[rail][:, rail]).solve((f0 - K @ u0)[rail])

    integ = HHT(M, C, K, dt, HHTParameters(-0.05))
    s = integ.initial_state(u0, v0, a0, load=f0)
    s = advance(integ, s, n_steps, lambda t: _point_load(n, tr, x0 + v * t, P))
    x_end = x0 + v * s.t
    w_ref, _ = timoshenko_winkler_moving(tr.x - x_end, P, v, K_WINKLER, UIC60)
    win = np.abs(tr.x - x_end) < 8.0  # 1.5 wavelengths around the load
    peak = np.max(np.abs(w_ref))
    err = np.max(np.abs(s.u[dv][win] - w_ref[win])) / peak
    # 0.5 % of the peak: the static discretisation error is 0.05 %; HHT's period
    # error at ~80 Hz with dt = 0.05 ms is (omega dt)^2/12 ~ 5e-5
    assert err < 5e-3
    # the dynamic amplification is real: the static peak is 14-43 % lower
    w_static, _ = timoshenko_winkler_moving([0.0], P, 1e-3, K_WINKLER, UIC60)
    assert peak / abs(w_static[0]) - 1 > 10 * 5e-3
    # and the Euler-Bernoulli closed form would fail this comparison (shear: ~5 %)
    w_eb, _ = euler_bernoulli_winkler_moving(tr.x - x_end, P, v, K_WINKLER, UIC60)
    assert np.max(np.abs(s.u[dv][win] - w_eb[win])) / peak > 2 * 5e-3


# ---------------------------------------------------------------------------
# 4. energy balance
# ---------------------------------------------------------------------------


def _undamped_glued_config(alpha: float, speed_kmh: float) -> RunConfig:
    return RunConfig(
        speed_kmh=speed_kmh,
        irregularity="smooth",
        track=dataclasses.replace(
            TrackParams(), pad_damping=0.0, ballast_damping=0.0, subgrade_damping=0.0
        ),
        vehicle=dataclasses.replace(VehicleParams(), c1v=0.0, c2v=0.0),
        simulation=SimulationOptions(contact=ContactModel.LINEAR, hht_alpha=alpha),
    )


def _energy_balance(alpha: float, speed_kmh: float, n_steps: int):
    """Total energy E(t) - E(0), accumulated work of the moving contacts, and the
    oscillation energy E(0) - E_static, for a run started from static
    equilibrium with car bodies moving up and wheels down at 0.05 m/s.

    E = 1/2 v'Mv + 1/2 u'Ku + sum_j phi(delta_j) - f_g'u with the linear contact
    potential phi(d) = 1/2 k_H d^2 + c d, c = F0 - k_H delta0 (F = k_H d + c).

    The contact operator G(t) moves with the wheels, so E is not conserved: the
    trapezoidal rule (alpha = 0) gives exactly, per step,

        E_{n+1} - E_n = 1/2 k_H [g(G_{n+1}, u_{n+1}) g(G_{n+1}, u_n)
                                 - g(G_n, u_{n+1}) g(G_n, u_n)]
                        + c/2 [(G_{n+1} - G_n)(u_{n+1} + u_n)]

    (multiply the averaged equation of motion by u_{n+1} - u_n), the discrete
    counterpart of the power sum_j F_j v dw_r/dx(x_j) of the moving contacts.
    """
    cfg = _undamped_glued_config(alpha, speed_kmh)
    m = build_model(cfg)
    # the identity below uses the plain linear contact spring: leave the local
    # rail flexibility (a position-dependent series compliance) out of this check
    m.coupling.local_flexibility = False
    assert m.C.nnz == 0 or abs(m.C).max() == 0.0
    law = m.coupling.law
    c_aff = law.F0 - law.k_H * law.delta0
    st = solve_static(m.K, m.gravity, m.coupling)
    dt = cfg.simulation.dt
    integ = HHT(m.M, m.C, m.K, dt, HHTParameters(alpha), m.coupling, newton_tol=1e-12)
    nw = m.coupling.n_wheels
    v0 = np.zeros(m.n_dofs)
    v0[m.dofmap["vehicle"].dof(np.arange(nw), "car")] = 0.05
    v0[m.dofmap["vehicle"].dof(np.arange(nw), "wheel")] = -0.05
    # static equilibrium, undamped: a0 = 0 is consistent (massless ballast nodes allowed)
    s = integ.initial_state(st.u, v0, np.zeros(m.n_dofs), load=m.gravity)

    def energy(u, vel, t):
        g = m.coupling.geometry(t).gaps(u)
        return (
            0.5 * vel @ (m.M @ vel)
            + 0.5 * u @ (m.K @ u)
            + np.sum(0.5 * law.k_H * g**2 + c_aff * g)
            - m.gravity @ u
        )

    E0 = energy(s.u, s.v, s.t)
    E_osc = E0 - energy(s.u, np.zeros(m.n_dofs), s.t)
    dE, W = np.empty(n_steps), np.empty(n_steps)
    work = 0.0
    for i in range(n_steps):
        G0 = m.coupling.geometry(s.t)
        s1 = integ.step(s, m.gravity)
        G1 = m.coupling.geometry(s1.t)
        a1, b1 = G1.gaps(s1.u), G1.gaps(s.u)
        a0, b0 = G0.gaps(s1.u), G0.gaps(s.u)
        work += np.sum(0.5 * law.k_H * (a1 * b1 - a0 * b0) + 0.5 * c_aff * (a1 + b1 - a0 - b0))
        s = s1
        dE[i], W[i] = energy(s.u, s.v, s.t) - E0, work
    return dE, W, E_osc


def test_energy_balance_undamped_trapezoidal_slow_vehicle():
    # 1 km/h, 0.2 s: the wheels move 5.6 cm, a tenth of a sleeper bay
    dE, W, E_osc = _energy_balance(0.0, 1.0, 1000)
    assert E_osc > 10.0  # J: the perturbation is a real oscillation (38 J)
    # exact discrete balance: round-off of energies ~1e5 J (gravity potential)
    # and the Newton tolerance 1e-12 m x 1e5 N; 1e-7 of E_osc = 4 uJ
    assert np.max(np.abs(dE - W)) < 1e-7 * E_osc
    # the moving contacts do work even at 1 km/h: the static deflection under a
    # wheel changes with its position in the bay (here 2.6 % of E_osc)
    assert np.max(np.abs(W)) > 1e3 * np.max(np.abs(dE - W))


def test_energy_balance_detects_numerical_dissipation():
    """The balance above must fail for HHT alpha < 0, which dissipates energy."""
    dE, W, E_osc = _energy_balance(-0.05, 1.0, 1000)
    residual = dE - W
    # alpha = -0.05 removes energy from the high (track) modes: measured -0.4 %
    # of E_osc after 0.2 s, 4 orders of magnitude above the alpha = 0 residual
    assert residual[-1] < -1e-4 * E_osc
    assert np.all(residual[10:] <= 1e-7 * E_osc)  # never creates energy (same round-off)


# ---------------------------------------------------------------------------
# 5. receptance
# ---------------------------------------------------------------------------


def test_receptance_peaks():
    """Mid-span receptance of the paper's track (Fig. 5b: 74, 290, 1065 Hz).

    The peaks are located here as the maxima of |H| in three bands, not with the
    module's own peak detector.
    """
    f = np.arange(40.0, 1201.0, 1.0)  # 1 Hz steps: 1.4 % of 74 Hz, below the 5 % band
    rec = receptance2d(RunConfig(), frequencies=f)
    amp = np.abs(rec.response)

    def peak(lo, hi):
        sel = (f >= lo) & (f <= hi)
        i = int(np.argmax(amp[sel]))
        assert 0 < i < sel.sum() - 1, f"maximum at the edge of [{lo}, {hi}] Hz: no peak"
        return f[sel][i]

    # 5 %: the tolerance on the paper's values read from the text
    assert peak(40, 150) == pytest.approx(74.0, rel=0.05)
    assert peak(200, 450) == pytest.approx(290.0, rel=0.05)
    # pinned-pinned: the band around the paper's 1065 Hz
    assert 1000.0 <= peak(800, 1200) <= 1100.0


# ---------------------------------------------------------------------------
# 6. rail ends
# ---------------------------------------------------------------------------

#: 20 sleeper bays (12 m): the sleepers keep their position relative to the wheels
END_SHIFT = 20 * TrackParams().sleeper_spacing


class ShiftedProfile:
    """``profile.vertical(x - shift)``: the same heights under the wheels after the
    rail start moved ``shift`` metres back."""

    def __init__(self, profile, shift: float):
        self.profile, self.shift = profile, shift
        self.name = f"{profile.name}+{shift:g}m"

    def vertical(self, x):
        return self.profile.vertical(np.asarray(x) - self.shift)


def _end_pair(irregularity: str):
    base = RunConfig(speed_kmh=300, irregularity=irregularity)
    far = base.replace(
        track=dataclasses.replace(base.track, length=track_length(base) + 2 * END_SHIFT),
        simulation=dataclasses.replace(
            base.simulation, end_margin=base.simulation.end_margin + END_SHIFT
        ),
    )
    m_base = build_model(base)
    m_far = build_model(far, profile=ShiftedProfile(m_base.profile, END_SHIFT))
    r_base, r_far = simulate(m_base), simulate(m_far)
    # same relative geometry: positions differ by exactly the shift
    np.testing.assert_allclose(r_far.position - r_base.position, END_SHIFT, atol=1e-9)
    return r_base, r_far


@pytest.mark.parametrize("irregularity", ["smooth", "D11"])
def test_rail_ends_do_not_affect_peak_contact_force(irregularity):
    r_base, r_far = _end_pair(irregularity)
    p0, p1 = r_base.contact_force.max(axis=0), r_far.contact_force.max(axis=0)
    # 0.5 %: the tolerance for the end effect on what a user reads
    np.testing.assert_allclose(p1, p0, rtol=5e-3)


# ---------------------------------------------------------------------------
# 7. convergence in dt and mesh
# ---------------------------------------------------------------------------


@pytest.mark.slow
def test_peak_contact_force_converges_in_dt_and_mesh():
    peaks = {}
    for epb in (4, 8):
        for dt in (0.4e-3, 0.2e-3, 0.1e-3):
            cfg = RunConfig(
                track2d=Track2DOptions(elements_per_bay=epb), simulation=SimulationOptions(dt=dt)
            )
            peaks[epb, dt] = run(cfg).contact_force.max()
    finest = peaks[8, 0.1e-3]
    spread = max(abs(p / finest - 1) for p in peaks.values())
    # measured: all six within 0.15 % of the finest (134.0 kN); at that level the
    # step-to-step differences no longer shrink monotonically, so the test bounds
    # the spread: 0.5 %, half the 1 %
    assert spread < 5e-3, peaks
    # 1 %: the bound between the two finest time steps
    assert abs(peaks[8, 0.2e-3] / finest - 1) < 1e-2
    assert abs(peaks[4, 0.1e-3] / finest - 1) < 1e-2


@pytest.mark.slow
def test_peak_contact_force_mesh_refinement_to_32_elements_per_bay():
    # measured: 134.16 / 134.01 / 133.95 / 133.93 kN for 4 / 8 / 16 / 32 elements
    # per bay at dt = 0.1 ms (without the local rail flexibility the sequence was
    # 140.4 / 139.2 / 136.7 / 135.2 kN: first-order, through the shear bubble)
    peaks = [
        run(
            RunConfig(
                track2d=Track2DOptions(elements_per_bay=epb),
                simulation=SimulationOptions(dt=0.1e-3),
            )
        ).contact_force.max()
        for epb in (4, 8, 16, 32)
    ]
    d = np.abs(np.diff(peaks))
    # convergence: successive mesh differences shrink
    assert np.all(d[1:] < d[:-1]), peaks
    # 0.1 %: the two finest meshes agree far better than the 1 % the issue asks for
    assert d[-1] / peaks[-1] < 1e-3, peaks


@pytest.mark.slow
def test_band_limited_rail_acceleration_converges():
    # what a user reads for the rail: the peak acceleration in the reported band
    # (500 Hz, the paper's). Measured 29 / 28 / 28 m/s^2 (D13, 200 km/h) for
    # 4 el./bay at 0.2 ms, 8 and 16 el./bay at 0.1 ms
    vals = []
    for epb, dt in ((4, 0.2e-3), (8, 0.1e-3), (16, 0.1e-3)):
        cfg = RunConfig(
            speed_kmh=200,
            irregularity="D13",
            track2d=Track2DOptions(elements_per_bay=epb),
            simulation=SimulationOptions(dt=dt),
        )
        vals.append(run(cfg).summary()["rail_acceleration_peak_m_s2"])
    # 2 %: the two finest agree to the filter's edge effects; 10 % for the default
    assert abs(vals[2] / vals[1] - 1) < 0.02, vals
    assert abs(vals[0] / vals[2] - 1) < 0.10, vals
