"""Vehicle parameter sets (SI units).

The values of :data:`NGUYEN2014_VEHICLE` are Table 3 of Nguyen, Goicolea and
Galbadon (2014), "Comparison of dynamic effects of high-speed traffic load on
ballasted track using a simplified two-dimensional and full three-dimensional
model", Proc IMechE Part F. The suspension coefficients are per bogie side and
axle box as used by the paper's 1/8-car equation (Eq. 1): the 1/8 car sees
``k2v/2`` and ``c2v/2`` above its 1/4 bogie, which sees ``k1v``, ``c1v`` above
its 1/2 wheelset.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["VehicleParams", "NGUYEN2014_VEHICLE", "G", "Vehicle3DGeometry"]

#: bounds of the fields (``metadata``: railvti.configio.BOUNDS, checked by check_fields)
_POSITIVE = {"gt": 0.0}
_NON_NEGATIVE = {"ge": 0.0}

#: standard gravity (m/s^2)
G = 9.81


@dataclass(frozen=True)
class VehicleParams:
    """Rigid multibody vehicle: car body, two bogies, four wheelsets (SI units).

    Attributes
    ----------
    bogie_distance : float
        L_b, distance between bogie centres (m).
    wheelset_distance : float
        L_a, distance between the wheelsets of a bogie (m).
    car_mass, bogie_mass, wheelset_mass : float
        M_c, M_b, M_w (kg).
    car_inertia, bogie_inertia : tuple of 3 floats
        (J_x, J_y, J_z) mass moments of inertia (kg m^2); X is the track's
        longitudinal axis, Y vertical, Z lateral (the paper's convention).
    wheelset_inertia_x : float
        J_wx (kg m^2).
    k2v, c2v, k2h, c2h, k2l, c2l : float
        Secondary suspension stiffness (N/m) and damping (N s/m) along Y
        (vertical), Z (lateral) and X (longitudinal).
    k1v, c1v, k1h, c1h, k1l, c1l : float
        Primary suspension, same convention.
    gravity : float
        Gravitational acceleration (m/s^2).
    """

    bogie_distance: float = field(default=17.375, metadata=_POSITIVE)
    wheelset_distance: float = field(default=2.5, metadata=_POSITIVE)
    car_mass: float = field(default=53_500.0, metadata=_POSITIVE)
    car_inertia: tuple[float, float, float] = field(
        default=(9.57e4, 1.69e6, 1.69e6), metadata=_POSITIVE
    )
    bogie_mass: float = field(default=3_500.0, metadata=_POSITIVE)
    bogie_inertia: tuple[float, float, float] = field(
        default=(2231.0, 4569.0, 2802.0), metadata=_POSITIVE
    )
    wheelset_mass: float = field(default=1_800.0, metadata=_POSITIVE)
    wheelset_inertia_x: float = field(default=880.0, metadata=_POSITIVE)
    k2v: float = field(default=410e3, metadata=_POSITIVE)
    c2v: float = field(default=45e3, metadata=_NON_NEGATIVE)
    k2h: float = field(default=315.6e3, metadata=_POSITIVE)
    c2h: float = field(default=50e3, metadata=_NON_NEGATIVE)
    k2l: float = field(default=500e3, metadata=_POSITIVE)
    c2l: float = field(default=65.4e3, metadata=_NON_NEGATIVE)
    k1v: float = field(default=873e3, metadata=_POSITIVE)
    c1v: float = field(default=24e3, metadata=_NON_NEGATIVE)
    k1h: float = field(default=5100e3, metadata=_POSITIVE)
    c1h: float = field(default=58.86e3, metadata=_NON_NEGATIVE)
    k1l: float = field(default=24_000e3, metadata=_POSITIVE)
    c1l: float = field(default=19.62e3, metadata=_NON_NEGATIVE)
    gravity: float = field(default=G, metadata=_POSITIVE)

    @property
    def static_wheel_load(self) -> float:
        """(M_c + 2 M_b + 4 M_w) g / 8, the static load of one wheel (N)."""
        return (self.car_mass + 2 * self.bogie_mass + 4 * self.wheelset_mass) * self.gravity / 8

    def wheel_positions(self) -> tuple[float, float, float, float]:
        """Longitudinal wheelset positions relative to the car centre (m), front first."""
        hb, ha = self.bogie_distance / 2, self.wheelset_distance / 2
        return (hb + ha, hb - ha, -hb + ha, -hb - ha)


NGUYEN2014_VEHICLE = VehicleParams()


@dataclass(frozen=True)
class Vehicle3DGeometry:
    """What the 27-DOF vehicle needs beyond Table 3 (SI; assumed values, not fitted).

    The paper gives masses, inertias, suspension coefficients and the bogie and
    wheelset spacings (Table 3) and the contact half-spacing ``l`` (Eq. 13), but
    not the lateral spacing of the springs nor any height. The defaults are
    typical of high-speed passenger cars; each only enters the lateral, roll and
    yaw modes (the vertical and pitch modes do not depend on them).

    Attributes
    ----------
    contact_half_spacing : float
        l = 0.75 m: half the distance of the wheels' contact points (the paper's
        Eq. 13, and the rail centres of the 3D track mesh).
    primary_half_spacing : float
        Lateral half-spacing of the axle boxes (primary springs): 1.0 m, the axle
        journals of standard-gauge wheelsets being about 2 m apart (assumed).
    secondary_half_spacing : float
        Lateral half-spacing of the secondary springs: 1.0 m (assumed, air springs
        of high-speed bogies are about 2 m apart).
    car_cg_height, secondary_height, bogie_cg_height : float
        Heights above the rail top of the car body's centre of gravity (1.8 m), of
        the secondary suspension (0.9 m) and of the bogie's centre of gravity
        (0.6 m) (assumed).
    axle_height : float
        Height of the wheelset axis and of the primary springs: the wheel radius,
        0.455 m (the paper's r_w).
    wheelset_lateral_stiffness : float
        Spring (N/m) from each wheelset's lateral DOF to the track. The paper's
        contact is vertical only, so nothing else holds a wheelset laterally; the
        default, 100 times the primary lateral stiffness of its two axle boxes
        (1.02e9 N/m), holds it as the flanges would (its lateral modes then lie
        near 120 Hz, above the vehicle's).
    """

    contact_half_spacing: float = field(default=0.75, metadata=_POSITIVE)
    primary_half_spacing: float = field(default=1.0, metadata=_POSITIVE)
    secondary_half_spacing: float = field(default=1.0, metadata=_POSITIVE)
    car_cg_height: float = field(default=1.8, metadata=_POSITIVE)
    secondary_height: float = field(default=0.9, metadata=_NON_NEGATIVE)
    bogie_cg_height: float = field(default=0.6, metadata=_POSITIVE)
    axle_height: float = field(default=0.455, metadata=_POSITIVE)
    wheelset_lateral_stiffness: float = field(default=100 * 2 * 5100e3, metadata=_POSITIVE)
