"""Track irregularities: PSD conformity, variance, presets, evaluation, report and CLI."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from railvti.contact.irregularity import (
    FRA_PSD,
    PAPER_PSD,
    PRESETS,
    IrregularityError,
    IrregularitySpec,
    Preset,
    band_frequencies,
    cosine_sum,
    cross_level_angle_psd,
    cross_level_psd,
    generate,
    preset_names,
    profile_from_name,
    smooth,
    vertical_psd,
)
from scipy.integrate import quad
from scipy.signal import welch

BAND = (2.0 * np.pi / 25.0, 2.0 * np.pi / 3.0)  # rad/m, wavelengths 3-25 m


def _band_integral(fun, p) -> float:
    return quad(fun, *BAND, args=(p,), epsabs=0.0, epsrel=1e-10)[0]


def _period_profile(name: str, dx: float = 0.25):
    """Profile over exactly one fundamental period L = 2 pi / dOmega.

    All frequency differences are multiples of dOmega, so over L the cross terms
    of the cosine sum average to zero and the sample mean square equals
    sum a_k^2 / 2 up to sum-frequency terms of relative size ~1/(Omega_min L) ~ 1e-3.
    """
    _, d_omega = band_frequencies(PRESETS[Preset(name)])
    length = 2.0 * np.pi / d_omega
    return profile_from_name(name, length=length, dx=dx)


# --------------------------------------------------------------------------- PSD formulas


def test_paper_sigma_vertical_from_eq8_integral():
    # Independent numerical integration of Eq. 8 with the paper's constants
    # (one-sided convention) reproduces the quoted 2.96 mm; 0.005 mm = rounding of the quote.
    sigma = np.sqrt(_band_integral(vertical_psd, PAPER_PSD))
    assert sigma == pytest.approx(2.96e-3, abs=0.005e-3)


def test_psd_formulas_against_hand_evaluation():
    p = PAPER_PSD
    w = 0.7
    den = (p.omega_r**2 + w**2) * (p.omega_c**2 + w**2)
    phi_v = p.A * p.omega_c**2 / den
    phi_theta = p.A / p.l**2 * p.omega_c**2 * w**2 / (den * (p.omega_s**2 + w**2))
    # pure float arithmetic on both sides: 1e-12 relative is rounding only
    assert vertical_psd(w, p) == pytest.approx(phi_v, rel=1e-12)
    assert cross_level_angle_psd(w, p) == pytest.approx(phi_theta, rel=1e-12)
    # cross-level as height difference c = 2 l theta
    assert cross_level_psd(w, p) == pytest.approx((2 * p.l) ** 2 * phi_theta, rel=1e-12)


def test_fra_cross_level_matches_published_form():
    # FRA: S_c = 4 k A_v Omega_c^2 / ((Omega^2+Omega_c^2)(Omega^2+Omega_s^2)), k = 0.25,
    # A_v in cm^2 rad/m -> m^2 (1e-4). Class 4: A_v = 0.5376, Omega_s = 1.1312.
    w = np.array([0.3, 1.0, 2.0])
    k, a_v, om_c, om_s = 0.25, 0.5376e-4, 0.8245, 1.1312
    s_c = 4 * k * a_v * om_c**2 / ((w**2 + om_c**2) * (w**2 + om_s**2))
    s_v = k * a_v * om_c**2 / (w**2 * (w**2 + om_c**2))
    # same closed form, rearranged: rounding only
    np.testing.assert_allclose(cross_level_psd(w, FRA_PSD[4]), s_c, rtol=1e-12)
    np.testing.assert_allclose(vertical_psd(w, FRA_PSD[4]), s_v, rtol=1e-12)


# --------------------------------------------------------------------------- variance


@pytest.mark.parametrize("name", ["D11", "german-low", "fra-3"])
def test_amplitudes_give_band_variance(name):
    spec = PRESETS[Preset(name)]
    prof = generate(spec)
    ens_v = 0.5 * np.sum(prof.amplitude_vertical**2)
    ens_c = 0.5 * np.sum(prof.amplitude_cross**2)
    # midpoint rule with N = 901 on smooth PSDs: error ~ dOmega^2/24 |Phi''|/Phi ~ 1e-5
    assert ens_v == pytest.approx(_band_integral(vertical_psd, spec.psd), rel=1e-4)
    assert ens_c == pytest.approx(_band_integral(cross_level_psd, spec.psd), rel=1e-4)


@pytest.mark.parametrize("name", ["D11", "D12", "D13", "german-high", "fra-5"])
def test_generated_sigma_matches_psd_integral(name):
    prof = _period_profile(name)
    z = prof.vertical_samples[:-1]  # drop the end point: samples cover exactly one period
    c = prof.cross_level_samples[:-1]
    sigma_v = np.sqrt(_band_integral(vertical_psd, prof.spec.psd))
    sigma_c = np.sqrt(_band_integral(cross_level_psd, prof.spec.psd))
    # over one fundamental period the cross terms vanish (see _period_profile); the
    # sum-frequency residue is ~1e-3, so 1 % can only fail if the amplitudes are wrong
    # (a missing factor 2 in a_k^2 or a two-sided PSD is off by 29-41 %)
    assert np.sqrt(np.mean(z**2)) == pytest.approx(sigma_v, rel=0.01)
    assert np.sqrt(np.mean(c**2)) == pytest.approx(sigma_c, rel=0.01)


# --------------------------------------------------------------------------- PSD conformity


@pytest.mark.parametrize("name", ["D11", "D13", "german-high", "fra-4"])
def test_welch_psd_matches_eq8_eq9_in_band(name):
    prof = _period_profile(name)
    dx = prof.dx
    seg = 100.0  # m: resolution 2 pi / 100 = 0.063 rad/m, ~30 frequencies per bin
    p = prof.spec.psd
    for samples, model in (
        (prof.vertical_samples[:-1], vertical_psd),
        (prof.cross_level_samples[:-1], cross_level_psd),
    ):
        f, g = welch(samples, fs=1.0 / dx, window="hann", nperseg=int(round(seg / dx)))
        w = 2.0 * np.pi * f  # rad/m
        phi = g / (2.0 * np.pi)  # per cycle/m -> per rad/m
        res = 2.0 * np.pi / seg
        inside = (w > BAND[0] + 2 * res) & (w < BAND[1] - 2 * res)  # Hann main lobe ±2 bins
        err = np.log(phi[inside] / model(w[inside], p))
        assert inside.sum() >= 20
        # Welch with K ~ 2 L / seg ~ 60 half-overlapping Hann segments: relative standard
        # error ~ sqrt(1.06 / K) ~ 0.13 for a Gaussian process (less for fixed-amplitude
        # cosines). Mean over >= 20 bins: 0.05 ~ 2 standard errors of the mean;
        # rms <= 0.15 ~ one standard error; any bin <= 0.4 ~ 3 standard errors.
        assert abs(err.mean()) < 0.05
        assert np.sqrt(np.mean(err**2)) < 0.15
        assert np.abs(err).max() < 0.4


# --------------------------------------------------------------------------- evaluation


def test_interpolation_matches_cosine_sum():
    prof = profile_from_name("D12", length=60.0)
    x = np.random.default_rng(3).uniform(0.0, 60.0, 200)
    exact_v = cosine_sum(x, prof.omega, prof.amplitude_vertical, prof.phase_vertical)
    exact_c = cosine_sum(x, prof.omega, prof.amplitude_cross, prof.phase_cross)
    # linear interpolation at dx = 1 cm: |error| <= dx^2/8 max|z''| <= dx^2/8 sum a_k Omega_k^2
    bound_v = prof.dx**2 / 8 * np.sum(prof.amplitude_vertical * prof.omega**2)
    bound_c = prof.dx**2 / 8 * np.sum(prof.amplitude_cross * prof.omega**2)
    assert np.max(np.abs(prof.vertical(x) - exact_v)) <= bound_v
    assert np.max(np.abs(prof.cross_level(x) - exact_c)) <= bound_c
    assert bound_v < 1e-6  # i.e. < 1 um, negligible against mm-size irregularities


def test_rails_from_vertical_and_cross_level():
    prof = profile_from_name("D11", length=30.0)
    x = np.linspace(0.0, 30.0, 77).reshape(7, 11)  # any shape is accepted
    v, c = prof.vertical(x), prof.cross_level(x)
    assert v.shape == x.shape
    # exact algebraic identities up to rounding
    np.testing.assert_allclose(prof.left(x) - prof.right(x), c, atol=1e-15)
    np.testing.assert_allclose(0.5 * (prof.left(x) + prof.right(x)), v, atol=1e-15)


def test_out_of_range_query_raises():
    prof = profile_from_name("D11", length=20.0)
    with pytest.raises(IrregularityError, match="covers"):
        prof.vertical(np.array([1.0, 20.5]))
    with pytest.raises(IrregularityError):
        prof.left(-0.1)


def test_smooth_profile_is_zero():
    prof = smooth(50.0)
    x = np.linspace(0.0, 50.0, 9)
    for fn in (prof.vertical, prof.cross_level, prof.left, prof.right):
        np.testing.assert_array_equal(fn(x), 0.0)
    assert profile_from_name("smooth", length=50.0).spec is None


# --------------------------------------------------------------------------- presets


def test_presets_and_seeds():
    assert set(preset_names()) == {
        "D11",
        "D12",
        "D13",
        "german-low",
        "german-high",
        *(f"fra-{i}" for i in range(1, 7)),
    }
    assert [PRESETS[Preset(n)].seed for n in ("D11", "D12", "D13")] == [11, 12, 13]
    for n in ("D11", "D12", "D13"):
        assert PRESETS[Preset(n)].psd == PAPER_PSD
        assert PRESETS[Preset(n)].n_frequencies == 901
    a = profile_from_name("D11", length=10.0)
    b = profile_from_name("d11", length=10.0)
    np.testing.assert_array_equal(a.vertical_samples, b.vertical_samples)  # deterministic
    c = profile_from_name("D12", length=10.0)
    assert not np.allclose(a.vertical_samples, c.vertical_samples)
    d = profile_from_name("D11", length=10.0, seed=12)
    np.testing.assert_array_equal(c.vertical_samples, d.vertical_samples)
    assert a.length == pytest.approx(10.0) and profile_from_name("D11").length == 120.0


def test_unknown_name_lists_valid_names():
    with pytest.raises(IrregularityError, match="D11.*german-low.*fra-6"):
        profile_from_name("D14")
    assert issubclass(IrregularityError, ValueError)


def test_invalid_spec_rejected():
    with pytest.raises(IrregularityError):
        IrregularitySpec(PAPER_PSD, wavelength_band=(25.0, 3.0))
    with pytest.raises(IrregularityError):
        IrregularitySpec(PAPER_PSD, dx=1.0)  # coarser than 1/10 of the shortest wavelength
    with pytest.raises(IrregularityError):
        profile_from_name("D11", length=-1.0)


# --------------------------------------------------------------------------- report and CLI


def test_cli_writes_csv_and_png(tmp_path, capsys):
    from railvti.cli import main

    rc = main(["irregularity", "--profile", "D13", "--out", str(tmp_path), "--length", "40"])
    assert rc == 0
    csv_path, png_path = tmp_path / "irregularity.csv", tmp_path / "irregularity.png"
    assert str(csv_path) in capsys.readouterr().out
    assert png_path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with csv_path.open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["x_m", "vertical_m", "cross_level_m", "left_m", "right_m"]
    data = np.array(rows[1:], dtype=float)
    prof = profile_from_name("D13", length=40.0)
    assert data[0, 0] == 0.0 and data[-1, 0] == pytest.approx(40.0)
    # CSV written with 10 significant digits: relative rounding <= 5e-10 per value
    np.testing.assert_allclose(data[:, 1], prof.vertical(data[:, 0]), rtol=1e-9, atol=0.0)
    # difference of rounded values of magnitude < 1e-2 m: 3 x 5e-12 m absolute
    np.testing.assert_allclose(data[:, 3] - data[:, 4], data[:, 2], rtol=0.0, atol=1.5e-11)


def test_cli_unknown_profile_exit_code(tmp_path, capsys):
    from railvti.cli import main

    assert main(["irregularity", "--profile", "nope", "--out", str(tmp_path)]) == 2
    assert "valid names" in capsys.readouterr().err


def test_report_smooth_profile(tmp_path):
    from railvti.irregularity_report import write_irregularity

    paths = write_irregularity(smooth(10.0), tmp_path / "sub")
    assert [p.name for p in paths] == ["irregularity.csv", "irregularity.png"]
    assert all(p.stat().st_size > 0 for p in paths)


def test_a_shifted_profile_is_the_same_surface_moved_along_the_track():
    from railvti.contact.irregularity import cosine_sum, profile_from_name

    p = profile_from_name("D11", length=30.0)
    q = p.shifted(12.0, 54.0)
    assert q.length == pytest.approx(54.0) and q.dx == pytest.approx(p.dx, rel=1e-3)
    # q's exact samples are p's cosine sums 12 m back (where p is defined: 12-42 m of q)
    inside = (q.x >= 12.0) & (q.x <= 42.0)
    for mine, amp, ph in (
        (q.vertical_samples, p.amplitude_vertical, p.phase_vertical),
        (q.cross_level_samples, p.amplitude_cross, p.phase_cross),
    ):
        ref = cosine_sum(q.x[inside] - 12.0, p.omega, amp, ph)
        np.testing.assert_allclose(mine[inside], ref, atol=1e-12 * np.abs(amp).sum())
    # 12 m is a whole number of grid steps: at p's nodes both interpolate exact samples
    assert abs(12.0 / p.dx - round(12.0 / p.dx)) < 1e-9
    on = p.x[(p.x > 0.5) & (p.x < 29.5)]
    np.testing.assert_allclose(
        q.vertical(on + 12.0), p.vertical(on), atol=1e-12 * np.abs(p.amplitude_vertical).sum()
    )
