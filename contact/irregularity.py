"""Random vertical track irregularities generated from power spectral densities.

The vertical profile and the cross-level of the track are sampled by the
spectral-representation method (sum of cosines with random phases) from the
PSDs of Eq. 8-9 of the reference paper (Clauss and Schiehlen form), restricted
to a band of wavelengths (3-25 m by default) with ``N = 901`` frequencies.

Conventions (all SI)
--------------------
* ``Omega`` is the spatial angular frequency in rad/m, ``Omega = 2 pi / lambda``.
* PSDs are **one-sided**: ``sigma**2 = integral_0^inf Phi(Omega) dOmega``. With
  the paper's constants this gives ``sigma_V = 2.96 mm`` over 3-25 m, the value
  the paper's EN 13848-5 calibration implies; a two-sided reading would give
  ``sqrt(2)`` times more.
* Spectral representation with ``Omega_k = Omega_min + (k - 1/2) dOmega``,
  ``dOmega = (Omega_max - Omega_min) / N``, phases ``phi_k ~ U[0, 2 pi)``::

      z(x) = sum_k a_k cos(Omega_k x + phi_k),   a_k = sqrt(2 Phi(Omega_k) dOmega)

  so that the ensemble variance ``sum_k a_k**2 / 2`` is the midpoint rule of
  ``integral_band Phi dOmega``.
* Eq. 9 (without the paper's trailing factor ``l``, which is dimensionally
  inconsistent) is the PSD of the cross-level *angle* ``theta`` in
  rad²/(rad/m), as in the German (ORE B176) spectra. The cross-level used here
  is the height difference between the rails, ``c = z_left - z_right = 2 l theta``
  (m), with ``2 l = 1.5 m`` the distance between the rail centres, so its PSD is
  ``(2 l)**2 Phi_theta``
  ``= 4 A Omega_c² Omega² / ((Omega_r²+Omega²)(Omega_c²+Omega²)(Omega_s²+Omega²))``
  in m²/(rad/m) (identical to the FRA cross-level form when ``Omega_r = 0``).
* Rails: ``z_left = z_V + c/2`` and ``z_right = z_V - c/2``; positive values
  are irregularity heights as the profile generator returns them (the sign
  convention of the wheel-rail coupling applies on top). The vertical profile
  and cross-level are independent (independent phases).
* A :class:`Profile` is sampled once on a uniform grid (default 1 cm) and
  evaluated by linear interpolation: for the shortest wavelength of 3 m the
  relative interpolation error is at most ``(2 pi dx / 3)**2 / 8 < 6e-6``, and a
  query costs microseconds regardless of ``N``, whereas the direct cosine sum
  costs ``O(N)`` per point (see :func:`cosine_sum` for the exact evaluation).
"""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "IrregularityError",
    "PSDParams",
    "IrregularitySpec",
    "Profile",
    "Preset",
    "PRESETS",
    "PAPER_PSD",
    "GERMAN_LOW_PSD",
    "GERMAN_HIGH_PSD",
    "FRA_PSD",
    "vertical_psd",
    "cross_level_angle_psd",
    "cross_level_psd",
    "band_frequencies",
    "cosine_sum",
    "generate",
    "smooth",
    "profile_from_name",
    "preset_names",
    "estimate_psd",
]


class IrregularityError(ValueError):
    """Invalid irregularity parameters, unknown preset or query outside the profile."""


# ---------------------------------------------------------------------------
# PSD model (Eq. 8-9)
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class PSDParams:
    """Constants of the vertical-profile and cross-level PSDs (Eq. 8-9).

    Parameters
    ----------
    A : float
        Roughness coefficient (m·rad, i.e. PSD in m²/(rad/m) times (rad/m)).
    omega_r, omega_c, omega_s : float
        Break frequencies Ω_r, Ω_c, Ω_s (rad/m); ``omega_r`` may be 0.
    l : float
        Half the distance between the rail centres (m); the cross-level height
        difference is ``2 l`` times the cross-level angle.
    """

    A: float
    omega_r: float
    omega_c: float
    omega_s: float
    l: float

    def __post_init__(self) -> None:
        for name in ("A", "omega_c", "omega_s", "l"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise IrregularityError(f"PSDParams.{name} must be finite and > 0, got {value!r}")
        if not (math.isfinite(self.omega_r) and self.omega_r >= 0.0):
            raise IrregularityError(
                f"PSDParams.omega_r must be finite and >= 0, got {self.omega_r!r}"
            )


def _common(Omega: ArrayLike, p: PSDParams) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    W = np.asarray(Omega, dtype=float)
    W2 = W * W
    return W2, p.omega_c**2 / ((p.omega_r**2 + W2) * (p.omega_c**2 + W2))


def vertical_psd(Omega: ArrayLike, p: PSDParams) -> NDArray[np.float64]:
    """One-sided PSD of the vertical profile, Eq. 8.

    ``Phi_V = A Omega_c² / ((Omega_r² + Omega²)(Omega_c² + Omega²))``.

    Parameters
    ----------
    Omega : array_like, shape (n,)
        Spatial angular frequency (rad/m), > 0 when ``omega_r == 0``.
    p : PSDParams

    Returns
    -------
    ndarray, shape (n,)
        PSD in m²/(rad/m).
    """
    _, core = _common(Omega, p)
    return p.A * core


def cross_level_angle_psd(Omega: ArrayLike, p: PSDParams) -> NDArray[np.float64]:
    """One-sided PSD of the cross-level angle, Eq. 9 (German/ORE B176 form).

    ``Phi_theta = (A / l²) Omega_c² Omega²``
    ``/ ((Omega_r²+Omega²)(Omega_c²+Omega²)(Omega_s²+Omega²))``.
    The paper's Eq. 9 carries an extra trailing factor ``l``; it makes the
    units m²/rad, which is neither an angle PSD nor a height PSD, and is
    therefore not applied.

    Parameters
    ----------
    Omega : array_like, shape (n,)
        Spatial angular frequency (rad/m).
    p : PSDParams

    Returns
    -------
    ndarray, shape (n,)
        PSD in rad²/(rad/m).
    """
    W2, core = _common(Omega, p)
    return (p.A / p.l**2) * core * W2 / (p.omega_s**2 + W2)


def cross_level_psd(Omega: ArrayLike, p: PSDParams) -> NDArray[np.float64]:
    """One-sided PSD of the cross-level as a rail height difference (m).

    ``Phi_C = (2 l)² Phi_theta`` with ``Phi_theta`` from
    :func:`cross_level_angle_psd` (Eq. 9), since ``c = 2 l theta``.

    Parameters
    ----------
    Omega : array_like, shape (n,)
        Spatial angular frequency (rad/m).
    p : PSDParams

    Returns
    -------
    ndarray, shape (n,)
        PSD in m²/(rad/m).
    """
    return (2.0 * p.l) ** 2 * cross_level_angle_psd(Omega, p)


#: the paper's constants, Eq. 10-14 (A = 3.65e-6 m·rad, l = 0.75 m)
PAPER_PSD = PSDParams(A=3.65e-6, omega_r=0.0206, omega_c=0.8246, omega_s=0.4380, l=0.75)

#: German low-disturbance spectrum: A_v = 4.032e-7 m·rad, Ω_c = 0.8246,
#: Ω_r = 0.0206, Ω_s = 0.4380 rad/m, b = 0.75 m. Source: ORE B176, "Bogies with
#: steered or steering wheelsets", Report No. 1, Utrecht 1989; tabulated e.g. in
#: W. Zhai, *Vehicle-Track Coupled Dynamics*, Springer 2020, ch. on track
#: irregularities. Its cross-level spectrum is given as an angle PSD, 1/(rad/m).
GERMAN_LOW_PSD = PSDParams(A=4.032e-7, omega_r=0.0206, omega_c=0.8246, omega_s=0.4380, l=0.75)

#: German high-disturbance spectrum: A_v = 1.080e-6 m·rad, otherwise as
#: :data:`GERMAN_LOW_PSD` (same source).
GERMAN_HIGH_PSD = PSDParams(A=1.080e-6, omega_r=0.0206, omega_c=0.8246, omega_s=0.4380, l=0.75)

# FRA classes (Hamid & Yang, "Analytical descriptions of track-geometry
# variations", FRA report DOT/FRA/ORD-83/03 (1983) and TRR 838 (1981); tabulated
# in V. K. Garg & R. V. Dukkipati, *Dynamics of Railway Vehicle Systems*,
# Academic Press 1984): vertical S_v = k A_v Ω_c² / (Ω² (Ω² + Ω_c²)) and
# cross-level S_c = 4 k A_v Ω_c² / ((Ω² + Ω_c²)(Ω² + Ω_s²)), both cm²/(rad/m),
# k = 0.25, A_v in cm²·rad/m. These are Eq. 8 and (2l)² × Eq. 9 with Ω_r = 0 and
# A = k A_v × 1e-4 m²/cm².
_FRA_K = 0.25
_FRA_OMEGA_C = 0.8245
_FRA_TABLE = {  # class: (A_v [cm² rad/m], Ω_s [rad/m])
    1: (1.2107, 0.6046),
    2: (1.0181, 0.9308),
    3: (0.6816, 0.8520),
    4: (0.5376, 1.1312),
    5: (0.2095, 0.8209),
    6: (0.0339, 0.4380),
}

#: FRA class (1-6) → PSD constants in the Eq. 8-9 form (see module source for the table)
FRA_PSD: Mapping[int, PSDParams] = MappingProxyType(
    {
        cls: PSDParams(
            A=_FRA_K * a_v * 1e-4, omega_r=0.0, omega_c=_FRA_OMEGA_C, omega_s=om_s, l=0.75
        )
        for cls, (a_v, om_s) in _FRA_TABLE.items()
    }
)


# ---------------------------------------------------------------------------
# Generation
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class IrregularitySpec:
    """Everything needed to generate one irregularity :class:`Profile`.

    Parameters
    ----------
    psd : PSDParams
        PSD constants.
    wavelength_band : tuple of float
        (shortest, longest) wavelength kept (m); default (3, 25).
    n_frequencies : int
        Number N of discrete frequencies (paper: 901).
    seed : int
        Seed of ``numpy.random.default_rng`` for the random phases.
    length : float
        The profile covers ``0 <= x <= length`` (m).
    dx : float
        Sampling step of the interpolation grid (m), at most 1 cm by default.
    """

    psd: PSDParams
    wavelength_band: tuple[float, float] = (3.0, 25.0)
    n_frequencies: int = 901
    seed: int = 0
    length: float = 120.0
    dx: float = 0.01

    def __post_init__(self) -> None:
        lo, hi = self.wavelength_band
        if not (0.0 < lo < hi and math.isfinite(hi)):
            raise IrregularityError(
                f"wavelength_band must satisfy 0 < shortest < longest, got {self.wavelength_band!r}"
            )
        if int(self.n_frequencies) != self.n_frequencies or self.n_frequencies < 1:
            raise IrregularityError(
                f"n_frequencies must be a positive integer, got {self.n_frequencies!r}"
            )
        if not (math.isfinite(self.length) and self.length > 0.0):
            raise IrregularityError(f"length must be finite and > 0 m, got {self.length!r}")
        if not (math.isfinite(self.dx) and 0.0 < self.dx <= lo / 10.0):
            raise IrregularityError(
                f"dx must be in (0, shortest wavelength / 10] = (0, {lo / 10.0}] m, got {self.dx!r}"
            )


def band_frequencies(spec: IrregularitySpec) -> tuple[NDArray[np.float64], float]:
    """Midpoint frequencies of the band.

    Returns
    -------
    Omega : ndarray, shape (N,)
        ``Omega_k = Omega_min + (k - 1/2) dOmega`` (rad/m), ``Omega_min = 2 pi / lambda_max``.
    dOmega : float
        Frequency step (rad/m).
    """
    lo, hi = spec.wavelength_band
    w_min, w_max = 2.0 * np.pi / hi, 2.0 * np.pi / lo
    n = int(spec.n_frequencies)
    d_omega = (w_max - w_min) / n
    return w_min + (np.arange(n) + 0.5) * d_omega, d_omega


def cosine_sum(
    x: ArrayLike, omega: ArrayLike, amplitude: ArrayLike, phase: ArrayLike, chunk: int = 4096
) -> NDArray[np.float64]:
    """Exact spectral-representation sum ``sum_k a_k cos(Omega_k x + phi_k)``.

    Parameters
    ----------
    x : array_like, shape (n,)
        Positions (m).
    omega, amplitude, phase : array_like, shape (N,)
        Frequencies (rad/m), amplitudes (m), phases (rad).
    chunk : int
        Positions processed at once (bounds memory to ``chunk * N`` floats).

    Returns
    -------
    ndarray, shape (n,)
        Profile values (m), same shape as ``x``.
    """
    xa = np.asarray(x, dtype=float)
    flat = xa.ravel()
    w = np.asarray(omega, dtype=float)
    a = np.asarray(amplitude, dtype=float)
    ph = np.asarray(phase, dtype=float)
    out = np.empty_like(flat)
    for start in range(0, flat.size, chunk):
        xs = flat[start : start + chunk]
        out[start : start + chunk] = np.cos(np.outer(xs, w) + ph) @ a
    return out.reshape(xa.shape)


@dataclass(frozen=True, eq=False)
class Profile:
    """A generated irregularity profile on ``0 <= x <= length``.

    Sampled on a uniform grid and evaluated by linear interpolation; all
    evaluation methods take positions ``x`` (m, any shape) and return heights
    (m) of the same shape, and raise :class:`IrregularityError` for positions
    outside ``[0, length]``.

    Attributes
    ----------
    name : str
        Preset name or a free label.
    spec : IrregularitySpec or None
        Generating spec (``None`` for the smooth track).
    omega : ndarray, shape (N,)
        Frequencies Ω_k (rad/m).
    amplitude_vertical, amplitude_cross : ndarray, shape (N,)
        Cosine amplitudes a_k of the vertical profile and cross-level (m).
    phase_vertical, phase_cross : ndarray, shape (N,)
        Random phases φ_k (rad).
    x : ndarray, shape (M,)
        Sampling grid (m).
    vertical_samples, cross_level_samples : ndarray, shape (M,)
        Exact cosine sums on the grid (m).
    """

    name: str
    spec: IrregularitySpec | None
    omega: NDArray[np.float64]
    amplitude_vertical: NDArray[np.float64]
    amplitude_cross: NDArray[np.float64]
    phase_vertical: NDArray[np.float64]
    phase_cross: NDArray[np.float64]
    x: NDArray[np.float64]
    vertical_samples: NDArray[np.float64] = field(repr=False)
    cross_level_samples: NDArray[np.float64] = field(repr=False)

    @property
    def length(self) -> float:
        """Covered track length (m)."""
        return float(self.x[-1])

    @property
    def dx(self) -> float:
        """Grid step (m)."""
        return float(self.x[1] - self.x[0])

    def _interp(self, x: ArrayLike, samples: NDArray[np.float64]) -> NDArray[np.float64]:
        xa = np.asarray(x, dtype=float)
        if xa.size:
            tol = 1e-9 * max(1.0, self.length)
            lo, hi = float(xa.min()), float(xa.max())
            if not (lo >= -tol and hi <= self.length + tol):  # also catches NaN
                raise IrregularityError(
                    f"irregularity profile {self.name!r} covers 0 <= x <= {self.length:g} m; "
                    f"queried x in [{lo:g}, {hi:g}] m (generate a longer profile)"
                )
        return np.interp(xa, self.x, samples)

    def shifted(self, offset: float, length: float) -> Profile:
        """The same running surface moved along the track, e.g. the rail of a track
        lengthened at both ends.

        Parameters
        ----------
        offset : float
            Shift (m): ``z'(x) = z(x - offset)``.
        length : float
            Length (m) of the new profile, defined on ``0 <= x <= length``.

        Returns
        -------
        Profile
            The same cosine components with shifted phases, evaluated anew on a grid
            of the same step.
        """
        ph_v = self.phase_vertical - self.omega * offset
        ph_c = self.phase_cross - self.omega * offset
        x = _grid(length, self.dx)
        spec = None if self.spec is None else dataclasses.replace(self.spec, length=length)
        return Profile(
            name=self.name,
            spec=spec,
            omega=self.omega,
            amplitude_vertical=self.amplitude_vertical,
            amplitude_cross=self.amplitude_cross,
            phase_vertical=ph_v,
            phase_cross=ph_c,
            x=x,
            vertical_samples=cosine_sum(x, self.omega, self.amplitude_vertical, ph_v),
            cross_level_samples=cosine_sum(x, self.omega, self.amplitude_cross, ph_c),
        )

    def vertical(self, x: ArrayLike) -> NDArray[np.float64]:
        """Vertical profile ``z_V(x)`` (m), the input of the 2D model."""
        return self._interp(x, self.vertical_samples)

    def cross_level(self, x: ArrayLike) -> NDArray[np.float64]:
        """Cross-level ``c(x) = z_left - z_right`` (m)."""
        return self._interp(x, self.cross_level_samples)

    def left(self, x: ArrayLike) -> NDArray[np.float64]:
        """Left rail profile ``z_V + c/2`` (m)."""
        return self.vertical(x) + 0.5 * self.cross_level(x)

    def right(self, x: ArrayLike) -> NDArray[np.float64]:
        """Right rail profile ``z_V - c/2`` (m)."""
        return self.vertical(x) - 0.5 * self.cross_level(x)


def _grid(length: float, dx: float) -> NDArray[np.float64]:
    n = max(int(math.ceil(length / dx - 1e-9)), 1)
    return np.linspace(0.0, length, n + 1)


def generate(spec: IrregularitySpec, name: str = "") -> Profile:
    """Generate a profile from ``spec`` by the spectral-representation method.

    Vertical profile and cross-level get independent phases drawn, in that
    order, from ``numpy.random.default_rng(spec.seed)``.

    Parameters
    ----------
    spec : IrregularitySpec
    name : str
        Label stored on the profile.

    Returns
    -------
    Profile
    """
    omega, d_omega = band_frequencies(spec)
    a_v = np.sqrt(2.0 * vertical_psd(omega, spec.psd) * d_omega)
    a_c = np.sqrt(2.0 * cross_level_psd(omega, spec.psd) * d_omega)
    rng = np.random.default_rng(spec.seed)
    ph_v = rng.uniform(0.0, 2.0 * np.pi, omega.size)
    ph_c = rng.uniform(0.0, 2.0 * np.pi, omega.size)
    x = _grid(spec.length, spec.dx)
    return Profile(
        name=name,
        spec=spec,
        omega=omega,
        amplitude_vertical=a_v,
        amplitude_cross=a_c,
        phase_vertical=ph_v,
        phase_cross=ph_c,
        x=x,
        vertical_samples=cosine_sum(x, omega, a_v, ph_v),
        cross_level_samples=cosine_sum(x, omega, a_c, ph_c),
    )


def smooth(length: float = 120.0) -> Profile:
    """Perfectly smooth track (all heights zero) on ``0 <= x <= length`` (m)."""
    if not (math.isfinite(length) and length > 0.0):
        raise IrregularityError(f"length must be finite and > 0 m, got {length!r}")
    empty = np.zeros(0)
    x = np.array([0.0, float(length)])
    return Profile(
        name="smooth",
        spec=None,
        omega=empty,
        amplitude_vertical=empty,
        amplitude_cross=empty,
        phase_vertical=empty,
        phase_cross=empty,
        x=x,
        vertical_samples=np.zeros(2),
        cross_level_samples=np.zeros(2),
    )


# ---------------------------------------------------------------------------
# Presets
# ---------------------------------------------------------------------------


class Preset(enum.StrEnum):
    """Named irregularity presets (value = the name used on the CLI)."""

    D11 = "D11"
    D12 = "D12"
    D13 = "D13"
    GERMAN_LOW = "german-low"
    GERMAN_HIGH = "german-high"
    FRA_1 = "fra-1"
    FRA_2 = "fra-2"
    FRA_3 = "fra-3"
    FRA_4 = "fra-4"
    FRA_5 = "fra-5"
    FRA_6 = "fra-6"


def _preset_specs() -> dict[Preset, IrregularitySpec]:
    specs = {
        # the paper's three profiles: paper PSD, fixed seeds 11, 12, 13
        Preset.D11: IrregularitySpec(PAPER_PSD, seed=11),
        Preset.D12: IrregularitySpec(PAPER_PSD, seed=12),
        Preset.D13: IrregularitySpec(PAPER_PSD, seed=13),
        Preset.GERMAN_LOW: IrregularitySpec(GERMAN_LOW_PSD, seed=0),
        Preset.GERMAN_HIGH: IrregularitySpec(GERMAN_HIGH_PSD, seed=0),
    }
    for cls, psd in FRA_PSD.items():
        specs[Preset(f"fra-{cls}")] = IrregularitySpec(psd, seed=0)
    return specs


#: preset → spec (default length 120 m, 3-25 m, N = 901)
PRESETS: Mapping[Preset, IrregularitySpec] = MappingProxyType(_preset_specs())


def preset_names() -> tuple[str, ...]:
    """Valid preset names, in :class:`Preset` order."""
    return tuple(p.value for p in Preset)


def _lookup(name: str | Preset) -> Preset:
    if isinstance(name, Preset):
        return name
    key = str(name).strip().lower()
    for p in Preset:
        if p.value.lower() == key:
            return p
    raise IrregularityError(
        f"unknown irregularity profile {name!r}; valid names: {', '.join(preset_names())}, smooth"
    )


def profile_from_name(
    name: str | Preset,
    length: float = 120.0,
    seed: int | None = None,
    dx: float | None = None,
) -> Profile:
    """Generate the preset profile ``name`` (case-insensitive) over ``0..length`` m.

    Parameters
    ----------
    name : str or Preset
        One of :func:`preset_names`, or ``"smooth"`` for the zero profile.
    length : float
        Covered length (m).
    seed : int, optional
        Override of the preset's fixed seed.
    dx : float, optional
        Override of the sampling step (m).

    Raises
    ------
    IrregularityError
        Unknown name (the message lists the valid names) or invalid values.
    """
    if isinstance(name, str) and name.strip().lower() == "smooth":
        return smooth(length)
    preset = _lookup(name)
    changes: dict[str, Any] = {"length": float(length)}
    if seed is not None:
        changes["seed"] = int(seed)
    if dx is not None:
        changes["dx"] = float(dx)
    spec = dataclasses.replace(PRESETS[preset], **changes)
    return generate(spec, name=preset.value)


# ---------------------------------------------------------------------------
# Verification helper
# ---------------------------------------------------------------------------


def estimate_psd(
    z: ArrayLike, dx: float, segment_length: float | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """One-sided PSD of a uniformly sampled profile by Welch's method.

    Parameters
    ----------
    z : array_like, shape (M,)
        Profile samples (m) at spacing ``dx``.
    dx : float
        Sampling step (m).
    segment_length : float, optional
        Welch segment length (m); default half the record (≥ 2 averages).

    Returns
    -------
    Omega : ndarray, shape (K,)
        Spatial angular frequencies (rad/m), the zero bin excluded.
    Phi : ndarray, shape (K,)
        PSD in m²/(rad/m): scipy's one-sided density per cycle/m divided by 2 pi.
    """
    from scipy.signal import welch

    za = np.asarray(z, dtype=float)
    if za.ndim != 1 or za.size < 8:
        raise IrregularityError("estimate_psd needs a 1-D record of at least 8 samples")
    if segment_length is None:
        nperseg = za.size // 2
    else:
        nperseg = int(round(segment_length / dx))
    nperseg = min(max(nperseg, 8), za.size)
    f, g = welch(za, fs=1.0 / dx, window="hann", nperseg=nperseg, detrend="constant")
    return 2.0 * np.pi * f[1:], g[1:] / (2.0 * np.pi)
