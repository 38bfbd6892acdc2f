"""The engine's data flows one way: no module of kcengine imports a module of a later stage.

Stages, in order (docs/engine.md): the shared vocabulary (errors, the variable and channel tables,
the vehicle file), ``spec`` (workbook rows -> validated tests), ``plan`` (schedules), ``results``
(the result type, which the rig returns, and its file formats), ``run`` (the rig and its FMI I/O),
``analysis`` (metrics, compliance matrix), then the command line. Within ``results`` the result class
comes before the formats: writers take a result, readers build one, the class imports neither.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "kcengine"

# Rank of each module or subpackage (dotted, relative to kcengine); a module may import only ranks <=
# its own. Modules not listed take the rank of their longest listed prefix.
RANKS: dict[str, int] = {
    "errors": 0,
    "interrupts": 0,  # Ctrl-C and SIGTERM noted and raised again between tests (no imports of kcengine)
    "paths": 1,
    "measurement_sampling": 1,  # the sampling options of a measurement file (CLI parser, no numpy)
    "variables": 1,
    "channels": 1,
    "native": 1,
    "vehicle": 2,
    "spec": 3,
    "plan": 4,
    "results": 5,
    "results.result": 5,
    "results.formats": 6,
    "results.files": 7,
    "fmi_io": 8,
    "run": 8,
    "analysis": 9,
    "design": 10,  # design parameters, variants, DOE: uses analysis, run, vehicle
    "design.command": 12,  # kcrig doe / tune: the DOE sheet's round trip is the write-back's
    "correlation": 10,  # measurement import and comparison with the simulation: uses analysis, results, spec
    "progress": 10,
    "report": 11,  # the printed report: uses analysis, correlation, results, spec
    "view": 11,  # the car on the rig (picture, animation): uses results, paths
    "writeback": 11,
    "excel": 12,
    "addin": 12,
    "cli": 13,
    "__main__": 13,
    "__init__": 14,
}


# The one exception, by design: the result's save_*/read_* methods (the operator scripts' API,
# ``result.save_xml(path)``) call the formats, inside the methods; the formats never import the class
# at module level (their readers take it as an argument or import it when called).
RESULT_FILE_METHODS = {("results.result", target) for target in (
    "results.files", "results.formats.common", "results.formats.csv", "results.formats.mat",
    "results.formats.mdf", "results.formats.xml")}


def _rank(module: str) -> int:
    parts = module.split(".")
    for n in range(len(parts), 0, -1):
        key = ".".join(parts[:n])
        if key in RANKS:
            return RANKS[key]
    raise AssertionError(f"kcengine.{module} has no stage in RANKS; give it one")


def _modules() -> list[tuple[str, Path]]:
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__" and len(parts) > 1:
            parts = parts[:-1]
        out.append((".".join(parts), path))
    return out


def _imports(module: str, path: Path) -> list[tuple[int, str]]:
    """(line, imported kcengine module relative to kcengine) of every import, also the lazy ones."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_package = path.name == "__init__.py"
    package = module.split(".") if is_package else module.split(".")[:-1]
    if module == "__init__":
        package = []
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("kcengine."):
                    found.append((node.lineno, alias.name.removeprefix("kcengine.")))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)] if node.level > 1 else list(package)
                target = ".".join([*base, *(node.module.split(".") if node.module else [])])
            elif node.module and (node.module == "kcengine" or node.module.startswith("kcengine.")):
                target = node.module.removeprefix("kcengine").lstrip(".")
            else:
                continue
            for alias in node.names:
                # "from . import native" or "from .results import files": the name may be a module
                full = f"{target}.{alias.name}" if target else alias.name
                found.append((node.lineno, full if _is_module(full) else target))
    return sorted({(line, name) for line, name in found if name})


def _is_module(dotted: str) -> bool:
    path = PACKAGE.joinpath(*dotted.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def test_every_module_has_a_stage():
    for module, _ in _modules():
        _rank(module)


@pytest.mark.parametrize("module,path", _modules(), ids=[m for m, _ in _modules()])
def test_no_module_imports_a_later_stage(module, path):
    own = _rank(module)
    upward = [
        f"line {line}: kcengine.{target} (stage {_rank(target)})"
        for line, target in _imports(module, path)
        if _rank(target) > own and (module, target) not in RESULT_FILE_METHODS
    ]
    assert upward == [], f"kcengine.{module} (stage {own}) imports a later stage: {upward}"


def test_the_checker_sees_an_upward_import(tmp_path):
    """The parser above finds relative, lazy and absolute imports (else the test could not fail)."""
    src = tmp_path / "mod.py"
    src.write_text(
        "from ..analysis.metrics import x\n"
        "def f():\n    from kcengine.run import rig\n"
        "from .. import cli\n",
        encoding="utf-8",
    )
    found = [name for _, name in _imports("plan.mod", src)]
    assert found == ["analysis.metrics", "run.rig", "cli"]
    assert all(_rank(n) > _rank("plan.mod") for n in found)


def test_the_result_calls_its_formats_only_inside_its_methods():
    """The exception above stays an exception: no module-level import of a format in the result."""
    tree = ast.parse((PACKAGE / "results" / "result.py").read_text(encoding="utf-8"))
    top = [node for node in tree.body if isinstance(node, (ast.Import, ast.ImportFrom))]
    assert all("files" not in (n.module or "") and "formats" not in (n.module or "") for n in top
               if isinstance(n, ast.ImportFrom))
