"""The Python API a notebook user meets: ``railvti.<name>`` for every command, with the
command's defaults, and ``railvti.__version__`` from the package metadata.

Each command test replaces the defining function by a recorder (monkeypatch) and runs
the command with no options: the command must call that very function (the CLI is a
thin layer) and pass what the function's own defaults would give.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import inspect

import pytest

import railvti
from railvti import provenance
from railvti.cli import main
from railvti.config import RunConfig
from railvti.paper_case import PaperCase


def _defining(name: str):
    module, _, attr = railvti._EXPORTS[name].partition(":")
    return importlib.import_module(module), attr or name


@pytest.mark.parametrize("name", railvti.__all__)
def test_each_export_resolves_to_its_defining_module(name):
    module, attr = _defining(name)
    assert getattr(railvti, name) is getattr(module, attr)
    assert name in dir(railvti)


def test_all_lists_every_export():
    assert sorted(railvti.__all__) == sorted(railvti._EXPORTS)


def test_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no_such_name"):
        railvti.no_such_name  # noqa: B018


def test_version_is_the_package_metadata():
    assert railvti.__version__ == importlib.metadata.version("railvti")


def test_version_of_an_uninstalled_tree(monkeypatch):
    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "version", missing)
    assert provenance.package_version.__wrapped__() == provenance.UNKNOWN_VERSION


def _defaults(func) -> dict:
    return {
        k: p.default
        for k, p in inspect.signature(func).parameters.items()
        if p.default is not inspect.Parameter.empty
    }


def _record(monkeypatch, name: str, result):
    """Replace the function behind ``railvti.<name>`` by a recorder; return its calls."""
    module, attr = _defining(name)
    original = getattr(module, attr)
    calls = []

    def recorder(*args, **kwargs):
        calls.append(inspect.signature(original).bind(*args, **kwargs).arguments)
        return result(*args, **kwargs)

    monkeypatch.setattr(module, attr, recorder)
    return calls, _defaults(original)


def test_paper_command_calls_railvti_paper(monkeypatch, tmp_path):
    calls, defaults = _record(monkeypatch, "paper", lambda *a, **k: PaperCase({}, {}, []))
    assert main(["paper", "--out", str(tmp_path / "p"), "--quiet"]) == 0
    (call,) = calls
    # the command's case is the function's default case (base=None: RunConfig())
    assert call["base"] == RunConfig()
    assert call.get("record_s", defaults["record_s"]) == defaults["record_s"]


def test_compare_command_calls_railvti_compare(monkeypatch, tmp_path):
    calls, defaults = _record(monkeypatch, "compare", lambda *a, **k: [])
    assert main(["compare", str(tmp_path)]) == 0
    (call,) = calls
    assert str(call["folder"]) == str(tmp_path)
    assert (call["a"], call["b"]) == (defaults["a"], defaults["b"])


@pytest.mark.parametrize("vehicle", ["2d", "3d"])
def test_modes_command_calls_railvti_modes(monkeypatch, capsys, vehicle):
    calls, defaults = _record(monkeypatch, "modes", railvti.modes)
    argv = ["modes", "--json"] + ([] if vehicle == defaults["vehicle"] else ["--vehicle", vehicle])
    assert main(argv) == 0
    (call,) = calls
    assert call["config"] == RunConfig()
    assert call["vehicle"] == vehicle
    assert len(railvti.modes(vehicle=vehicle)) == (2 if vehicle == "2d" else 19)


def test_irregularity_command_calls_railvti_irregularity(monkeypatch, tmp_path):
    def write(out_dir, *args, **kwargs):
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "irregularity.csv").write_text("x_m\n")
        return [out_dir / "irregularity.csv"]

    calls, defaults = _record(monkeypatch, "irregularity", write)
    assert main(["irregularity", "--out", str(tmp_path / "i")]) == 0
    (call,) = calls
    given = {k: call.get(k, defaults[k]) for k in ("profile", "length", "seed")}
    assert given == {k: defaults[k] for k in given}
    assert (tmp_path / "i" / "irregularity.csv").is_file()


def test_irregularity_unknown_profile_is_a_config_error(tmp_path):
    from railvti.errors import ConfigError

    with pytest.raises(ConfigError, match="D11"):
        railvti.irregularity(tmp_path, "D99")
