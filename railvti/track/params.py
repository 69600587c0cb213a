"""Track parameter sets (Table 3, UIC60) and Zhai's derived track quantities (Eq. 3-6).

Values of :data:`UIC60` are the nominal section properties of the UIC60
(60E1-family) rail as tabulated in EN 13674-1 and used by Knothe & Grassie
(1993) and Zhai et al. (2004): A = 76.70 cm^2, I (vertical bending) =
3055 cm^4, I (lateral bending) = 513 cm^4, 60.21 kg/m. The Saint-Venant
torsion constant J = 2.13e-6 m^4 and the vertical shear coefficient
kappa = 0.4 are typical literature values (Grassie et al. 1982).

The derived formulae follow Zhai, Wang & Lin (2004), "Modelling and experiment
of railway ballast vibrations", J Sound Vib 270, as quoted in the paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = [
    "RailSection",
    "UIC60",
    "TrackParams",
    "NGUYEN2014_TRACK",
    "ballast_vibrating_mass",
    "subgrade_stiffness",
    "critical_damping_fraction",
    "ballast_modulus",
]

#: bounds of the fields (``metadata``: railvti.configio.BOUNDS, checked by check_fields)
_POSITIVE = {"gt": 0.0}
_NON_NEGATIVE = {"ge": 0.0}


@dataclass(frozen=True)
class RailSection:
    """Rail cross-section and material (SI).

    Attributes
    ----------
    E, nu : float
        Young's modulus (Pa) and Poisson's ratio.
    density : float
        Mass density (kg/m^3).
    area : float
        Cross-section area A (m^2).
    I_vertical : float
        Second moment of area for vertical bending, about the horizontal
        axis (m^4).
    I_lateral : float
        Second moment of area for lateral bending (m^4).
    J : float
        Saint-Venant torsion constant (m^4).
    shear_coefficient : float
        Timoshenko shear coefficient kappa for vertical shear.
    """

    name: str = "UIC60"
    E: float = field(default=2.1e11, metadata=_POSITIVE)
    nu: float = field(default=0.3, metadata={"gt": -1.0, "lt": 0.5})
    density: float = field(default=7850.0, metadata=_POSITIVE)
    area: float = field(default=76.70e-4, metadata=_POSITIVE)
    I_vertical: float = field(default=3055e-8, metadata=_POSITIVE)
    I_lateral: float = field(default=513e-8, metadata=_POSITIVE)
    J: float = field(default=2.13e-6, metadata=_POSITIVE)
    shear_coefficient: float = field(default=0.4, metadata={"gt": 0.0, "le": 1.0})

    @property
    def G(self) -> float:
        """Shear modulus E / (2 (1 + nu)) (Pa)."""
        return self.E / (2 * (1 + self.nu))


UIC60 = RailSection()


@dataclass(frozen=True)
class TrackParams:
    """Ballasted track data of Table 3 (per rail and half sleeper), for the 2D and 3D models.

    Attributes
    ----------
    length : float or None
        Track length (m), a whole number of sleeper spacings, in both models;
        ``None``: the model's own, 90 m on the 2D track (the paper's,
        :data:`railvti.track.track2d.DEFAULT_LENGTH`) and the mesh preset's on the 3D
        track (``coarse`` 12 m, ``default`` and ``fine`` 90 m, as in the paper).
    sleeper_spacing : float
        l_s (m).
    pad_stiffness, pad_damping : float
        k_p (N/m), c_p (N s/m).
    ballast_stiffness, ballast_damping : float
        k_b (N/m), c_b (N s/m).
    subgrade_stiffness, subgrade_damping : float
        k_c (N/m), c_c (N s/m).
    half_sleeper_mass : float
        m_t (kg).
    ballast_mass : float
        m_ba, ballast vibrating mass per half sleeper (kg).
    ballast_depth : float
        h_b (m).
    sleeper_width : float
        l_b, sleeper width underside (m).
    effective_half_sleeper_length : float
        l_e (m).
    stress_angle_deg : float
        phi_b, ballast stress distribution angle (degrees).
    ballast_density, subgrade_density, sleeper_density : float
        rho_b, rho_f, rho_s (kg/m^3).
    ballast_modulus, subgrade_modulus, sleeper_modulus : float
        E_b, E_f, E_s (Pa).
    rayleigh_alpha, rayleigh_beta : float
        Rayleigh damping of ballast and subgrade in the 3D model (1/s, s): the
        paper's published, rounded values of Eq. 7 (xi = 0.1 on [125, 1885] rad/s).
    """

    length: float | None = field(default=None, metadata=_POSITIVE)
    sleeper_spacing: float = field(default=0.6, metadata=_POSITIVE)
    pad_stiffness: float = field(default=100e6, metadata=_POSITIVE)
    pad_damping: float = field(default=0.015e6, metadata=_NON_NEGATIVE)
    ballast_stiffness: float = field(default=100e6, metadata=_POSITIVE)
    ballast_damping: float = field(default=0.0253e6, metadata=_NON_NEGATIVE)
    subgrade_stiffness: float = field(default=80e6, metadata=_POSITIVE)
    subgrade_damping: float = field(default=0.0455e6, metadata=_NON_NEGATIVE)
    half_sleeper_mass: float = field(default=160.0, metadata=_NON_NEGATIVE)
    ballast_mass: float = field(default=646.0, metadata=_NON_NEGATIVE)
    ballast_depth: float = field(default=0.40, metadata=_POSITIVE)
    sleeper_width: float = field(default=0.3, metadata=_POSITIVE)
    effective_half_sleeper_length: float = field(default=0.95, metadata=_POSITIVE)
    stress_angle_deg: float = field(default=35.0, metadata={"gt": 0.0, "lt": 90.0})
    ballast_density: float = field(default=1800.0, metadata=_POSITIVE)
    subgrade_density: float = field(default=1800.0, metadata=_POSITIVE)
    sleeper_density: float = field(default=2400.0, metadata=_POSITIVE)
    ballast_modulus: float = field(default=68.44e6, metadata=_POSITIVE)
    subgrade_modulus: float = field(default=90e6, metadata=_POSITIVE)
    sleeper_modulus: float = field(default=38.45e9, metadata=_POSITIVE)
    rayleigh_alpha: float = field(default=23.445, metadata=_NON_NEGATIVE)
    rayleigh_beta: float = field(default=9.9502e-5, metadata=_NON_NEGATIVE)


NGUYEN2014_TRACK = TrackParams()


def _tan(p: TrackParams) -> float:
    return math.tan(math.radians(p.stress_angle_deg))


def ballast_vibrating_mass(p: TrackParams) -> float:
    """Eq. 3: ballast vibrating mass under one half sleeper (kg).

    m_ba = rho_b [l_b h_b (l_e + h_b t) + l_e (h_b^2 - h_0^2) t + 4/3 (h_b^3 - h_0^3) t^2]
    with t = tan(phi_b) and h_0 = h_b - (l_s - l_b) / (2 t).
    """
    t = _tan(p)
    hb, lb, le, ls = (
        p.ballast_depth,
        p.sleeper_width,
        p.effective_half_sleeper_length,
        (p.sleeper_spacing),
    )
    h0 = hb - (ls - lb) / (2 * t)
    return p.ballast_density * (
        lb * hb * (le + hb * t) + le * (hb**2 - h0**2) * t + 4.0 / 3.0 * (hb**3 - h0**3) * t**2
    )


def subgrade_stiffness(p: TrackParams) -> float:
    """Eq. 4: k_c = l_s (l_e + 2 h_b tan phi_b) E_f (N/m)."""
    return (
        p.sleeper_spacing
        * (p.effective_half_sleeper_length + 2 * p.ballast_depth * _tan(p))
        * p.subgrade_modulus
    )


def critical_damping_fraction(k: float, m: float, ratio: float = 0.1) -> float:
    """Eq. 5: c = ratio * 2 sqrt(k m) (N s/m); the paper uses ratio = 0.1."""
    return ratio * 2.0 * math.sqrt(k * m)


def ballast_modulus(p: TrackParams) -> float:
    """Eq. 6: E_b = (a1 + a2) / (a1 a2) k_b (Pa), Zhai's pyramid model.

    a1 = 2 (l_e - l_b) t / ln[l_e l_s / (l_b (l_e + l_s - l_b))]
    a2 = l_s (l_s - l_b + 2 l_e + 2 h_b t) t / (l_b - l_s + 2 h_b t)
    """
    t = _tan(p)
    hb, lb, le, ls = (
        p.ballast_depth,
        p.sleeper_width,
        p.effective_half_sleeper_length,
        (p.sleeper_spacing),
    )
    a1 = 2 * (le - lb) * t / math.log(le * ls / (lb * (le + ls - lb)))
    a2 = ls * (ls - lb + 2 * le + 2 * hb * t) * t / (lb - ls + 2 * hb * t)
    return (a1 + a2) / (a1 * a2) * p.ballast_stiffness
