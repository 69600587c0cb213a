"""Which code wrote a result: the package version and a hash of the numerical sources.

:func:`package_version` is the installed distribution's version (``railvti.__version__``).

A sweep reuses a case, and a run resumes from a checkpoint, only when they were
written by the same :func:`code_version`; editing a figure or a report changes
nothing that version covers (:data:`PRESENTATION_SOURCES`).
"""

from __future__ import annotations

import functools
import hashlib
import importlib
from pathlib import Path

__all__ = [
    "code_version",
    "package_version",
    "source_files",
    "PRESENTATION_SOURCES",
    "UNKNOWN_VERSION",
]

#: the version of a source tree that was never installed (no package metadata)
UNKNOWN_VERSION = "0+unknown"

#: the packages whose sources make up :func:`code_version`
_SOURCE_PACKAGES = ("railvti", "railvti.fem", "railvti.mesh", "railvti.vehicle", "railvti.contact")

#: sources that only present what the cases wrote (the command line, figures, the
#: envelopes and reports drawn from the case folders on every run): left out of
#: :func:`code_version`, so that editing a report does not run a study again
PRESENTATION_SOURCES = (
    "railvti/cli/",
    "railvti/sweep_report.py",
    "railvti/sweep/envelope.py",
    "railvti/output/plots.py",
    "railvti/irregularity_report.py",
)


def source_files() -> list[Path]:
    """The source files :func:`code_version` hashes: every ``.py`` file of railvti's
    packages but the :data:`PRESENTATION_SOURCES`."""
    roots = sorted({Path(importlib.import_module(p).__path__[0]) for p in _SOURCE_PACKAGES})
    files = sorted({f for r in roots for f in r.rglob("*.py")})
    top = Path(__file__).resolve().parents[1]  # the folder that holds railvti/
    return [
        f
        for f in files
        if not any(
            f.is_relative_to(top) and f.relative_to(top).as_posix().startswith(s)
            for s in PRESENTATION_SOURCES
        )
    ]


@functools.cache
def package_version() -> str:
    """The installed distribution's version (PEP 440), from its metadata; or
    :data:`UNKNOWN_VERSION` when railvti runs from a source tree never installed."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("railvti")
    except PackageNotFoundError:
        return UNKNOWN_VERSION


@functools.cache
def code_version() -> str:
    """The package version and a hash of the sources a case's outputs depend on
    (:func:`source_files`): a case's results are reused only from the same code."""
    h = hashlib.sha256()
    for f in source_files():
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return f"{package_version()}+{h.hexdigest()[:12]}"
