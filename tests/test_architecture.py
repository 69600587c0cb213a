"""The import rule of docs/architecture.md, checked on the source with ``ast``.

Every ``.py`` file under fem/, mesh/, vehicle/, contact/ and railvti/ is parsed;
every ``import`` and ``from ... import`` in it (at module level, inside
functions, under ``if TYPE_CHECKING``) and every ``importlib.import_module``
with a literal name is resolved to an absolute module name (relative imports
against the file's package: fem/x.py is ``railvti.fem.x``) and checked against
:data:`RULES`. Names built at run time (``import_module(f"...")``) are not seen.

The self-tests run the same checker on small synthetic sources, one forbidden
import per rule, so that the rule test cannot pass by finding nothing.
"""

from __future__ import annotations

import ast
import tomllib
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PROJECT = "railvti"
#: folders of the repository and the package each installs as (pyproject.toml)
FOLDERS = {
    "fem": "railvti.fem",
    "mesh": "railvti.mesh",
    "vehicle": "railvti.vehicle",
    "contact": "railvti.contact",
    "railvti": "railvti",
}


@dataclass(frozen=True)
class Rule:
    """What the modules of ``scope`` may import of the project.

    With ``allow`` the rule is a white list (a room may always import itself);
    otherwise it is the black list ``deny``. Names match whole dotted
    components (``railvti.fem`` covers ``railvti.fem.hht``, not ``railvti.femx``).
    """

    text: str
    scope: tuple[str, ...]
    allow: tuple[str, ...] | None = None
    deny: tuple[str, ...] = ()
    exempt: tuple[str, ...] = ()
    exact: bool = False  # ``deny`` names match only themselves, not their submodules

    def applies_to(self, module: str) -> bool:
        return within(module, self.scope) and not within(module, self.exempt)

    def forbids(self, target: str) -> bool:
        if self.allow is not None:
            return not within(target, self.scope + self.allow)
        if self.exact:
            return target in self.deny
        return within(target, self.deny)


R = PROJECT + "."
#: the import rule of docs/architecture.md, as data (keep the two in step)
RULES: tuple[Rule, ...] = (
    Rule(
        "railvti.fem imports nothing of the project outside railvti.fem",
        scope=(R + "fem",),
        allow=(),
    ),
    Rule(
        "railvti.mesh may import railvti.fem and railvti.atomic only",
        scope=(R + "mesh",),
        allow=(R + "fem", R + "atomic"),
    ),
    Rule(
        "railvti.vehicle may import railvti.fem only (not contact, not mesh)",
        scope=(R + "vehicle",),
        allow=(R + "fem",),
    ),
    Rule(
        "railvti.contact may import railvti.fem only (not vehicle, not mesh)",
        scope=(R + "contact",),
        allow=(R + "fem",),
    ),
    Rule(
        "railvti.track may import railvti.fem and railvti.mesh only "
        "(not vehicle, contact, nor the application)",
        scope=(R + "track",),
        allow=(R + "fem", R + "mesh"),
    ),
    Rule(
        "railvti.errors and railvti.choices import nothing of the project",
        scope=(R + "errors", R + "choices"),
        allow=(),
    ),
    Rule(
        "railvti.interrupts, railvti.provenance, railvti.heap and railvti.atomic import "
        "nothing of the project (the CLI, the checkpoints, the driver and the mesh's "
        "files stand on them)",
        scope=(R + "interrupts", R + "provenance", R + "heap", R + "atomic"),
        allow=(),
    ),
    Rule(
        "railvti.checkpoint sits below the driver: it must not import railvti.model, "
        "analysis, sweep, sweep_report or cli",
        scope=(R + "checkpoint",),
        deny=(
            R + "model",
            R + "analysis",
            R + "sweep",
            R + "sweep_report",
            R + "cli",
        ),
    ),
    Rule(
        "railvti.signals and railvti.units import nothing of the project but railvti.errors",
        scope=(R + "signals", R + "units"),
        allow=(R + "errors",),
    ),
    Rule(
        "railvti.output formats data it is given: it must not import railvti.results, "
        "analysis, model, sweep, sweep_report or cli",
        scope=(R + "output",),
        deny=(
            R + "results",
            R + "analysis",
            R + "model",
            R + "sweep",
            R + "sweep_report",
            R + "cli",
        ),
    ),
    Rule(
        "railvti.results may import railvti.signals, railvti.output and railvti.errors only",
        scope=(R + "results",),
        allow=(R + "signals", R + "output", R + "errors"),
    ),
    Rule(
        "railvti.config, configio and presets sit below the model: they must not import "
        "railvti.results, output, model, analysis, sweep or cli",
        scope=(R + "config", R + "configio", R + "presets"),
        deny=(R + "results", R + "output", R + "model", R + "analysis", R + "sweep", R + "cli"),
    ),
    Rule(
        "railvti.model must not import railvti.analysis, paper_case, sweep, sweep_report or cli",
        scope=(R + "model",),
        deny=(
            R + "analysis",
            R + "paper_case",
            R + "sweep",
            R + "sweep_report",
            R + "cli",
        ),
    ),
    Rule(
        "railvti.analysis must not import railvti.paper_case, sweep, sweep_report or cli",
        scope=(R + "analysis",),
        deny=(R + "paper_case", R + "sweep", R + "sweep_report", R + "cli"),
    ),
    Rule(
        "railvti.paper_case sits below the sweep: it must not import "
        "railvti.sweep or railvti.sweep_report",
        scope=(R + "paper_case",),
        deny=(R + "sweep", R + "sweep_report"),
    ),
    Rule(
        "nothing imports railvti.cli but railvti.cli (and the console entry point)",
        scope=(PROJECT,),
        exempt=(R + "cli",),
        deny=(R + "cli",),
    ),
    Rule(
        "import from the defining module, not from the lazy root package railvti "
        "(its exports are for users and pull in the analyses)",
        scope=(PROJECT,),
        deny=(PROJECT,),
        exact=True,
    ),
)


def within(name: str, prefixes: tuple[str, ...]) -> bool:
    """``name`` is one of ``prefixes`` or a submodule of one."""
    return any(name == p or name.startswith(p + ".") for p in prefixes)


@dataclass(frozen=True)
class Import:
    """One imported module: ``importer`` (in file ``path``, line ``line``) imports ``target``."""

    path: str
    line: int
    importer: str
    target: str
    level: int = 0  # dots of a relative import (0: absolute)
    in_function: bool = False


class ImportProblem(Exception):
    """An import that cannot be resolved (relative beyond the top package)."""


def module_of(path: Path, folders: dict[str, str] = FOLDERS) -> tuple[str, bool]:
    """Absolute module name of a file of the repository, and whether it is a package."""
    rel = path.relative_to(ROOT)
    parts = [folders[rel.parts[0]], *rel.with_suffix("").parts[1:]]
    is_package = parts[-1] == "__init__"
    if is_package:
        parts.pop()
    return ".".join(parts), is_package


def _resolve(base: str, level: int, package: str, where: str) -> str:
    """The module ``from <level dots><base> import ...`` names in ``package``."""
    if level == 0:
        return base
    parts = package.split(".")
    if level - 1 >= len(parts):
        raise ImportProblem(
            f"{where}: relative import with {level} dots goes beyond the top package of {package}"
        )
    head = ".".join(parts[: len(parts) - (level - 1)])
    return f"{head}.{base}" if base else head


def imports_in(
    source: str,
    module: str,
    is_package: bool,
    path: str = "<string>",
    known: frozenset[str] = frozenset(),
) -> list[Import]:
    """Every module ``source`` (the text of ``module``) imports, resolved to absolute names.

    ``from X import a`` imports ``X.a`` when that is a module in ``known`` (or, for
    ``from . import a``, always), else ``X``.
    """
    package = module if is_package else module.rpartition(".")[0]
    tree = ast.parse(source, filename=path)
    out: list[Import] = []
    functions: set[int] = set()  # ids of nodes inside a function body
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
            functions.update(id(n) for n in ast.walk(node) if n is not node)

    def add(node, target, level=0):
        out.append(Import(path, node.lineno, module, target, level, id(node) in functions))

    for node in ast.walk(tree):
        where = f"{path}:{getattr(node, 'lineno', 0)}"
        if isinstance(node, ast.Import):
            for alias in node.names:
                add(node, alias.name)
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(node.module or "", node.level, package, where)
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                add(node, sub if (sub in known or not node.module) else base, node.level)
        elif (
            isinstance(node, ast.Call)
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, str)
            and (
                (isinstance(node.func, ast.Attribute) and node.func.attr == "import_module")
                or (
                    isinstance(node.func, ast.Name)
                    and node.func.id in ("import_module", "__import__")
                )
            )
            and not node.args[0].value.startswith(".")
        ):
            add(node, node.args[0].value)
    return sorted(out, key=lambda i: (i.line, i.target))


def violations(imports: list[Import], rules: tuple[Rule, ...] = RULES) -> list[str]:
    """One message per import that breaks a rule: file, line, importer, target, rule."""
    bare = tuple(f for f in FOLDERS if f != PROJECT)
    msgs = []
    for imp in imports:
        head = f"{imp.path}:{imp.line}: {imp.importer} imports {imp.target}"
        if imp.level == 0 and within(imp.target, bare):
            msgs.append(
                f"{head}: the folders install as railvti.*; import "
                f"railvti.{imp.target} (a bare name works only from the source tree)"
            )
            continue
        if not within(imp.target, (PROJECT,)):
            continue
        msgs += [
            f"{head}: breaks rule '{r.text}'"
            for r in rules
            if r.applies_to(imp.importer) and r.forbids(imp.target)
        ]
    return msgs


def source_files() -> list[Path]:
    return sorted(p for folder in FOLDERS for p in (ROOT / folder).rglob("*.py"))


def scan() -> tuple[list[Path], set[str], list[Import]]:
    """Files, module names and imports of the tree."""
    files = source_files()
    names = {p: module_of(p) for p in files}
    known = frozenset(name for name, _ in names.values())
    imports = []
    for p in files:
        name, is_package = names[p]
        imports += imports_in(
            p.read_text(encoding="utf-8"), name, is_package, str(p.relative_to(ROOT)), known
        )
    return files, set(known), imports


@pytest.fixture(scope="module")
def tree():
    return scan()


# ---------------------------------------------------------------------------- the tree
def test_tree_follows_the_import_rule(tree):
    _, _, imports = tree
    found = violations(imports)
    assert not found, "import rule broken (docs/architecture.md):\n" + "\n".join(found)


def test_scan_is_not_vacuous(tree):
    files, modules, imports = tree
    # 72 files when this test was written; a floor well below that still catches a scan of
    # the wrong folder or a glob that finds nothing
    assert len(files) >= 60
    own = [i for i in imports if within(i.target, (PROJECT,))]
    assert len(own) >= 250  # 364 project imports when written
    assert sum(i.in_function for i in own) >= 20  # 42 lazy ones (CLI, plots) are seen
    assert sum(i.level > 0 for i in own) >= 100  # 217 relative ones are resolved
    for folder, package in FOLDERS.items():
        assert any(m == package or m.startswith(package + ".") for m in modules), folder
    # every rule governs at least one real module, so a rename cannot switch one off
    for rule in RULES:
        assert any(rule.applies_to(m) for m in modules), rule.text


def test_every_project_import_names_a_module_of_the_tree(tree):
    """Resolution check: a wrongly resolved relative import would name no real module."""
    _, modules, imports = tree
    bad = [
        f"{i.path}:{i.line}: {i.importer} imports {i.target}"
        for i in imports
        if within(i.target, (PROJECT,)) and i.target not in modules
    ]
    assert not bad, "imports of modules that do not exist:\n" + "\n".join(bad)


def test_folders_and_entry_point_match_pyproject():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    package_dir = meta["tool"]["setuptools"]["package-dir"]
    assert {folder: pkg for pkg, folder in package_dir.items()} | {PROJECT: PROJECT} == FOLDERS
    scripts = meta["project"]["scripts"]
    assert scripts and all(within(v.partition(":")[0], (R + "cli",)) for v in scripts.values())


# ---------------------------------------------------------------------------- self-tests
def _check(source: str, module: str, is_package: bool = False, known=frozenset()):
    return violations(imports_in(source, module, is_package, "x.py", frozenset(known)))


def test_checker_reports_file_line_module_and_rule():
    src = (
        "import numpy\n"
        "from railvti.fem.dofs import DofMap\n"
        "from ..model import build_model\n"  # relative: railvti.model
        "def f():\n"
        "    import railvti.contact.hertz\n"  # inside a function
        "    from . import dofs\n"  # railvti.fem.dofs: allowed
    )
    found = _check(src, "railvti.fem.fake")
    assert len(found) == 2, found
    assert found[0].startswith("x.py:3: railvti.fem.fake imports railvti.model: breaks rule")
    assert "railvti.fem imports nothing of the project outside railvti.fem" in found[0]
    assert found[1].startswith("x.py:5: railvti.fem.fake imports railvti.contact.hertz")


@pytest.mark.parametrize(
    "module, source, rule",
    [
        (
            "railvti.fem.hht",
            "from railvti.mesh.grading import uniform_nodes",
            "railvti.fem imports",
        ),
        ("railvti.mesh.vtkio", "from railvti.track import rail", "railvti.mesh may"),
        ("railvti.vehicle.parts", "from railvti.contact.hertz import HertzLaw", "railvti.vehicle"),
        ("railvti.vehicle.parts", "import railvti.mesh.trackmesh", "railvti.vehicle"),
        ("railvti.contact.hertz", "from railvti.vehicle import params", "railvti.contact"),
        ("railvti.contact.hertz", "from ..mesh import grading", "railvti.contact"),
        ("railvti.track.rail", "from railvti.contact.hertz import HertzLaw", "railvti.track"),
        ("railvti.track.rail", "from railvti.config import RunConfig", "railvti.track"),
        ("railvti.track.parts", "from ..errors import ConfigError", "railvti.track"),
        ("railvti.errors", "from .units import KMH", "railvti.errors and railvti.choices"),
        ("railvti.choices", "from railvti.contact.irregularity import Preset", "railvti.choices"),
        ("railvti.signals", "from .results import Result", "railvti.signals and railvti.units"),
        (
            "railvti.interrupts",
            "from .errors import ConfigError",
            "railvti.interrupts, railvti.provenance",
        ),
        (
            "railvti.provenance",
            "from .config import RunConfig",
            "railvti.interrupts, railvti.provenance",
        ),
        ("railvti.checkpoint", "from .model import build_model", "railvti.checkpoint sits"),
        ("railvti.checkpoint", "from .analysis import transient", "railvti.checkpoint sits"),
        ("railvti.output.plots", "def f():\n    from ..results import Quantity", "railvti.output"),
        ("railvti.output.tables", "from railvti.analysis import static", "railvti.output"),
        ("railvti.results", "from .model import Probes", "railvti.results may"),
        ("railvti.results", "from .config import RunConfig", "railvti.results may"),
        ("railvti.config", "from .model import build_model", "railvti.config, configio"),
        ("railvti.model", "from .analysis.transient import simulate", "railvti.model must not"),
        ("railvti.model", "from . import sweep", "railvti.model must not"),
        ("railvti.analysis.static", "from ..sweep import run_sweep", "railvti.analysis must"),
        ("railvti.paper_case", "from .sweep import run_sweep", "railvti.paper_case sits"),
        ("railvti.sweep.store", "from railvti.cli import main", "nothing imports railvti.cli"),
        ("railvti.mesh.vtkio", "from railvti.errors import ConfigError", "railvti.mesh may"),
        ("railvti.atomic", "from .errors import ConfigError", "railvti.atomic import"),
        (
            "railvti.analysis.transient",
            "import importlib\nimportlib.import_module('railvti.cli')",
            "nothing imports railvti.cli",
        ),
        ("railvti.model", "from railvti import run", "lazy root package"),
        ("railvti.results", "import fem.dofs", "install as railvti.*"),
    ],
)
def test_checker_catches_each_rule(module, source, rule):
    known = {
        "railvti.track.rail",
        "railvti.vehicle.params",
        "railvti.mesh.grading",
        "railvti.analysis.static",
        "railvti.sweep",
    }
    found = _check(source, module, known=known)
    # the reason follows "<file>:<line>: <importer> imports <target>: "
    assert any(rule in f.split(": ", 2)[2] for f in found), found


@pytest.mark.parametrize(
    "module, is_package, source",
    [
        ("railvti.fem.elements", True, "from .hex8 import hex8_matrices\nfrom ..errors import E"),
        ("railvti.mesh.trackmesh", False, "from railvti.fem.elements.hex8 import x"),
        (
            "railvti.track.track3d",
            False,
            "from railvti.mesh.trackmesh import TrackMesh3D\nfrom .parts import Track",
        ),
        ("railvti.signals", False, "from .errors import ConfigError"),
        (
            "railvti.output.plots",
            False,
            "from ..signals import low_pass\nfrom railvti.mesh.vtkio import write_vtu",
        ),
        ("railvti.results", False, "from .output.tables import write_json"),
        ("railvti.model", False, "from .results import Channel\nfrom railvti.track.parts import T"),
        ("railvti.analysis.transient", False, "from ..model import build_model"),
        ("railvti.sweep.run", False, "from ..analysis.transient import run"),
        ("railvti.mesh.vtkio", False, "from railvti.atomic import atomic_file"),
        (
            "railvti.cli.run",
            False,
            "from ._common import x\nfrom railvti.cli import main\nfrom .. import sweep",
        ),
        ("railvti", True, "from .analysis.transient import run"),
    ],
)
def test_checker_accepts_allowed_imports(module, is_package, source):
    assert _check(source, module, is_package, known={"railvti.sweep"}) == []


@pytest.mark.parametrize(
    "module, is_package, source, target",
    [
        ("railvti.fem.hht", False, "from .solvers import factorize", "railvti.fem.solvers"),
        ("railvti.fem", True, "from .dofs import DofMap", "railvti.fem.dofs"),
        (
            "railvti.fem.elements.hex8",
            False,
            "from ..quadrature import hex_gauss",
            "railvti.fem.quadrature",
        ),
        ("railvti.track.parts", False, "from . import rail", "railvti.track.rail"),
        (
            "railvti.cli.run",
            False,
            "from ..analysis.transient import run",
            "railvti.analysis.transient",
        ),
        (
            "railvti.analysis.static",
            False,
            "from railvti.fem import solvers",
            "railvti.fem.solvers",
        ),
        ("railvti.analysis.static", False, "from railvti.fem import hht as h", "railvti.fem"),
    ],
)
def test_relative_imports_resolve_against_the_package(module, is_package, source, target):
    known = {"railvti.fem.solvers"}  # `from railvti.fem import hht` then stays railvti.fem
    (imp,) = imports_in(source, module, is_package, known=frozenset(known))
    assert imp.target == target


def test_relative_import_beyond_the_top_is_an_error():
    with pytest.raises(ImportProblem, match="beyond the top package"):
        imports_in("from ... import x", "railvti.analysis.transient", False)
