"""One source of the defaults: the CLI without options, the Python API and an empty TOML
file resolve to one configuration, ``RunConfig()`` (the ``nguyen2014`` preset's)."""

from __future__ import annotations

import argparse
import re

import pytest
from railvti.mesh.trackmesh import MeshPreset, preset_geometry

import railvti.cli
from railvti.cli import _common, run
from railvti.config import RunConfig, load_config
from railvti.presets import DEFAULT_PRESET, get_preset
from railvti.track.track2d import DEFAULT_LENGTH

#: the commands that build a RunConfig: how each turns its parsed arguments into it, and
#: the arguments it requires
COMMANDS = {
    "run": (run._config, ["--out", "x"]),
    "paper": (lambda a: _common.config_from_args(a, **_common.case_overrides(a)), ["--out", "x"]),
    "static": (_common.config_from_args, []),
    "receptance": (_common.config_from_args, ["--out", "x"]),
    "modes": (_common.config_from_args, []),
}


def _parse(argv: list[str]) -> argparse.Namespace:
    return railvti.cli.build_parser().parse_args(argv)


def _resolved(command: str, extra: list[str]) -> RunConfig:
    resolve, required = COMMANDS[command]
    return resolve(_parse([command, *required, *extra]))


@pytest.mark.parametrize("command", COMMANDS)
def test_cli_api_and_empty_toml_give_one_configuration(command, tmp_path):
    empty = tmp_path / "empty.toml"
    empty.write_text("")
    api = RunConfig()
    assert _resolved(command, []) == api
    assert _resolved(command, ["--config", str(empty)]) == api
    assert load_config(empty) == api
    assert RunConfig.from_preset() == api == RunConfig.from_mapping({})


def test_the_defaults_are_the_presets():
    p = get_preset(DEFAULT_PRESET)
    cfg = RunConfig()
    assert (cfg.vehicle, cfg.track, cfg.rail, cfg.hertz) == (p.vehicle, p.track, p.rail, p.hertz)
    assert (cfg.simulation.dt, cfg.simulation.hht_alpha) == (p.dt, p.hht_alpha)
    assert cfg.track2d.ballast_mass is p.ballast_mass


def test_python_run_without_a_configuration_runs_runconfig(monkeypatch):
    """``railvti.run()`` builds the model of ``RunConfig()``."""
    from railvti.analysis import transient

    seen = []

    class Built(Exception):
        pass

    def build_model(config):
        seen.append(config)
        raise Built

    monkeypatch.setattr(transient, "build_model", build_model)
    with pytest.raises(Built):
        transient.run()
    assert seen == [RunConfig()]


def test_the_defaults_the_help_quotes_are_the_configurations(capsys):
    """The parser is built without the models, so its help quotes the defaults as text;
    they must be the configuration's."""
    with pytest.raises(SystemExit):
        railvti.cli.main(["run", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    cfg, box = RunConfig(), preset_geometry(MeshPreset.DEFAULT)
    assert f"speed in km/h (default {cfg.speed_kmh:g})" in text
    assert f"model (default {cfg.model.value})" in text
    assert f"(default: {DEFAULT_LENGTH:g} on the 2D track" in text
    assert re.search(rf"subgrade depth .* \(default {box.subgrade_depth:g}\)", text)
    assert re.search(rf"half-width, .* \(default {box.half_width:g}\)", text)
    assert f"default: the config's, '{cfg.track3d.mesh.value}'" in text
