"""Options shared by several subcommands.

The ``add_*`` functions only use argparse and :mod:`railvti.choices`, so that
building the parser (``railvti --help``) imports neither numpy nor the models;
the functions that turn parsed arguments into objects import them when called.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from typing import TYPE_CHECKING, Any

from ..choices import BOUNDARIES, IRREGULARITY_PRESETS, MESH_PRESETS, MODEL_KINDS

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np

    from ..config import RunConfig

__all__ = [
    "positive",
    "non_negative",
    "non_negative_int",
    "positive_int",
    "add_config_options",
    "add_model_option",
    "add_track3d_options",
    "add_box_options",
    "add_frequency_options",
    "frequencies_from_args",
    "config_from_args",
    "OPTION_KEYS",
    "name_options",
]

#: the configuration key each option sets: an error about the key names the option too,
#: when it was given (``--length (key 'track.length'): ...``)
OPTION_KEYS: dict[str, str] = {
    "--model": "model",
    "--vehicle": "vehicle_model",
    "--track": "track_model",
    "--speed": "speed_kmh",
    "--profile": "irregularity",
    "--smooth": "irregularity",
    "--seed": "seed",
    "--length": "track.length",
    "--mesh": "track3d.mesh",
    "--infinite": "track3d.infinite_boundaries",
    "--subgrade-depth": "track3d.subgrade_depth",
    "--half-width": "track3d.half_width",
    "--vtk-every": "output.vtk_every",
}


def _number(text: str, kind: type, ok, what: str):
    try:
        v = kind(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
    if not ((kind is not float or math.isfinite(v)) and ok(v)):
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
    return v


def positive(text: str) -> float:
    """argparse type: a finite number > 0."""
    return _number(text, float, lambda v: v > 0, "a positive finite number")


def non_negative(text: str) -> float:
    """argparse type: a finite number >= 0."""
    return _number(text, float, lambda v: v >= 0, "a finite number >= 0")


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    return _number(text, int, lambda v: v >= 1, "a positive integer")


def non_negative_int(text: str) -> int:
    """argparse type: an integer >= 0."""
    return _number(text, int, lambda v: v >= 0, "an integer >= 0")


def add_config_options(
    p: argparse.ArgumentParser, help: str = "run configuration file (TOML)"
) -> None:  # noqa: A002
    """``--config TOML``: the run configuration file."""
    p.add_argument("--config", metavar="TOML", help=help)


def add_model_option(p: argparse.ArgumentParser) -> None:
    """``--model {2d,3d}``, for the commands that run either track model."""
    p.add_argument("--model", choices=MODEL_KINDS, help="model (default 2d)")


def add_track3d_options(p: argparse.ArgumentParser) -> None:
    """``--length`` (``[track] length``, both models) and the overrides of the ``[track3d]``
    section: ``--mesh``, ``--infinite``, ``--subgrade-depth`` and ``--half-width``."""
    p.add_argument(
        "--mesh",
        choices=MESH_PRESETS,
        help="3D mesh density preset (default: the config's, 'default')",
    )
    p.add_argument(
        "--length",
        type=positive,
        metavar="M",
        help="track length in m, whole sleeper bays, in both models (default: 90 on the 2D "
        "track, the mesh preset's on the 3D one)",
    )
    p.add_argument(
        "--infinite",
        nargs="+",
        choices=BOUNDARIES,
        metavar="FACE",
        help="faces with infinite elements (default: left_side "
        f"right_side bottom; choices: {' '.join(BOUNDARIES)})",
    )
    add_box_options(p)


def add_case_options(p: argparse.ArgumentParser, *, smooth: bool = False) -> None:
    """``--speed KMH`` and ``--profile NAME`` (and, with ``smooth``, ``--smooth`` as
    the alternative to ``--profile``); read back by :func:`case_overrides`."""
    p.add_argument("--speed", type=positive, metavar="KMH", help="speed in km/h (default 300)")
    g = p.add_mutually_exclusive_group() if smooth else p
    g.add_argument(
        "--profile", metavar="NAME", help=f"irregularity preset: {', '.join(IRREGULARITY_PRESETS)}"
    )
    if smooth:
        g.add_argument("--smooth", action="store_true", help="no irregularity")


def case_overrides(args) -> dict:
    """The :class:`~railvti.config.RunConfig` fields :func:`add_case_options` set."""
    over = {}
    if args.speed is not None:
        over["speed_kmh"] = args.speed
    if getattr(args, "smooth", False):
        over["irregularity"] = "smooth"
    elif args.profile:
        over["irregularity"] = args.profile
    return over


def add_box_options(p: argparse.ArgumentParser) -> None:
    """``--subgrade-depth`` and ``--half-width``: the size of the 3D subgrade box."""
    p.add_argument(
        "--subgrade-depth",
        type=positive,
        metavar="M",
        help="3D subgrade depth below the formation in m (default 3)",
    )
    p.add_argument(
        "--half-width",
        type=positive,
        metavar="M",
        help="3D subgrade half-width, track centre to a side face, in m (default 5)",
    )


def add_frequency_options(p: argparse.ArgumentParser, fmin: float, fmax: float, df: float) -> None:
    """``--fmin``, ``--fmax``, ``--df`` (Hz) of a frequency sweep, with their defaults."""
    p.add_argument(
        "--fmin", type=non_negative, default=fmin, help=f"lowest frequency, Hz ({fmin:g})"
    )
    p.add_argument("--fmax", type=positive, default=fmax, help=f"highest frequency, Hz ({fmax:g})")
    p.add_argument("--df", type=positive, default=df, help=f"frequency step, Hz ({df:g})")


def frequencies_from_args(args) -> np.ndarray:
    """The sweep of :func:`add_frequency_options`: ``fmin, fmin + df, ..., fmax`` (Hz)."""
    import numpy as np

    from ..errors import ConfigError

    if not args.fmin < args.fmax:
        raise ConfigError(
            f"--fmin, --fmax: expected fmin < fmax, got {args.fmin:g} and {args.fmax:g} Hz"
        )
    if args.df > args.fmax - args.fmin:
        raise ConfigError(
            f"--df: expected a step within fmax - fmin = "
            f"{args.fmax - args.fmin:g} Hz, got {args.df:g} Hz"
        )

    return np.arange(args.fmin, args.fmax + 0.5 * args.df, args.df)


def name_options(message: str, args: argparse.Namespace) -> str:
    """``message`` with each key that an option given in ``args`` set named as that option
    (the value is the option's, not a TOML file's); a message about ``--config``'s file
    itself is kept as it is."""
    config = getattr(args, "config", None)
    if config and message.startswith(f"{config}: "):
        return message
    for option, key in OPTION_KEYS.items():
        given = getattr(args, option[2:].replace("-", "_"), None)
        if given is not None and given is not False:
            message = message.replace(f"key {key!r}", f"{option} (key {key!r})")
    return message


def config_from_args(args, base: RunConfig | None = None, **overrides) -> RunConfig:
    """The run configuration ``base`` (default: of ``--config``, or ``RunConfig()``) with the
    options given."""
    from railvti.mesh.trackmesh import Boundary, MeshPreset

    from ..config import ModelKind, RunConfig, load_config

    if base is not None:
        cfg = base
    elif getattr(args, "config", None):
        cfg = load_config(args.config)
    else:
        cfg = RunConfig()
    if getattr(args, "model", None):
        overrides["model"] = ModelKind(args.model)
    t3: dict[str, Any] = {}
    if getattr(args, "mesh", None):
        t3["mesh"] = MeshPreset(args.mesh)
    if getattr(args, "infinite", None):
        t3["infinite_boundaries"] = tuple(Boundary(b) for b in args.infinite)
    for name in ("subgrade_depth", "half_width"):
        if getattr(args, name, None) is not None:
            t3[name] = getattr(args, name)
    if t3:
        overrides["track3d"] = dataclasses.replace(cfg.track3d, **t3)
    if getattr(args, "length", None) is not None:
        overrides["track"] = dataclasses.replace(cfg.track, length=args.length)
    return cfg.replace(**overrides) if overrides else cfg
