"""Type-check railvti as it installs: ``python scripts/typecheck.py [mypy options]``.

The library folders fem/, mesh/, vehicle/ and contact/ install as railvti.fem, ...
(``[tool.setuptools.package-dir]`` in pyproject.toml); an editable install maps them
with an import hook, which mypy does not run. So this script lays out the installed
package as links under build/typecheck/ (the ``mypy_path`` of ``[tool.mypy]``), runs
mypy with the options of ``[tool.mypy]`` and reports each file by its path in the
repository. The exit code is mypy's.
"""

from __future__ import annotations

import shutil
import sys
import tomllib
from pathlib import Path

from mypy import api

ROOT = Path(__file__).resolve().parents[1]
TREE = ROOT / "build" / "typecheck"


def link_tree() -> dict[str, str]:
    """Build the installed layout under :data:`TREE`; returns its prefixes (posix, as
    mypy prints them) -> the repository's."""
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    folders = {"railvti": "railvti", **setuptools["package-dir"]}
    shutil.rmtree(TREE, ignore_errors=True)
    top = TREE / "railvti"
    top.mkdir(parents=True)
    for entry in (ROOT / "railvti").iterdir():
        if entry.name != "__pycache__":
            (top / entry.name).symlink_to(entry)
    prefixes = {}
    for package, folder in sorted(folders.items(), key=lambda kv: -kv[0].count(".")):
        installed = TREE.joinpath(*package.split("."))
        if package != "railvti":
            installed.symlink_to(ROOT / folder, target_is_directory=True)
        prefixes[installed.relative_to(ROOT).as_posix() + "/"] = folder + "/"
    return prefixes


def main(argv: list[str]) -> int:
    prefixes = link_tree()
    stdout, stderr, status = api.run(argv)
    for line in stdout.splitlines():
        for installed, source in prefixes.items():
            if line.startswith(installed):
                line = source + line[len(installed) :]
                break
        print(line)
    sys.stderr.write(stderr)
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
