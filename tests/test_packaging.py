"""The wheel built from the source tree works on its own in a clean venv.

The editable install of the development venv maps ``railvti.fem`` etc. onto
the source folders, so the other tests would pass even if the wheel left a
package out. Here the wheel is installed into a fresh venv whose only view of
the development venv is its site-packages directory, added to ``sys.path`` by
a ``.pth`` line for the runtime dependencies (numpy, scipy, ...). A directory
added by a ``.pth`` line is not a site directory: its own ``.pth`` files, among
them the one that installs the editable finder, are not processed (checked
below), so every ``railvti`` module must come from the wheel.
"""

import importlib.util
import os
import shutil
import subprocess
import sys
import sysconfig
import textwrap
from importlib.metadata import version
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

#: the source folders that install as railvti.<name>: no top-level package of these names
FOLDERS = ("fem", "mesh", "vehicle", "contact")


def _tree_packages() -> list[str]:
    """Every package of the source tree under its installed name (a folder with an
    ``__init__.py`` below railvti/ or one of :data:`FOLDERS`)."""
    names = []
    for root in ("railvti", *FOLDERS):
        for init in sorted((REPO / root).rglob("__init__.py")):
            rel = init.parent.relative_to(REPO / root).parts
            names.append(".".join(("railvti",) + (() if root == "railvti" else (root,)) + rel))
    return names


#: what the wheel must provide: every package of the tree, under the railvti namespace
SUBPACKAGES = tuple(n.removeprefix("railvti.") for n in _tree_packages() if n != "railvti")

#: not copied into the build tree: venvs, VCS data, build and run products
IGNORE = shutil.ignore_patterns(
    ".venv",
    ".git",
    "build",
    "dist",
    "*.egg-info",
    "__pycache__",
    ".pytest_cache",
    ".ruff_cache",
    ".hypothesis",
    "out",
    "results",
)


def _run(cmd, **kw):
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    assert proc.returncode == 0, (
        f"{' '.join(map(str, cmd))} exited {proc.returncode}\n"
        f"stdout:\n{proc.stdout[-3000:]}\nstderr:\n{proc.stderr[-3000:]}"
    )
    return proc


def _can_build_wheels() -> bool:
    """``bdist_wheel`` without build isolation: setuptools >= 70.1 has it, older ones
    take it from the ``wheel`` package."""
    major, minor = (int(x) for x in version("setuptools").split(".")[:2])
    return (major, minor) >= (70, 1) or importlib.util.find_spec("wheel") is not None


@pytest.mark.slow  # builds a wheel and a virtual environment: ~7 s
def test_wheel_installs_and_runs_in_a_clean_venv(tmp_path):
    if not _can_build_wheels():
        pytest.fail(
            f"setuptools {version('setuptools')} of {sys.prefix} has no bdist_wheel: "
            "the dev venv needs setuptools >= 70.1 or the `wheel` package"
        )
    # build from a copy of the working tree: an in-tree build would write
    # build/ and *.egg-info into the repository, and setuptools' build/lib keeps
    # files of earlier builds that a fresh wheel must not rely on
    assert not tmp_path.resolve().is_relative_to(REPO), "the copy would copy itself"
    src = tmp_path / "src"
    shutil.copytree(REPO, src, ignore=IGNORE)
    wheels = tmp_path / "wheels"
    _run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "-q",
            "-w",
            wheels,
            src,
        ]
    )
    (wheel,) = wheels.glob("railvti-*.whl")

    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", venv])
    py = venv / "bin" / "python"
    purelib = Path(
        _run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"]).stdout.strip()
    )
    dev_purelib = Path(sysconfig.get_paths()["purelib"])
    assert purelib.is_dir() and purelib != dev_purelib
    (purelib / "dev_dependencies.pth").write_text(f"{dev_purelib}\n")
    _run([py, "-m", "pip", "install", "--no-deps", "--no-index", "-q", wheel])

    cwd = tmp_path / "elsewhere"  # not the repository: ./railvti, ./fem are not importable
    cwd.mkdir()
    env = {
        k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV", "PIP_"))
    }
    env["PYTHONNOUSERSITE"] = "1"

    proc = _run([venv / "bin" / "railvti", "--help"], cwd=cwd, env=env)
    assert "usage: railvti" in proc.stdout

    check = textwrap.dedent(f"""
        import importlib.util, sys
        from pathlib import Path
        purelib, dev_purelib = Path({str(purelib)!r}), Path({str(dev_purelib)!r})
        # the .pth line put the development site-packages on sys.path, but not as a
        # site directory: the editable finder of the development venv is not active
        assert str(dev_purelib) in sys.path, sys.path
        assert not [m for m in sys.modules if m.startswith("__editable__")]
        finders = [f if isinstance(f, type) else type(f) for f in sys.meta_path]
        assert not any("editable" in f"{{c.__module__}}.{{c.__qualname__}}".lower()
                       for c in finders), sys.meta_path
        import numpy, scipy
        assert Path(numpy.__file__).is_relative_to(dev_purelib), numpy.__file__
        import railvti, {", ".join(f"railvti.{n}" for n in SUBPACKAGES)}
        print(railvti.fem.__file__)
        for name in ("railvti", {", ".join(repr(f"railvti.{n}") for n in SUBPACKAGES)}):
            f = Path(sys.modules[name].__file__)
            assert f.is_relative_to(purelib), (name, f)
        for name in {FOLDERS!r}:
            assert importlib.util.find_spec(name) is None, (name, importlib.util.find_spec(name))
            try:
                __import__(name)
            except ImportError:
                pass
            else:
                raise AssertionError(f"top-level package {{name!r}} is importable")
    """)
    proc = _run([py, "-c", check], cwd=cwd, env=env)
    fem_file = Path(proc.stdout.strip().splitlines()[-1])
    assert fem_file.is_relative_to(purelib) and fem_file.name == "__init__.py"
    assert fem_file.parent == purelib / "railvti" / "fem"
    # the wheel ships no top-level package of the source folders' names
    for name in FOLDERS:
        assert not (purelib / name).exists(), name
