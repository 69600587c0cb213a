"""Materials of the 3D track: an elastic solid plus Rayleigh damping per material id.

The cells of :class:`railvti.mesh.trackmesh.TrackMesh3D` carry a
:class:`~railvti.mesh.trackmesh.MaterialId`; :class:`Materials` maps each id to a
:class:`TrackMaterial`, i.e. a :class:`railvti.fem.materials.ElasticMaterial`
(the material law) and a :class:`railvti.fem.damping.RayleighDamping`.

Values (:meth:`Materials.from_params`): Young's moduli and densities of
Table 3 (:class:`railvti.track.params.TrackParams`). The paper gives no Poisson
ratios; assumed typical values: concrete sleeper 0.2 (EN 1992-1-1, 3.1.3,
uncracked concrete), ballast 0.2 and subgrade 0.3 (within the 0.2-0.35 range
used for ballast and soils in 3D track models). Rayleigh damping (the track
parameters' ``rayleigh_alpha``, ``rayleigh_beta``: the paper's 23.445 1/s and
9.9502e-5 s, Eq. 7) applies to ballast and subgrade only.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from railvti.fem.damping import RayleighDamping
from railvti.fem.errors import FemError
from railvti.fem.materials import ElasticMaterial
from railvti.mesh.trackmesh import MaterialId

from .params import NGUYEN2014_TRACK, TrackParams

__all__ = ["TrackMaterial", "Materials"]


@dataclass(frozen=True)
class TrackMaterial:
    """A named elastic solid with optional Rayleigh damping.

    Attributes
    ----------
    name : str
    solid : ElasticMaterial
        E (Pa), nu (-), density (kg/m^3).
    damping : RayleighDamping
        ``C_e = alpha M_e + beta K_e``; zero coefficients for an undamped material.
    """

    name: str
    solid: ElasticMaterial
    damping: RayleighDamping = field(default_factory=RayleighDamping)

    @property
    def damped(self) -> bool:
        """True if Rayleigh damping applies to this material."""
        return self.damping.alpha != 0.0 or self.damping.beta != 0.0


@dataclass(frozen=True)
class Materials:
    """Material table ``MaterialId -> TrackMaterial`` of the 3D track."""

    table: Mapping[MaterialId, TrackMaterial]

    def __post_init__(self) -> None:
        object.__setattr__(self, "table", MappingProxyType(dict(self.table)))

    def __getitem__(self, material_id: int) -> TrackMaterial:
        try:
            return self.table[MaterialId(int(material_id))]
        except (KeyError, ValueError):
            raise FemError(
                f"no material with id {material_id!r}; ids are {[int(k) for k in self.table]}"
            ) from None

    @classmethod
    def from_params(
        cls,
        params: TrackParams = NGUYEN2014_TRACK,
        *,
        nu_sleeper: float = 0.2,
        nu_ballast: float = 0.2,
        nu_subgrade: float = 0.3,
    ) -> Materials:
        """Table 3 moduli and densities, assumed Poisson ratios, the params' Rayleigh damping."""
        p = params
        ray = RayleighDamping(p.rayleigh_alpha, p.rayleigh_beta)
        return cls(
            {
                MaterialId.SLEEPER: TrackMaterial(
                    "sleeper", ElasticMaterial(p.sleeper_modulus, nu_sleeper, p.sleeper_density)
                ),
                MaterialId.BALLAST: TrackMaterial(
                    "ballast",
                    ElasticMaterial(p.ballast_modulus, nu_ballast, p.ballast_density),
                    ray,
                ),
                MaterialId.SUBGRADE: TrackMaterial(
                    "subgrade",
                    ElasticMaterial(p.subgrade_modulus, nu_subgrade, p.subgrade_density),
                    ray,
                ),
            }
        )

    def per_cell(self, material: np.ndarray) -> dict[str, np.ndarray]:
        """Cell-wise property arrays for an array of material ids.

        Returns
        -------
        dict
            ``E`` (Pa), ``nu``, ``density`` (kg/m^3), ``rayleigh_alpha`` (1/s),
            ``rayleigh_beta`` (s); each of shape ``material.shape``.
        """
        material = np.asarray(material)
        ids = np.array([int(k) for k in self.table])
        if not np.isin(material, ids).all():
            raise FemError(f"material ids {np.setdiff1d(material, ids)} not in the table")
        getters = {
            "E": lambda m: m.solid.E,
            "nu": lambda m: m.solid.nu,
            "density": lambda m: m.solid.density,
            "rayleigh_alpha": lambda m: m.damping.alpha,
            "rayleigh_beta": lambda m: m.damping.beta,
        }
        lut = np.zeros((len(getters), int(ids.max()) + 1))
        for k, m in self.table.items():
            lut[:, int(k)] = [get(m) for get in getters.values()]
        return {name: lut[i][material] for i, name in enumerate(getters)}
