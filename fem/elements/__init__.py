"""Element routines, vectorised over elements: ``(E, ...) -> (E, nd, nd)``."""

from .beam2d import (
    timoshenko2d_mass,
    timoshenko2d_rotation_shape,
    timoshenko2d_shape,
    timoshenko2d_shape_dx,
    timoshenko2d_stiffness,
    timoshenko_phi,
    winkler2d_stiffness,
)
from .beam3d import (
    beam3d_frame,
    beam3d_rotate,
    timoshenko3d,
    timoshenko3d_local,
    timoshenko3d_shape,
    timoshenko3d_shape_global,
)
from .discrete import distributing_spring, point_mass, spring_dashpot
from .hex8 import (
    HEX8_FACES,
    Hex8Formulation,
    hex8_boundary_faces,
    hex8_mass,
    hex8_stiffness,
    hex8_stress,
    hex8_volume,
)
from .infinite import infinite_face_matrices, lysmer_damping

__all__ = [
    # beam2d
    "timoshenko_phi",
    "timoshenko2d_stiffness",
    "timoshenko2d_mass",
    "timoshenko2d_shape",
    "timoshenko2d_shape_dx",
    "timoshenko2d_rotation_shape",
    "winkler2d_stiffness",
    # beam3d
    "beam3d_frame",
    "beam3d_rotate",
    "timoshenko3d",
    "timoshenko3d_local",
    "timoshenko3d_shape",
    "timoshenko3d_shape_global",
    # discrete
    "spring_dashpot",
    "point_mass",
    "distributing_spring",
    # hex8
    "Hex8Formulation",
    "hex8_stiffness",
    "hex8_mass",
    "hex8_stress",
    "hex8_volume",
    "HEX8_FACES",
    "hex8_boundary_faces",
    # infinite
    "infinite_face_matrices",
    "lysmer_damping",
]
