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

from dataclasses import dataclass

__all__ = ["VehicleParams", "NGUYEN2014_VEHICLE", "G", "Vehicle3DGeometry"]

#: standard gravity (m/s^2)
G = 9.81


@dataclass(frozen=True)
class VehicleParams:
    """Rigid multibody vehicle: car body, two bogies, four wheelsets.

    Attributes (SI)
    ---------------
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

    bogie_distance: float = 17.375
    wheelset_distance: float = 2.5
    car_mass: float = 53_500.0
    car_inertia: tuple[float, float, float] = (9.57e4, 1.69e6, 1.69e6)
    bogie_mass: float = 3_500.0
    bogie_inertia: tuple[float, float, float] = (2231.0, 4569.0, 2802.0)
    wheelset_mass: float = 1_800.0
    wheelset_inertia_x: float = 880.0
    k2v: float = 410e3
    c2v: float = 45e3
    k2h: float = 315.6e3
    c2h: float = 50e3
    k2l: float = 500e3
    c2l: float = 65.4e3
    k1v: float = 873e3
    c1v: float = 24e3
    k1h: float = 5100e3
    c1h: float = 58.86e3
    k1l: float = 24_000e3
    c1l: float = 19.62e3
    gravity: float = G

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

    contact_half_spacing: float = 0.75
    primary_half_spacing: float = 1.0
    secondary_half_spacing: float = 1.0
    car_cg_height: float = 1.8
    secondary_height: float = 0.9
    bogie_cg_height: float = 0.6
    axle_height: float = 0.455
    wheelset_lateral_stiffness: float = 100 * 2 * 5100e3
