"""The orchestrator's shape: imports that point down the layers only, no function longer than
80 lines, and every table that Python keeps a copy of equal to the Fortran one."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from pysph_edu import _fortran, kernels
from pysph_edu._fortran import fortran_tables

PACKAGE = Path(__file__).resolve().parent.parent / "pysph_edu"

LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("the compiled facade (f2py)", ("_core",)),
    ("the Fortran handle and its tables", ("_fortran",)),
    ("the errors and the one table of exit statuses", ("errors",)),
    ("names that become paths, files kept inside their folder, the run lock", ("paths",)),
    ("progress bars and stage clocks; files", ("progress", "output")),
    ("kernels and the neighbour search", ("kernels", "search")),
    ("the case schema and its rules", ("case",)),
    ("references and comparisons", ("reference",)),
    ("the time integrators", ("integrators",)),
    ("the problems' physics: set-up, one step, the checks", ("heat", "fluid")),
    ("the run driver", ("driver",)),
    ("explain: the equations read from the Fortran", ("explain",)),
    ("figures of one run", ("plotting",)),
    ("a saved run read back and drawn", ("results",)),
    ("sweeps: variants of a case on processes or Dask", ("sweep",)),
    ("the plate's studies, sweeps with their own tables", ("study",)),
    ("a case carried over to a research code", ("export",)),
    ("what a run prints", ("report",)),
    ("the paper's figure book", ("figures",)),
    ("the command line", ("cli",)),
    ("the command's light entry point", ("_launch",)),
    ("the package", ("__init__", "__main__")),
)
"""docs/architecture.md shows the same layers. A module imports from lower layers only."""

EXCEPTIONS = {("case", "driver")}
"""The one import that points up, inside ``Case.run``: a case runs itself (README's API)."""

LAYER_OF = {module: k for k, (_, modules) in enumerate(LAYERS) for module in modules}


def _imports(path: Path) -> set[str]:
    """The package modules a file imports, at module level and inside functions."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                found.add(node.module.split(".")[0])
            else:  # from . import name: a module, or the package itself
                found |= {a.name if a.name in LAYER_OF else "__init__" for a in node.names}
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("pysph_edu"):
            parts = node.module.split(".")
            found.add(parts[1] if len(parts) > 1 else "__init__")
        elif isinstance(node, ast.Import):
            found |= {a.name.split(".")[1] for a in node.names
                      if a.name.startswith("pysph_edu.")}
    return found


def test_every_module_has_a_layer() -> None:
    modules = {p.stem for p in PACKAGE.glob("*.py")} | {"_core"}
    assert modules == set(LAYER_OF), modules ^ set(LAYER_OF)


@pytest.mark.parametrize("path", sorted(PACKAGE.glob("*.py")), ids=lambda p: p.stem)
def test_imports_point_down(path: Path) -> None:
    here = LAYER_OF[path.stem]
    upward = sorted(m for m in _imports(path) - {path.stem}
                    if LAYER_OF[m] >= here and (path.stem, m) not in EXCEPTIONS)
    assert not upward, f"{path.stem} (layer {here}) imports {upward} from its layer or above"


def test_the_walk_sees_imports_inside_functions(tmp_path: Path) -> None:
    probe = tmp_path / "probe.py"
    probe.write_text("def f():\n    from .cli import main\n    from . import plotting\n")
    assert _imports(probe) == {"cli", "plotting"}


def test_no_function_is_longer_than_80_lines() -> None:
    long = []
    for path in sorted(PACKAGE.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = node.end_lineno - node.lineno + 1
                if length > 80:
                    long.append(f"{path.stem}.{node.name}: {length} lines")
    assert not long, long


def test_python_tables_are_the_fortran_ones() -> None:
    tables = fortran_tables()
    assert sorted(_fortran.KERNEL_IDS.values()) == tables["kernel_ids"]
    assert kernels.KERNEL_IDS is _fortran.KERNEL_IDS  # one table, imported where it is used
    for name, ident in _fortran.KERNEL_IDS.items():
        assert kernels.support_factor(name) == tables["supports"][ident - 1]
    assert [_fortran.STATUS_OK, _fortran.STATUS_OVERFLOW, _fortran.STATUS_BAD_ARGUMENT,
            _fortran.STATUS_NO_MEMORY] == tables["statuses"]
    assert tables["supports"] == [1, 2, 2, 3, 2]  # Lucy h, the splines and Wendland 2h, Morris 3h


def test_particle_kinds_are_stated_once() -> None:
    for path in PACKAGE.glob("*.py"):
        if path.stem == "_fortran":
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.Assign) and isinstance(node.value, ast.Constant):
                names = [t.id for t in node.targets if isinstance(t, ast.Name)]
                assert not any(n.startswith("KIND_") for n in names), (path.stem, names)
