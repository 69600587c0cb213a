"""Names the command line offers as choices, without importing the models.

``railvti --help`` builds every subcommand's parser; the enums these names
come from live in modules that import numpy and scipy (about a second of
start-up). This module is standard-library only and holds the enums' values
as plain tuples; ``tests/test_cli_imports.py`` checks that each tuple equals
its enum, so a new member cannot be forgotten here.
"""

from __future__ import annotations

__all__ = [
    "MODEL_KINDS",
    "MODEL_PAIRS",
    "ALL_PAIRS",
    "MESH_PRESETS",
    "DEFAULT_MESH_PRESET",
    "BOUNDARIES",
    "LOAD_POINTS",
    "IRREGULARITY_PRESETS",
    "PARAMETER_PRESETS",
    "DEFAULT_PARAMETER_PRESET",
    "CHECKPOINT_FILE",
    "OUTPUT_MARKER",
]

#: :class:`railvti.config.ModelKind` values
MODEL_KINDS: tuple[str, ...] = ("2d", "3d")

#: :data:`railvti.sweep.PAIRS` keys: vehicle/track pairs of a sweep
MODEL_PAIRS: tuple[str, ...] = ("2d", "3d", "3d-on-2d", "2d-on-3d")

#: the value of ``--pairs`` (and of :func:`railvti.envelope`'s ``pairs``) for all four pairs
ALL_PAIRS = "all"

#: :class:`railvti.mesh.trackmesh.MeshPreset` values, coarsest first
MESH_PRESETS: tuple[str, ...] = ("coarse", "default", "fine")

#: ``MeshPreset.DEFAULT.value``
DEFAULT_MESH_PRESET = "default"

#: :class:`railvti.mesh.trackmesh.Boundary` values (faces that can carry infinite elements)
BOUNDARIES: tuple[str, ...] = ("left_side", "right_side", "bottom", "start_end", "finish_end")

#: :class:`railvti.analysis.static.LoadPoint` values
LOAD_POINTS: tuple[str, ...] = ("midspan", "sleeper")

#: :func:`railvti.contact.irregularity.preset_names` (``Preset`` values, in order)
IRREGULARITY_PRESETS: tuple[str, ...] = (
    "D11",
    "D12",
    "D13",
    "german-low",
    "german-high",
    "fra-1",
    "fra-2",
    "fra-3",
    "fra-4",
    "fra-5",
    "fra-6",
)

#: keys of :data:`railvti.presets.PRESETS` (parameter sets of published studies)
PARAMETER_PRESETS: tuple[str, ...] = ("nguyen2014",)

#: the parameter preset a run uses unless told otherwise
DEFAULT_PARAMETER_PRESET = "nguyen2014"

#: a run's checkpoint in its output folder (:mod:`railvti.checkpoint`); the CLI looks
#: for it beside ``--out`` before it imports the models
CHECKPOINT_FILE = "checkpoint.npz"

#: the file that marks a folder as a railvti command's output (a run's, a sweep's): the
#: only folders ``--overwrite`` replaces
OUTPUT_MARKER = ".railvti-output"
