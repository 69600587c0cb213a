"""Critical speeds of the tracks: where a moving load's response grows without bound.

A load moving near the speed of the waves the track carries excites them
resonantly; the models stay linear but the answer means little there.

- 2D (a beam on discrete supports): the critical speed of an Euler beam on a
  Winkler foundation, ``v_cr = (4 k EI / m^2)^(1/4)`` (Fryba, *Vibration of solids
  and structures under moving loads*, 1972, ch. 5), with ``k`` the pad, ballast
  and subgrade springs in series per sleeper spacing and ``m`` the rail, sleeper
  and ballast masses per length (all move with the rail at the frequencies of the
  critical wave): a lower bound of the 2D track's critical speed.
- 3D (a continuum): the Rayleigh wave speed of the subgrade, the slowest wave a
  layered ground carries at the wavelengths of a train (Viktorov's
  approximation ``c_R = c_s (0.862 + 1.14 nu) / (1 + nu)``; Kausel, *Fundamental
  solutions in elastodynamics*, 2006); trains approaching it excite the ground's
  critical response (e.g. Ledsgard, 1998).
"""

from __future__ import annotations

import math

from railvti.fem.materials import ElasticMaterial

from .params import RailSection, TrackParams

__all__ = ["winkler_critical_speed", "rayleigh_wave_speed"]


def winkler_critical_speed(track: TrackParams, rail: RailSection) -> float:
    """Critical speed (m/s) of the 2D track as a beam on a Winkler foundation.

    Parameters
    ----------
    track : TrackParams
        Pad, ballast and subgrade stiffnesses (N/m per rail seat), sleeper
        spacing (m), half-sleeper and ballast masses per rail seat (kg).
    rail : RailSection
        The rail's E (Pa), vertical second moment (m^4), density and area.

    Returns
    -------
    float
        ``(4 k EI / m^2)^(1/4)``, m/s.
    """
    seat = 1.0 / (
        1.0 / track.pad_stiffness + 1.0 / track.ballast_stiffness + 1.0 / track.subgrade_stiffness
    )
    k = seat / track.sleeper_spacing
    m = (
        rail.density * rail.area
        + (track.half_sleeper_mass + track.ballast_mass) / track.sleeper_spacing
    )
    return (4.0 * k * rail.E * rail.I_vertical / (m * m)) ** 0.25


def rayleigh_wave_speed(material: ElasticMaterial) -> float:
    """Rayleigh wave speed (m/s) of an elastic half-space of ``material`` (Viktorov)."""
    nu = material.nu
    shear = math.sqrt(material.E / (2.0 * (1.0 + nu)) / material.density)
    return shear * (0.862 + 1.14 * nu) / (1.0 + nu)
