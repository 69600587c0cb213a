"""Named parameter presets and the quantities derived from them.

The ``nguyen2014`` preset reproduces the set-up of Nguyen, Goicolea and
Galbadon (2014), Proc IMechE Part F: vehicle and track of Table 3, UIC60
rail, Hertz contact (Eq. 15), HHT integration with dt = 0.2 ms, Rayleigh
damping of ballast and subgrade (Eq. 7) and the speed sweep 200-360 km/h.

:func:`derived_quantities` recomputes the quantities the paper derives by
formula (Eq. 3-7, 15, the static wheel load and the Table 1 frequencies of
the 1/8 car) and sets each next to the paper's published value, with a note
on every difference.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from railvti.contact.hertz import HertzParams, hertz_coefficient
from railvti.fem.damping import rayleigh_coefficients
from railvti.fem.errors import FemError
from railvti.fem.hht import HHTParameters, validate_dt
from railvti.track.params import (
    UIC60,
    RailSection,
    TrackParams,
    ballast_modulus,
    ballast_vibrating_mass,
    critical_damping_fraction,
    subgrade_stiffness,
)
from railvti.track.track2d import BallastMass
from railvti.vehicle.eighth_car import EighthCar
from railvti.vehicle.params import VehicleParams

from .errors import ConfigError
from .units import KMH

__all__ = [
    "BallastMass",
    "Preset",
    "PRESETS",
    "DEFAULT_PRESET",
    "get_preset",
    "DerivedParameter",
    "derived_quantities",
    "NGUYEN2014",
    "ABAQUS_DEFAULT_HHT_ALPHA",
    "check_integration",
    "TABLE2_MODES",
    "table2_counterparts",
]

#: ABAQUS/Standard *DYNAMIC default HHT parameter (the paper does not state its value)
ABAQUS_DEFAULT_HHT_ALPHA = -0.05


def check_integration(dt: float, hht_alpha: float, dt_key: str, alpha_key: str) -> None:
    """The integrator's checks of ``dt`` and ``hht_alpha`` (:func:`railvti.fem.hht.validate_dt`,
    :class:`railvti.fem.hht.HHTParameters`) as :class:`ConfigError` naming the key."""
    try:
        validate_dt(dt)
    except FemError as exc:
        raise ConfigError(f"{dt_key}: expected a positive time step, got {dt}") from exc
    try:
        HHTParameters(hht_alpha)
    except FemError as exc:
        raise ConfigError(f"{alpha_key}: expected a value in [-1/3, 0], got {hht_alpha}") from exc


@dataclass(frozen=True)
class Preset:
    """A complete parameter set of a published study (SI units inside).

    Attributes
    ----------
    name : str
        Preset name.
    vehicle : VehicleParams
    track : TrackParams
    rail : RailSection
    hertz : HertzParams
    dt : float
        Time step (s).
    hht_alpha : float
        HHT numerical damping parameter, in [-1/3, 0].
    damping_ratio : float
        xi of Eq. 7; :func:`derived_quantities` recomputes ``track.rayleigh_alpha`` and
        ``track.rayleigh_beta`` (the paper's published, rounded values) from it.
    rayleigh_band : tuple of 2 floats
        [omega1, omega2] (rad/s) of Eq. 7.
    speeds_kmh : tuple of floats
        Speed sweep (km/h, the edge unit); see :attr:`speeds` for m/s.
    ballast_mass : BallastMass
        Ballast mass model of the 2D track.
    """

    name: str
    vehicle: VehicleParams = field(default_factory=VehicleParams)
    track: TrackParams = field(default_factory=TrackParams)
    rail: RailSection = UIC60
    hertz: HertzParams = field(default_factory=HertzParams)
    dt: float = 0.2e-3
    hht_alpha: float = ABAQUS_DEFAULT_HHT_ALPHA
    damping_ratio: float = 0.1
    rayleigh_band: tuple[float, float] = (125.0, 1885.0)
    speeds_kmh: tuple[float, ...] = ()
    ballast_mass: BallastMass = BallastMass.NONE

    def __post_init__(self):
        # the checks are those of the integrator (railvti.fem.hht), re-worded with the key
        check_integration(
            self.dt,
            self.hht_alpha,
            f"preset {self.name!r}: key 'dt'",
            f"preset {self.name!r}: key 'hht_alpha'",
        )
        if any(not v > 0 for v in self.speeds_kmh):
            raise ConfigError(f"preset {self.name!r}: speeds must be > 0 km/h")

    @property
    def speeds(self) -> tuple[float, ...]:
        """Speed sweep in m/s."""
        return tuple(v * KMH for v in self.speeds_kmh)


NGUYEN2014 = Preset(
    name="nguyen2014",
    vehicle=VehicleParams(),
    track=TrackParams(),
    rail=UIC60,
    hertz=HertzParams(E=2.1e11, nu=0.3, rail_radius=0.3, wheel_radius=0.455),
    # "A constant time step ... dt = 0.2e-3 s"
    dt=0.2e-3,
    # The paper uses ABAQUS's HHT without stating alpha; ABAQUS/Standard's
    # *DYNAMIC default is alpha = -0.05 (ABAQUS 6.6 Analysis User's Manual,
    # 6.3.2 "Implicit dynamic analysis using direct integration"; in later
    # releases this is the TRANSIENT FIDELITY application setting).
    hht_alpha=ABAQUS_DEFAULT_HHT_ALPHA,
    damping_ratio=0.1,
    rayleigh_band=(125.0, 1885.0),
    # "different speeds (from 200 km/h to 360 km/h)"; figures show 200, 300,
    # 340 and 360 km/h, consistent with a 20 km/h step
    speeds_kmh=tuple(float(v) for v in range(200, 361, 20)),
    ballast_mass=BallastMass.NONE,
)

#: presets by name
PRESETS: dict[str, Preset] = {NGUYEN2014.name: NGUYEN2014}

#: the preset of :class:`railvti.config.RunConfig`'s defaults
DEFAULT_PRESET = NGUYEN2014.name


def get_preset(name: str) -> Preset:
    """The preset called ``name``.

    Raises
    ------
    ConfigError
        If no such preset exists; the message lists the valid names.
    """
    try:
        return PRESETS[name]
    except KeyError:
        valid = ", ".join(repr(n) for n in sorted(PRESETS))
        raise ConfigError(f"unknown preset {name!r}; valid presets: {valid}") from None


@dataclass(frozen=True)
class DerivedParameter:
    """A quantity given by the paper and recomputed from its formula.

    Attributes
    ----------
    name : str
        Identifier (JSON key).
    symbol : str
        Symbol in the paper.
    table : float or None
        Value published by the paper (Table 1/3 or text), SI; None if none.
    derived : float
        Value of the formula from the preset's inputs, SI.
    unit : str
        SI unit of ``table`` and ``derived``.
    equation : str
        Source of the formula (e.g. "Eq. 3").
    note : str
        Explanation of differences and of the preset's choice.
    """

    name: str
    symbol: str
    table: float | None
    derived: float
    unit: str
    equation: str
    note: str = ""

    @property
    def relative_difference(self) -> float | None:
        """(derived - table) / table, or None without a table value."""
        if self.table is None or self.table == 0:
            return None
        return (self.derived - self.table) / self.table


def _pct(q_derived: float, q_table: float) -> str:
    return f"{100.0 * (q_derived - q_table) / q_table:+.1f} %"


def derived_quantities(preset: Preset) -> list[DerivedParameter]:
    """Formula values of the paper's derived quantities next to its published ones.

    Table values are those of the nguyen2014 paper (Table 1, Table 3, text);
    derived values are computed from the inputs stored in ``preset``.
    """
    v, t = preset.vehicle, preset.track
    m_ba = ballast_vibrating_mass(t)
    k_c = subgrade_stiffness(t)
    c_b = critical_damping_fraction(t.ballast_stiffness, t.half_sleeper_mass, 0.1)
    c_c = critical_damping_fraction(t.subgrade_stiffness, t.ballast_mass, 0.1)
    c_c_formula = critical_damping_fraction(k_c, m_ba, 0.1)
    E_b = ballast_modulus(t)
    w1, w2 = preset.rayleigh_band
    alpha, beta = rayleigh_coefficients(preset.damping_ratio, w1, w2)
    C_H = hertz_coefficient(preset.hertz)
    P = v.static_wheel_load
    # Table 1: car body and bogie bounce (ascending) of the 1/8 car on a fixed wheelset
    f_car, f_bogie = (float(f) for f in EighthCar(v).fixed_wheel_frequencies())
    is_paper = preset.name == "nguyen2014"

    def paper(value: float) -> float | None:
        return value if is_paper else None

    massless = preset.ballast_mass is BallastMass.NONE
    q = [
        DerivedParameter(
            "ballast_mass",
            "m_ba",
            paper(646.0),
            m_ba,
            "kg",
            "Eq. 3",
            f"Eq. 3 with Table 3 inputs gives {m_ba:.1f} kg; Table 3 lists 646 kg "
            f"({_pct(m_ba, 646.0)}). The preset keeps 646 kg in track.ballast_mass (it "
            "enters c_c, Eq. 5) but the 2D track uses "
            f"ballast_mass={preset.ballast_mass.value!r}"
            + (
                ": the paper's receptance peaks (74/290/1065 Hz) are reproduced only with "
                "massless ballast (railvti receptance, mid-span: massless 74/289/1079 Hz; "
                "a 646 kg discrete mass 47/127/293 Hz; `railvti receptance` with "
                '[track2d] ballast_mass = "discrete" shows it).'
                if massless
                else "."
            ),
        ),
        DerivedParameter(
            "subgrade_stiffness",
            "k_c",
            paper(80e6),
            k_c,
            "N/m",
            "Eq. 4",
            f"Eq. 4 gives {k_c / 1e6:.1f} MN/m; Table 3 lists 80 MN/m "
            f"({_pct(k_c, 80e6)}); the preset keeps the table value.",
        ),
        DerivedParameter(
            "ballast_damping",
            "c_b",
            paper(0.0253e6),
            c_b,
            "N s/m",
            "Eq. 5",
            "0.1 x 2 sqrt(k_b m_t) with the half-sleeper mass m_t (the paper prints m_l); "
            "agrees with Table 3 to its 3 digits.",
        ),
        DerivedParameter(
            "subgrade_damping",
            "c_c",
            paper(0.0455e6),
            c_c,
            "N s/m",
            "Eq. 5",
            "0.1 x 2 sqrt(k_c m_ba) with Table 3's k_c = 80 MN/m and m_ba = 646 kg; "
            f"with the Eq. 3/4 values it would be {c_c_formula / 1e3:.1f} kN s/m.",
        ),
        DerivedParameter(
            "ballast_modulus",
            "E_b",
            paper(68.44e6),
            E_b,
            "N/m^2",
            "Eq. 6",
            f"Eq. 6 from k_b gives {E_b / 1e6:.2f} MN/m^2 vs 68.44 in Table 3 "
            "(last-digit rounding).",
        ),
        DerivedParameter(
            "rayleigh_alpha",
            "alpha",
            paper(23.445),
            alpha,
            "1/s",
            "Eq. 7",
            f"xi = {preset.damping_ratio:g} on [{w1:g}, {w2:g}] rad/s; the preset stores "
            f"alpha = {preset.track.rayleigh_alpha:g}.",
        ),
        DerivedParameter(
            "rayleigh_beta",
            "beta",
            paper(9.9502e-5),
            beta,
            "s",
            "Eq. 7",
            f"xi = {preset.damping_ratio:g} on [{w1:g}, {w2:g}] rad/s; the preset stores "
            f"beta = {preset.track.rayleigh_beta:g}.",
        ),
        DerivedParameter(
            "hertz_coefficient",
            "C_H",
            paper(9.351e10),
            C_H,
            "N/m^1.5",
            "Eq. 15",
            "2E/(3(1-nu^2)) (r_r r_w)^(1/4); the paper quotes 9.351e10 N/m^1.5 in the text.",
        ),
        DerivedParameter(
            "static_wheel_load",
            "P",
            None,
            P,
            "N",
            "(M_c+2M_b+4M_w) g/8",
            f"g = {v.gravity:g} m/s^2. The paper quotes 84.86 kN as the 'axle load' applied "
            "on the sleeper (and 85 kN in the static receptance test); neither equals the "
            f"Table 3 wheel load of {P / 1e3:.2f} kN.",
        ),
        DerivedParameter(
            "car_body_frequency",
            "f_c",
            paper(0.79107),
            f_car,
            "Hz",
            "Eq. 1, Table 1",
            "2-DOF eigenproblem of the 1/8 car with the wheelset fixed: m_c = M_c/8, "
            f"m_b = M_b/4, k2v/2, k1v; {f_car:.5f} Hz vs 0.79107 Hz.",
        ),
        DerivedParameter(
            "bogie_frequency",
            "f_b",
            paper(5.59980),
            f_bogie,
            "Hz",
            "Eq. 1, Table 1",
            f"same eigenproblem; {f_bogie:.5f} Hz vs 5.59980 Hz.",
        ),
    ]
    return q


#: Table 2 of the paper (3D vehicle in ABAQUS, no Hertz spring): mode number, frequency
#: (Hz), description, and the dominant DOF of the matching railvti mode (body, component)
TABLE2_MODES: tuple[tuple[int, float, str, str], ...] = (
    (1, 0.68438, "Lateral movement and rolling of car body", "car z"),
    (2, 0.79106, "Vertical movement of car body", "car y"),
    (3, 0.87215, "Rolling bottom of car body", "car rx"),
    (4, 1.22430, "Pitching of car body", "car rz"),
    (5, 1.37570, "Yawing of car body and rolling bogies", "car ry"),
    (7, 5.59900, "Vertical movement of bogies", "bogie y"),
    (9, 7.41410, "Pitching of bogies", "bogie rz"),
    (19, 23.43000, "Yawing of bogies", "bogie ry"),
)


def table2_counterparts(modes) -> dict[int, int]:
    """Index in ``modes`` (railvti's, ascending) of the counterpart of each Table 2 mode:
    the lowest mode whose dominant DOF is the table's body and component."""
    out = {}
    for number, _, _, key in TABLE2_MODES:
        body, comp = key.split()
        for i, m in enumerate(modes):
            parts = m.dominant.split()
            if parts[0] == body and parts[-1] == comp:
                out[number] = i
                break
    return out
