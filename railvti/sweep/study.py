"""What a sweep runs: a study (a base configuration and what it varies) and its cases.

A :class:`Study` is a base :class:`~railvti.config.RunConfig` and its
:class:`SweepOptions`: vehicle/track pairs (:data:`PAIRS`), speeds, irregularity
profiles, and any other configuration key swept through ``vary``. Its
:meth:`~Study.cases` are every combination, each a :class:`Case` with a folder
name, an envelope group and a digest of its resolved configuration and of the code
(:func:`case_digest`), by which a sweep recognises a case it has already run.
:func:`load_study` reads a study from TOML; :func:`resolve_study` is the one way
the command line and :func:`railvti.envelope` turn their arguments into a study.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import itertools
import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..choices import ALL_PAIRS
from ..config import ModelKind, RunConfig
from ..configio import from_mapping, to_mapping
from ..errors import ConfigError
from ..output.tables import null_nan
from ..provenance import code_version

__all__ = [
    "PAIRS",
    "SweepOptions",
    "Case",
    "Study",
    "case_digest",
    "load_study",
    "resolve_study",
    "varied_label",
]

#: pair label -> (vehicle model, track model); "2d" and "3d" are the paper's pairs
PAIRS: dict[str, tuple[ModelKind, ModelKind]] = {
    "2d": (ModelKind.TWO_D, ModelKind.TWO_D),
    "3d": (ModelKind.THREE_D, ModelKind.THREE_D),
    "3d-on-2d": (ModelKind.THREE_D, ModelKind.TWO_D),
    "2d-on-3d": (ModelKind.TWO_D, ModelKind.THREE_D),
}

#: run-configuration keys a study sets through its own options -> that option
_SWEPT_KEYS = {
    "model": "pairs",
    "vehicle_model": "pairs",
    "track_model": "pairs",
    "speed_kmh": "speeds_kmh",
    "irregularity": "profiles",
}

#: keys of the ``[sweep]`` table that were renamed -> their name now
_RENAMED_KEYS = {"models": "pairs"}


def varied_label(key: str, value: Any) -> str:
    """``name=value`` of a varied key in folder names and reports (the key's last part)."""
    name = key.rsplit(".", 1)[-1]
    return f"{name}={value:g}" if isinstance(value, float) else f"{name}={value}"


@dataclass(frozen=True)
class SweepOptions:
    """The ``[sweep]`` table of a study file.

    Attributes
    ----------
    pairs : tuple of str
        Vehicle/track pairs (:data:`PAIRS`): ``2d``, ``3d``, ``3d-on-2d`` (the
        27-DOF vehicle on the 2D track), ``2d-on-3d``.
    speeds_kmh : tuple of float
        Speeds (km/h).
    profiles : tuple of str
        Irregularity presets (or ``smooth``).
    batch_size : int or None
        Largest number of cases run together on one factor; ``None``: up to 27
        on the 3D track (:data:`railvti.sweep.plan.DEFAULT_BATCH_3D`), one on the
        2D track (:func:`railvti.sweep.plan.plan_batches`).
    case_plots : bool
        Write each case's PNGs too (about a second per case).
    """

    pairs: tuple[str, ...] = ("2d",)
    speeds_kmh: tuple[float, ...] = tuple(float(v) for v in range(200, 361, 20))
    profiles: tuple[str, ...] = ("D11", "D12", "D13")
    batch_size: int | None = None
    case_plots: bool = False

    def __post_init__(self):
        for key, values in (
            ("pairs", self.pairs),
            ("speeds_kmh", self.speeds_kmh),
            ("profiles", self.profiles),
        ):
            if not values:
                raise ConfigError(f"key 'sweep.{key}': expected at least one value, got none")
            if len(set(values)) != len(values):
                raise ConfigError(
                    f"key 'sweep.{key}': expected distinct values, got {list(values)}"
                )
        for m in self.pairs:
            if m not in PAIRS:
                raise ConfigError(
                    f"key 'sweep.pairs': expected pairs among {', '.join(PAIRS)}, got {m!r}"
                )
        for v in self.speeds_kmh:
            if not (np.isfinite(v) and v > 0):
                raise ConfigError(
                    f"key 'sweep.speeds_kmh': expected positive finite speeds (km/h), got {v}"
                )
        from railvti.contact.irregularity import preset_names

        canonical = {n.lower(): n for n in (*preset_names(), "smooth")}
        for p in self.profiles:
            if p.lower() not in canonical:
                raise ConfigError(
                    f"key 'sweep.profiles': expected presets among "
                    f"{', '.join(preset_names())}, smooth; got {p!r}"
                )
        # one spelling per profile: 'd11' and 'D11' are one case, one folder, one digest
        names = tuple(canonical[p.lower()] for p in self.profiles)
        if len(set(names)) != len(names):
            raise ConfigError(
                f"key 'sweep.profiles': expected distinct values, got {list(self.profiles)}"
            )
        object.__setattr__(self, "profiles", names)
        if self.batch_size is not None and self.batch_size < 1:
            raise ConfigError(
                f"key 'sweep.batch_size': expected a positive number of cases, "
                f"got {self.batch_size}"
            )


def _set_key(mapping: dict, key: str, value: Any) -> None:
    *parents, leaf = key.split(".")
    node = mapping
    for p in parents:
        if not isinstance(node.get(p), dict):
            raise ConfigError(
                f"key 'sweep.vary.{key}': {p!r} is not a section of the configuration"
            )
        node = node[p]
    if leaf not in node:
        raise ConfigError(f"key 'sweep.vary.{key}': no such configuration key")
    node[leaf] = value


def case_digest(config: RunConfig) -> str:
    """Hash of a case's resolved configuration and of :func:`code_version`."""
    text = json.dumps(
        {"config": null_nan(config.to_mapping()), "code": code_version()},
        sort_keys=True,
        allow_nan=False,
    )
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Case:
    """One case of a study.

    Attributes
    ----------
    config : RunConfig
    pair : str
        Its vehicle/track pair (:data:`PAIRS`).
    varied : tuple of (key, value)
        The values of the study's ``vary`` keys.
    name : str
        Its folder under ``cases/``.
    group : str
        Its envelope group: the pair and the varied values.
    digest : str
        :func:`case_digest` of its configuration.
    """

    config: RunConfig
    pair: str
    varied: tuple[tuple[str, Any], ...] = ()

    @property
    def group(self) -> str:
        return "_".join([self.pair] + [varied_label(k, v) for k, v in self.varied])

    @property
    def name(self) -> str:
        c = self.config
        return f"{self.group}_{c.irregularity}_{c.speed_kmh:g}kmh"

    @functools.cached_property
    def digest(self) -> str:
        return case_digest(self.config)


@dataclass(frozen=True)
class Study:
    """A base configuration and what a sweep varies.

    Attributes
    ----------
    base : RunConfig
        Everything but the swept values.
    sweep : SweepOptions
    vary : tuple of (key, tuple of values)
        Further configuration keys to sweep, dotted (``"track.pad_stiffness"``);
        every combination of their values is a group of cases.
    """

    base: RunConfig = field(default_factory=RunConfig)
    sweep: SweepOptions = field(default_factory=SweepOptions)
    vary: tuple[tuple[str, tuple], ...] = ()

    def __post_init__(self):
        for key, values in self.vary:
            if key.split(".")[0] in _SWEPT_KEYS:
                raise ConfigError(
                    f"key 'sweep.vary.{key}': sweep it with sweep.pairs, "
                    "sweep.speeds_kmh or sweep.profiles"
                )
            if not values:
                raise ConfigError(f"key 'sweep.vary.{key}': expected a non-empty list of values")
        cases = self.cases()  # every varied value must make a valid configuration
        names = [c.name for c in cases]
        if len(set(names)) != len(names):
            raise ConfigError("sweep: two cases would share a folder; give distinct values")

    def cases(self) -> list[Case]:
        """Every case, by varied values, pair, profile and speed."""
        out = []
        base = self.base.to_mapping()
        keys = [k for k, _ in self.vary]
        for values in itertools.product(*(v for _, v in self.vary)):
            mapping = json.loads(json.dumps(base))  # a deep copy of plain data
            for k, v in zip(keys, values):
                _set_key(mapping, k, v)
            cfg = from_mapping(RunConfig, mapping, where="sweep.vary") if keys else self.base
            varied = tuple(zip(keys, values))
            for m in self.sweep.pairs:
                vehicle, track = PAIRS[m]
                pair = cfg.replace(
                    model=track if vehicle is track else ModelKind.TWO_D,
                    vehicle_model=None if vehicle is track else vehicle,
                    track_model=None if vehicle is track else track,
                )
                for p in self.sweep.profiles:
                    for s in self.sweep.speeds_kmh:
                        c = pair.replace(speed_kmh=float(s), irregularity=p)
                        if c.output.vtk_every:
                            raise ConfigError(
                                "key 'output.vtk_every': a sweep writes no VTK "
                                "frames; run the case alone (railvti run)"
                            )
                        out.append(Case(c, m, varied))
        return out

    def to_mapping(self) -> dict:
        return {
            "base": self.base.to_mapping(),
            "sweep": to_mapping(self.sweep),
            "vary": {k: list(v) for k, v in self.vary},
        }


def load_study(path: str | Path) -> Study:
    """A study from TOML: any run-configuration keys, and a ``[sweep]`` table
    (:class:`SweepOptions`) with an optional ``[sweep.vary]`` table of dotted keys
    and their lists of values::

        [track3d]
        mesh = "coarse"

        [sweep]
        pairs = ["2d", "3d"]
        speeds_kmh = [200, 280, 360]
        profiles = ["D11"]

        [sweep.vary]
        "track.pad_stiffness" = [100e6, 200e6]

    Raises
    ------
    ConfigError
        The file cannot be read or is not TOML; a key is unknown (a renamed key
        names its new name), a value out of range, or a swept key set as a base key.
    """
    import tomllib

    p = Path(path)
    try:
        data = tomllib.loads(p.read_bytes().decode("utf-8"))
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read the study: {exc.strerror or exc}") from exc
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(f"{p}: invalid TOML: {exc}") from exc
    sweep = data.pop("sweep", {})
    if not isinstance(sweep, dict):
        raise ConfigError(f"{p}: key 'sweep': expected a table, got {type(sweep).__name__}")
    for old, new in _RENAMED_KEYS.items():
        if old in sweep:
            raise ConfigError(
                f"{p}: key 'sweep.{old}' is now 'sweep.{new}' (vehicle/track pairs); rename it"
            )
    vary = sweep.pop("vary", {})
    if not isinstance(vary, dict):
        raise ConfigError(f"{p}: key 'sweep.vary': expected a table, got {type(vary).__name__}")
    varied = []
    for k, v in vary.items():
        if not isinstance(v, list):
            raise ConfigError(f"{p}: key 'sweep.vary.{k}': expected a list of values, got {v!r}")
        varied.append((k, tuple(v)))
    for key, where in _SWEPT_KEYS.items():
        if key in data:
            raise ConfigError(f"{p}: key {key!r}: a study sweeps it; set sweep.{where} instead")
    base = from_mapping(RunConfig, data, where=str(p))
    options = from_mapping(SweepOptions, sweep, where=f"{p}: [sweep]")
    try:
        return Study(base, options, tuple(varied))
    except ConfigError as exc:
        raise ConfigError(f"{p}: {exc}") from exc


def resolve_study(
    study: Study | RunConfig | str | Path | None = None,
    *,
    pairs: Sequence[str] | None = None,
    speeds_kmh: Sequence[float] | None = None,
    profiles: Sequence[str] | None = None,
    batch_size: int | None = None,
    case_plots: bool | None = None,
) -> Study:
    """The study a sweep runs: ``study`` with the options given (``None``: the study's).

    Parameters
    ----------
    study : Study, RunConfig, path or None
        A study; a base configuration (with the default :class:`SweepOptions`); a
        study file (:func:`load_study`); or ``None``: the default preset's
        configuration (:meth:`RunConfig.from_preset`) and the default options.
    pairs : sequence of str, optional
        Vehicle/track pairs (:data:`PAIRS`), or ``["all"]`` for all four.
    speeds_kmh : sequence of float, optional
        Speeds (km/h).
    profiles : sequence of str, optional
        Irregularity presets.
    batch_size : int, optional
        Largest number of cases run together on one factor.
    case_plots : bool, optional
        Write each case's PNGs too.

    Returns
    -------
    Study
    """
    if study is None:
        study = Study(RunConfig.from_preset())
    elif isinstance(study, RunConfig):
        study = Study(study)
    elif not isinstance(study, Study):
        study = load_study(study)
    over: dict[str, Any] = {}
    if pairs is not None:
        if ALL_PAIRS in pairs and len(pairs) > 1:
            raise ConfigError(
                f"pairs: {ALL_PAIRS!r} stands for the four pairs, alone; got {list(pairs)}"
            )
        over["pairs"] = tuple(PAIRS) if ALL_PAIRS in pairs else tuple(pairs)
    if speeds_kmh is not None:
        over["speeds_kmh"] = tuple(float(v) for v in speeds_kmh)
    if profiles is not None:
        over["profiles"] = tuple(profiles)
    if batch_size is not None:
        over["batch_size"] = batch_size
    if case_plots is not None:
        over["case_plots"] = case_plots
    if not over:
        return study
    return dataclasses.replace(study, sweep=dataclasses.replace(study.sweep, **over))
