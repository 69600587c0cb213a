"""railvti: railway vehicle-track interaction on ballasted track (2D and 3D FE models).

Scripting entry points::

    import railvti
    result = railvti.run(railvti.RunConfig(speed_kmh=340, irregularity="D13"))
    result.summary()["contact_force_daf_max"]
    result.to_dir("out")
"""

from railvti.mesh.track3d_model import Track3DOptions

from .config import ModelKind, RunConfig, load_config
from .results import Result
from .simulate import run
from .track3d_convergence import receptance_convergence
from .track3d_response import receptance3d, static3d
from .track_response import LoadPoint, receptance2d, static2d

__all__ = [
    "run", "RunConfig", "ModelKind", "load_config", "Result", "receptance2d", "static2d",
    "LoadPoint", "Track3DOptions", "static3d", "receptance3d", "receptance_convergence",
]
