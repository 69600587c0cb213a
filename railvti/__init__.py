"""railvti: railway vehicle-track interaction on ballasted track (2D and 3D FE models).

Scripting entry points::

    import railvti
    result = railvti.run(railvti.RunConfig(speed_kmh=340, irregularity="D13"))
    result.summary()["contact_force_daf_max"]
    result.to_dir("out")

The names below are imported on first use (PEP 562), so that ``import
railvti.fem`` or ``railvti --help`` does not load every analysis.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

#: public name -> module that defines it
_EXPORTS = {
    "run": "railvti.analysis.transient",
    "RunConfig": "railvti.config",
    "ModelKind": "railvti.config",
    "load_config": "railvti.config",
    "Result": "railvti.results",
    "receptance2d": "railvti.analysis.receptance",
    "receptance3d": "railvti.analysis.receptance",
    "static2d": "railvti.analysis.static",
    "static3d": "railvti.analysis.static",
    "LoadPoint": "railvti.analysis.static",
    "Track3DOptions": "railvti.config",
    "receptance_convergence": "railvti.analysis.convergence",
}

__all__ = [
    "LoadPoint",
    "ModelKind",
    "Result",
    "RunConfig",
    "Track3DOptions",
    "load_config",
    "receptance2d",
    "receptance3d",
    "receptance_convergence",
    "run",
    "static2d",
    "static3d",
]


def __getattr__(name: str):
    try:
        module = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module 'railvti' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


if TYPE_CHECKING:  # pragma: no cover
    from .analysis.convergence import receptance_convergence
    from .analysis.receptance import receptance2d, receptance3d
    from .analysis.static import LoadPoint, static2d, static3d
    from .analysis.transient import run
    from .config import ModelKind, RunConfig, Track3DOptions, load_config
    from .results import Result
