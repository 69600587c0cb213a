"""railvti: railway vehicle-track interaction on ballasted track (2D and 3D FE models).

Scripting entry points::

    import railvti
    result = railvti.run(railvti.RunConfig(speed_kmh=340, irregularity="D13"))
    result.summary()["contact_force_daf_max"]
    result.to_dir("out")
    sweep = railvti.envelope(out="sweep", pairs=["2d"], speeds_kmh=[250, 330])

Each command of the ``railvti`` console script is one function here, with the
command's defaults: :func:`run` (``railvti run``), :func:`paper`, :func:`compare`,
:func:`modes`, :func:`irregularity`, :func:`static2d` / :func:`static3d`,
:func:`receptance2d` / :func:`receptance3d` and :func:`receptance_convergence`.
``railvti.__version__`` is the installed distribution's version.

The names below are imported on first use (PEP 562), so that ``import
railvti.fem`` or ``railvti --help`` does not load every analysis.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

#: public name -> ``"module"`` that defines it under that name, or ``"module:name"``
#: (the entry-point notation) where the defining module names it otherwise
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
    "envelope": "railvti.sweep.run",
    "paper": "railvti.paper_case:paper_case",
    "compare": "railvti.sweep_report:compare_sweep",
    "modes": "railvti.vehicle_modes:vehicle_modes",
    "irregularity": "railvti.irregularity_report:generate_irregularity",
}

__all__ = [
    "LoadPoint",
    "ModelKind",
    "Result",
    "RunConfig",
    "Track3DOptions",
    "envelope",
    "compare",
    "irregularity",
    "load_config",
    "modes",
    "paper",
    "receptance2d",
    "receptance3d",
    "receptance_convergence",
    "run",
    "static2d",
    "static3d",
]


def __getattr__(name: str) -> object:
    value: object
    if name == "__version__":
        from .provenance import package_version

        value = package_version()
    else:
        try:
            module, _, attr = _EXPORTS[name].partition(":")
        except KeyError:
            raise AttributeError(f"module 'railvti' has no attribute {name!r}") from None
        value = getattr(importlib.import_module(module), attr or name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__) | {"__version__"})


if TYPE_CHECKING:  # pragma: no cover
    from .analysis.convergence import receptance_convergence
    from .analysis.receptance import receptance2d, receptance3d
    from .analysis.static import LoadPoint, static2d, static3d
    from .analysis.transient import run
    from .config import ModelKind, RunConfig, Track3DOptions, load_config
    from .irregularity_report import generate_irregularity as irregularity
    from .paper_case import paper_case as paper
    from .results import Result
    from .sweep.run import envelope
    from .sweep_report import compare_sweep as compare
    from .vehicle_modes import vehicle_modes as modes

    __version__: str
