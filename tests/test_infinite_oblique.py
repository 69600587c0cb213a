"""Oblique-incidence reflection of the infinite-element / Lysmer-Kuhlemeyer boundary.

A plane-strain slab (hex8, one element thick, u_z = 0 and both z-layers of
nodes tied) carries a plane P pulse that hits the bottom boundary at an angle
``theta``. The pulse is made by the traction of the P plane wave applied on
the top surface with the trace delay ``x sin(theta) / c_p``: the downgoing
solution with that traction is the pure P wave (uniqueness of the half-space
problem with a radiation condition), so no SV is sent apart from the strip
ends' edge waves. The reflected field is the difference between the slab and
a deeper reference slab (its own bottom echo arrives after the record); at
receivers above the boundary it is split into upgoing P and SV by their
polarisations, and the reflected energy fraction is

    E_r / E_i = (int a_P^2 + (c_s cos theta_s) / (c_p cos theta) int a_S^2) / int a_i^2

(plane-wave energy fluxes through the boundary, ``a`` velocity amplitudes).

Theory (Lysmer & Kuhlemeyer 1969, the viscous boundary with ``a = b = 1``):
the dashpots ``sigma_yy = rho c_p v_y``, ``sigma_xy = rho c_s v_x`` absorb a
plane P wave exactly at normal incidence only; at an angle the reflected P and
SV amplitudes follow from the two boundary conditions (:func:`lk_reflection`).

The measured fractions are written to the log and to the JUnit report
(``record_property``): they are the numbers of ``docs/benchmarks.md``.
"""

from __future__ import annotations

import logging

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from boxmesh import box_mesh
from railvti.fem.assembly import ElementGroup, Pattern
from railvti.fem.elements.hex8 import hex8_mass, hex8_stiffness
from railvti.fem.elements.infinite import infinite_face_matrices, lysmer_damping
from railvti.fem.materials import ElasticMaterial

log = logging.getLogger(__name__)

# the project's JUnit family is xunit2, which warns about testcase properties but
# still writes them: they are the point of these tests
pytestmark = pytest.mark.filterwarnings("ignore:record_property is incompatible")

MAT = ElasticMaterial(E=5.0e7, nu=0.25, density=2000.0)
CP, CS = MAT.wave_speeds
LAM, MU = MAT.lame
RHO = MAT.density

H = 1.0  # element size (m)
LAMBDA = 12.0 * H  # dominant P wavelength of the Ricker pulse (12 elements)
WIDTH = 9 * LAMBDA  # slab width (m)
DEPTH = 4 * LAMBDA  # truncated slab depth (m)
REF_DEPTH = 7 * LAMBDA  # reference slab depth (m)
D_REC = 1 * LAMBDA  # receiver height above the bottom boundary (m)
X_REC = np.arange(6.0, 8.01, 0.5) * LAMBDA  # receiver abscissae (m)
PULSE = 2.4 * LAMBDA  # spatial length of the Ricker pulse (m)


# --------------------------------------------------------------------------- theory


def _plane_wave(s, d):
    """Stress / (i omega) of the plane wave u = d exp(i omega (s.x - t)): (2, 2)."""
    return LAM * (d @ s) * np.eye(2) + MU * (np.outer(d, s) + np.outer(s, d))


def lk_reflection(
    theta: float,
    boundary: str = "viscous",
    decay_length: float | None = None,
    omega: float | None = None,
) -> tuple[complex, complex, float]:
    """Plane P wave at ``theta`` (rad, from the normal) on a boundary of the medium y > 0.

    ``boundary``: "viscous" (Lysmer-Kuhlemeyer: sigma_yy = rho c_p v_y,
    sigma_xy = rho c_s v_x at y = 0) or "rigid" (u = 0). With ``decay_length``
    L (and ``omega``, rad/s) the viscous boundary also carries the stiffness of
    the continuum decaying infinite element, the far field
    ``u = U exp(i k_x x + y / L)`` (y < 0): ``K = L/2 B^H D B`` per unit area,
    ``B`` the plane-strain strain operator of the gradient ``(i k_x, 1/L)``.

    Returns
    -------
    R_pp, R_ps : complex
        Reflected P and SV velocity amplitudes per unit incident amplitude.
    energy : float
        Reflected energy fraction (flux through the boundary).
    """
    p = np.sin(theta) / CP  # horizontal slowness, shared by all waves
    ths = np.arcsin(p * CS)
    waves = {  # slowness s and polarisation d (x, y)
        "i": (np.array([p, -np.cos(theta) / CP]), np.array([np.sin(theta), -np.cos(theta)])),
        "rp": (np.array([p, np.cos(theta) / CP]), np.array([np.sin(theta), np.cos(theta)])),
        "rs": (np.array([p, np.cos(ths) / CS]), np.array([np.cos(ths), -np.sin(ths)])),
    }
    Kie = np.zeros((2, 2))
    if decay_length is not None:
        gx, gy = 1j * omega * p, 1.0 / decay_length
        B = np.array([[gx, 0], [0, gy], [gy, gx]])
        D = np.array([[LAM + 2 * MU, LAM, 0], [LAM, LAM + 2 * MU, 0], [0, 0, MU]])
        Kie = 0.5 * decay_length * B.conj().T @ D @ B
    Z = np.diag([RHO * CS, RHO * CP])
    rows = []
    for s, d in waves.values():
        if boundary == "rigid":
            rows.append(d.astype(complex))
        else:  # sigma_.y = Z v + K u, sigma = i w S, v = -i w d, u = d (per amplitude)
            S = _plane_wave(s, d)
            rows.append(S[:, 1] + Z @ d + (1j / omega if omega else 0.0) * (Kie @ d))
    A = np.column_stack(rows[1:])
    R_pp, R_ps = np.linalg.solve(A, -rows[0])
    energy = abs(R_pp) ** 2 + (CS * np.cos(ths)) / (CP * np.cos(theta)) * abs(R_ps) ** 2
    return complex(R_pp), complex(R_ps), float(energy)


def ricker_weighted_reflection(theta: float, decay_length: float) -> float:
    """Energy fraction of the K + C boundary averaged over the Ricker pulse's energy
    spectrum (Parseval: each frequency reflects independently)."""
    f0 = CP / LAMBDA
    f = np.linspace(0.01, 4.0, 400) * f0
    w = (f / f0) ** 4 * np.exp(-2 * (f / f0) ** 2)  # |Ricker spectrum|^2
    e = np.array([lk_reflection(theta, "viscous", decay_length, 2 * np.pi * fi)[2] for fi in f])
    return float(np.sum(w * e) / np.sum(w))


def test_theory_limits():
    # normal incidence: LK dashpots absorb exactly (round-off)
    assert lk_reflection(0.0)[2] == pytest.approx(0.0, abs=1e-24)
    # rigid wall reflects all energy at any angle (energy conservation, round-off)
    for th in (0.0, 0.3, 0.8, 1.2):
        assert lk_reflection(th, "rigid")[2] == pytest.approx(1.0, rel=1e-12)


# --------------------------------------------------------------------------- FE slab


def ricker(t, f0, t0):
    x = (np.pi * f0 * (t - t0)) ** 2
    return (1 - 2 * x) * np.exp(-x)


def slab_response(
    theta: float, depth: float, bottom: str, decay_length: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Velocities (nt + 1, n_rec, 2) at the receivers and the time axis (s).

    ``bottom``: "C" (LK dashpots), "KC" (infinite elements K + C, as in the 3D
    track; ``decay_length`` default = depth, the source-to-boundary distance)
    or "fixed". The sides carry LK dashpots.
    """
    nx, ny = int(round(WIDTH / H)), int(round(depth / H))
    nodes, conn = box_mesh(nx, ny, 1, WIDTH, depth, H)
    nodes[:, 1] -= depth  # top at y = 0
    nn = len(nodes)
    npl = (nx + 1) * (ny + 1)
    # plane strain: u_z = 0, z-layers tied -> 2 DOFs per plane node
    plane = np.arange(nn) % npl
    d3 = (3 * np.arange(nn)[:, None] + np.arange(2)).ravel()
    d2 = (2 * plane[:, None] + np.arange(2)).ravel()
    P = sp.csc_matrix((np.ones(d3.size), (d3, d2)), shape=(3 * nn, 2 * npl))

    def nid(i, j, k):
        return (k * (ny + 1) + j) * (nx + 1) + i

    i = np.arange(nx)
    j = np.arange(ny)
    faces = {
        "bottom": np.stack([nid(i, 0, 0), nid(i + 1, 0, 0), nid(i + 1, 0, 1), nid(i, 0, 1)], 1),
        "left": np.stack([nid(0, j, 0), nid(0, j + 1, 0), nid(0, j + 1, 1), nid(0, j, 1)], 1),
        "right": np.stack([nid(nx, j, 0), nid(nx, j + 1, 0), nid(nx, j + 1, 1), nid(nx, j, 1)], 1),
    }
    hdofs = (3 * conn[:, :, None] + np.arange(3)).reshape(-1, 24)
    gh = ElementGroup(hdofs, "hex")
    groups = {
        k: ElementGroup((3 * f[:, :, None] + np.arange(3)).reshape(-1, 12), k)
        for k, f in faces.items()
    }
    pat = Pattern(3 * nn, [gh, *groups.values()])
    X = nodes[conn]
    z12 = {g: np.zeros((len(faces[k]), 12, 12)) for k, g in groups.items()}
    Kf, Cf = dict(z12), dict(z12)
    for side in ("left", "right"):
        Cf[groups[side]] = lysmer_damping(nodes[faces[side]], RHO, CP, CS)
    if bottom in ("C", "KC"):
        Kb, _, Cb = infinite_face_matrices(
            nodes[faces["bottom"]], (0.0, -1.0, 0.0), MAT, decay_length or depth
        )
        Cf[groups["bottom"]] = Cb
        if bottom == "KC":
            Kf[groups["bottom"]] = Kb
    K = P.T @ pat.assemble({gh: hex8_stiffness(X, MAT.D), **Kf}) @ P
    M = P.T @ pat.assemble({gh: hex8_mass(X, MAT.density), **z12}) @ P
    C = P.T @ pat.assemble({gh: np.zeros((len(conn), 24, 24)), **Cf}) @ P
    n2 = 2 * npl
    free = np.arange(n2)
    if bottom == "fixed":
        free = np.setdiff1d(free, (2 * np.arange(nx + 1)[:, None] + np.arange(2)).ravel())
    K, M, C = (A.tocsr()[free][:, free].tocsc() for A in (K, M, C))

    # top traction of the plane P wave u = k f(t - k.x / c_p), k = (sin, -cos):
    # sigma n = -(f' / c_p) (lam e_y + 2 mu k k_y), applied with the trace delay
    k = np.array([np.sin(theta), -np.cos(theta)])
    tvec = -(LAM * np.array([0.0, 1.0]) + 2 * MU * k * k[1]) / CP
    top = np.arange(nx + 1) + ny * (nx + 1)  # plane nodes at y = 0
    trib = np.full(nx + 1, H * H)  # plane-strain slab of thickness H
    trib[[0, -1]] *= 0.5
    fvec = np.zeros(n2)
    delay = np.zeros(n2)
    for c in range(2):
        fvec[2 * top + c] = trib * tvec[c]
        delay[2 * top + c] = nodes[top, 0] * np.sin(theta) / CP
    fvec, delay = fvec[free], delay[free]
    f0 = CP / LAMBDA
    t0 = 1.2 / f0

    jr = int(round((depth - DEPTH + D_REC) / H))  # same depth below the top in every slab
    ir = np.rint(X_REC / H).astype(int)
    rec = np.searchsorted(free, (2 * (jr * (nx + 1) + ir)[:, None] + np.arange(2)).ravel())

    dt = 0.25 * H / CP
    # record: the last (SV) reflection has passed the receivers
    t_end = (
        t0
        + 1.2 / f0
        + (
            X_REC.max() * np.sin(theta)
            + (DEPTH - D_REC) * np.cos(theta)
            + D_REC * (np.cos(theta) + np.cos(np.arcsin(np.sin(theta) * CS / CP)) * CP / CS)
        )
        / CP
    )
    nt = int(np.ceil(t_end / dt))
    beta, gam = 0.25, 0.5  # average acceleration: no numerical damping
    lu = spla.splu(
        (M / (beta * dt * dt) + C * (gam / (beta * dt)) + K).tocsc(), permc_spec="MMD_AT_PLUS_A"
    )
    u = np.zeros(K.shape[0])
    v = np.zeros_like(u)
    a = np.zeros_like(u)
    out = np.zeros((nt + 1, rec.size))
    for s in range(nt):
        t = (s + 1) * dt
        rhs = (
            fvec * ricker(t - delay, f0, t0)
            + M @ (u / (beta * dt * dt) + v / (beta * dt) + (0.5 / beta - 1) * a)
            + C @ (gam / (beta * dt) * u + (gam / beta - 1) * v + dt * (gam / (2 * beta) - 1) * a)
        )
        u1 = lu.solve(rhs)
        a1 = (u1 - u) / (beta * dt * dt) - v / (beta * dt) - (0.5 / beta - 1) * a
        v = v + dt * ((1 - gam) * a + gam * a1)
        u, a = u1, a1
        out[s + 1] = v[rec]
    return out.reshape(nt + 1, -1, 2), np.arange(nt + 1) * dt


def measured_reflection(
    theta: float, bottom: str, ref=None, decay_length: float | None = None
) -> tuple[float, float, float]:
    """(energy fraction, R_P, R_S) at the receivers; R are rms velocity-amplitude ratios."""
    v, _ = slab_response(theta, DEPTH, bottom, decay_length)
    if ref is None:
        ref, _ = slab_response(theta, REF_DEPTH, "C")
    vr = ref[: v.shape[0]]
    ths = np.arcsin(np.sin(theta) * CS / CP)
    d_i = np.array([np.sin(theta), -np.cos(theta)])
    D = np.column_stack([[np.sin(theta), np.cos(theta)], [np.cos(ths), -np.sin(ths)]])
    amp = np.linalg.solve(D, (v - vr).reshape(-1, 2).T).T.reshape(v.shape)  # (nt, nrec, 2)
    e_i = np.sum((vr @ d_i) ** 2)
    e_p = np.sum(amp[..., 0] ** 2)
    e_s = np.sum(amp[..., 1] ** 2)
    ratio = (CS * np.cos(ths)) / (CP * np.cos(theta))
    return float((e_p + ratio * e_s) / e_i), float(np.sqrt(e_p / e_i)), float(np.sqrt(e_s / e_i))


def _ref(theta, cache={}):  # noqa: B006 - module-level memo of the reference runs
    if theta not in cache:
        cache[theta] = slab_response(theta, REF_DEPTH, "C")[0]
    return cache[theta]


#: decay lengths of the K + C boundary: the source distance (the recommendation of
#: fem.elements.infinite) and one wavelength (the 3D track's bottom, L = 3 m, is
#: ~0.9 subgrade P wavelengths at its 74 Hz resonance)
DECAYS = {"KC": DEPTH, "KC_short": LAMBDA}


@pytest.mark.slow
@pytest.mark.parametrize("angle_deg", [0.0, 30.0, 45.0])
def test_oblique_p_reflection(angle_deg, record_property):
    theta = np.radians(angle_deg)
    ref = _ref(theta)
    res = {"C": measured_reflection(theta, "C", ref)}
    for key, L in DECAYS.items():
        res[key] = measured_reflection(theta, "KC", ref, L)
    R_pp, R_ps, e_th = lk_reflection(theta)
    theory = {"C": e_th, **{k: ricker_weighted_reflection(theta, L) for k, L in DECAYS.items()}}
    tag = f"theta{angle_deg:g}"
    record_property(f"{tag}_R_P_theory_C", abs(R_pp))
    record_property(f"{tag}_R_S_theory_C", abs(R_ps))
    for key, (e, rp, rs) in res.items():
        record_property(f"{tag}_energy_{key}", e)
        record_property(f"{tag}_energy_theory_{key}", theory[key])
        record_property(f"{tag}_R_P_{key}", rp)
        record_property(f"{tag}_R_S_{key}", rs)
        log.info(
            "P wave at %g deg, bottom %s: reflected energy %.4f (theory %.4f), rms R_P "
            "%.3f, R_S %.3f",
            angle_deg,
            key,
            e,
            theory[key],
            rp,
            rs,
        )
    # loose sanity bound on the LK dashpots: exact only at normal incidence, theory
    # gives < 1 % of the energy up to 45 deg; 30 % would mean a broken boundary
    assert res["C"][0] < 0.3
    # dashpots against LK theory: the measure sees the strip ends' edge waves
    # (all angles) and the discretisation (12 elements per wavelength); 0.5 % of the
    # incident energy is loose for both
    assert abs(res["C"][0] - theory["C"]) < 0.005
    # K + C against the continuum decaying-element theory over the pulse spectrum:
    # the edge waves arrive at grazing angles, where K + C reflects strongly, so
    # 2 % absolute or 10 % of the theory
    for key in DECAYS:
        assert abs(res[key][0] - theory[key]) < max(0.02, 0.1 * theory[key])


@pytest.mark.slow
def test_measure_sees_a_rigid_bottom(record_property):
    """The measure can fail: a fixed bottom reflects all the energy (theory: 1)."""
    theta = np.radians(30.0)
    e, rp, rs = measured_reflection(theta, "fixed", _ref(theta))
    record_property("theta30_energy_fixed", e)
    log.info(
        "P wave at 30 deg on a fixed bottom: reflected energy %.3f (R_P %.3f, R_S %.3f)", e, rp, rs
    )
    # energy conservation at a rigid wall; 10 % for discretisation and edge waves
    assert abs(e - 1.0) < 0.1
