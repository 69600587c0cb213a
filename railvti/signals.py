"""Signal processing of run and sweep outputs: spectra, filters, statistics and peaks.

Everything here acts on plain arrays (SI units) and knows nothing of the
models that produced them.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

import numpy as np

__all__ = [
    "amplitude_spectrum",
    "low_pass",
    "signal_stats",
    "detect_peaks",
    "band_peaks",
    "RESONANCE_BANDS",
    "dominant_frequency",
]


def amplitude_spectrum(signal: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum of the signal's dynamic part.

    The mean is removed and ``|X_k| * 2 / N`` returned, so a sinusoid of
    amplitude ``a`` at a bin frequency shows as ``a``.

    Parameters
    ----------
    signal : ndarray, shape (N,) or (N, m)
    dt : float
        Sampling interval (s).

    Returns
    -------
    f : ndarray, shape (N//2 + 1,)
        Frequencies (Hz).
    amp : ndarray, shape (N//2 + 1,) or (N//2 + 1, m)
        Amplitudes, in the signal's unit.
    """
    x = np.asarray(signal, dtype=float)
    n = x.shape[0]
    X = np.fft.rfft(x - x.mean(axis=0), axis=0)
    amp = np.abs(X) * 2.0 / n
    amp[0] /= 2.0
    return np.fft.rfftfreq(n, dt), amp


def dominant_frequency(
    signal: np.ndarray, dt: float, band: tuple[float, float] = (2.0, 15.0)
) -> tuple[float, float]:
    """Frequency of the largest amplitude of a record's spectrum in ``band``.

    The estimator the paper reads from its figures ("absolute value of the
    Fourier transform", Figs. 9-10): the largest local maximum of
    :func:`amplitude_spectrum` in ``band``, located between bins by a parabola
    through the three bins around it. Two components closer than the resolution ``1 / T`` (the
    record's length ``T``) are not told apart, whatever the interpolation.

    Parameters
    ----------
    signal : ndarray, shape (N,)
    dt : float
        Sampling interval (s).
    band : (f_low, f_high)
        Frequencies searched (Hz), ``f_low <= f <= f_high``. The default holds the
        bogie modes (5-8 Hz, Table 2) above the car body's (below 1.4 Hz).

    Returns
    -------
    f : float
        Dominant frequency (Hz); NaN if the band holds fewer than three bins or no
        local maximum.
    resolution : float
        ``1 / T`` (Hz), the spacing of the spectrum's bins.
    """
    x = np.asarray(signal, dtype=float)
    f, amp = amplitude_spectrum(x, dt)
    res = 1.0 / (x.shape[0] * dt)
    inside = np.flatnonzero((f >= band[0]) & (f <= band[1]))
    if inside.size < 3:
        return float("nan"), res
    # the largest local maximum inside the band (a maximum at the band's edge that keeps
    # rising outside it is not a peak of the band); NaN if the band has none
    inner = inside[(inside > 0) & (inside < f.size - 1)]
    peaks = inner[(amp[inner] >= amp[inner - 1]) & (amp[inner] >= amp[inner + 1])]
    if peaks.size == 0:
        return float("nan"), res
    i = int(peaks[np.argmax(amp[peaks])])
    return float(_parabolic_peak(f[i - 1 : i + 2], amp[i - 1 : i + 2])), res


def low_pass(signal: np.ndarray, dt: float, cutoff_hz: float) -> np.ndarray:
    """Zero-phase 4th-order Butterworth low-pass along axis 0.

    A cutoff at or above the Nyquist frequency returns the signal unchanged.
    """
    from scipy.signal import butter, sosfiltfilt

    x = np.asarray(signal, dtype=float)
    if cutoff_hz >= 0.5 / dt or x.shape[0] < 30:
        return x.copy()
    sos = butter(4, cutoff_hz, fs=1.0 / dt, output="sos")
    return sosfiltfilt(sos, x, axis=0)


def signal_stats(x: np.ndarray, static: float | None = None) -> dict:
    """max, min, mean (and DAF = max / static, Eq. 16, when ``static`` is given)."""
    out = {"max": float(np.max(x)), "min": float(np.min(x)), "mean": float(np.mean(x))}
    if static is not None:
        out["static"] = float(static)
        out["daf"] = float(np.max(x) / static)
    return out


def detect_peaks(
    frequencies: np.ndarray, amplitude: np.ndarray, prominence: float = 0.1
) -> np.ndarray:
    """Resonance peaks of a receptance curve (Hz).

    A peak is a local maximum of ``log |H|`` with at least ``prominence``
    (natural-log units; 0.1 is a 10 % rise above the surrounding minima),
    which ignores the ripple of the discrete support.
    """
    from scipy.signal import find_peaks

    idx, _ = find_peaks(np.log(amplitude), prominence=prominence)
    return np.asarray(frequencies)[idx]


#: resonance name -> frequency band (Hz) searched for its most prominent peak: rail and
#: sleepers on the ballast (paper 74 Hz), rail on the pads over the sleepers (290/273 Hz),
#: rail bending between sleepers (pinned-pinned, 1065/1050 Hz)
RESONANCE_BANDS: Mapping[str, tuple[float, float]] = MappingProxyType(
    {"first": (40.0, 150.0), "second": (150.0, 600.0), "pinned_pinned": (800.0, 1400.0)}
)


def band_peaks(
    frequencies, amplitude, bands: Mapping[str, tuple[float, float]] = RESONANCE_BANDS
) -> dict[str, float]:
    """Most prominent local maximum of ``log |H|`` in each band.

    Parameters
    ----------
    frequencies : array_like, shape (nf,)
        Increasing frequencies (Hz).
    amplitude : array_like, shape (nf,)
        ``|H|`` (m/N), positive.
    bands : mapping name -> (f_low, f_high)
        Bands (Hz); a peak at ``f_low <= f < f_high`` belongs to the band.

    Returns
    -------
    dict name -> float
        Peak frequency (Hz), refined by a parabola through the three samples
        around the maximum of ``log |H|``; ``nan`` if the band has no local maximum.
    """
    f = np.asarray(frequencies, dtype=float)
    y = np.log(np.asarray(amplitude, dtype=float))
    from scipy.signal import find_peaks

    idx, props = find_peaks(y, prominence=0.0)
    out = {}
    for name, (lo, hi) in bands.items():
        sel = (f[idx] >= lo) & (f[idx] < hi)
        if not np.any(sel):
            out[name] = float("nan")
            continue
        i = int(idx[sel][np.argmax(props["prominences"][sel])])
        out[name] = float(_parabolic_peak(f[i - 1 : i + 2], y[i - 1 : i + 2]))
    return out


def _parabolic_peak(f3: np.ndarray, y3: np.ndarray) -> float:
    """Vertex of the parabola through three points (the middle one a maximum)."""
    (f0, f1, f2), (y0, y1, y2) = f3, y3
    den = (f0 - f1) * (f0 - f2) * (f1 - f2)
    a = (f2 * (y1 - y0) + f1 * (y0 - y2) + f0 * (y2 - y1)) / den
    b = (f2**2 * (y0 - y1) + f1**2 * (y2 - y0) + f0**2 * (y1 - y2)) / den
    return f1 if a >= 0 else -b / (2 * a)
