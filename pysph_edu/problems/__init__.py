"""The problems, and the registry that finds a case file's problem.

A case file names its problem in ``[case] problem``: a bundled one
(:data:`BUNDLED`: every module of this package that defines ``PROBLEM``), or a class in
a Python file beside the case file, ``problem = "rod.py:HeatedRod"``, loaded
without installing anything (``examples/custom_problem/``). Either way the
problem is an object that satisfies :class:`~pysph_edu.problems.base.Problem`;
:func:`load_case` builds the case against its schema and keeps the problem in
``case.problem``, which is all that the driver, the command line, sweeps,
studies, export and the figures use.
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import importlib
import importlib.util
import pkgutil
import sys
import tomllib
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from ..case import SECTION_NAMES, Case, CaseError, build_case, needs, old_spelling, set_overrides
from ..case_files import resolve_case_path, schema_rows
from ..paths import is_safe_name, shown
from .base import Problem, Report, Run, RunBase

__all__ = ["BUNDLED", "Problem", "Report", "Run", "RunBase", "by_section", "case_from_dict",
           "default_problem", "examples", "find_problem", "load_case", "public_names",
           "schema_markdown"]



class _Bundled(Mapping[str, Problem]):
    """The problems shipped with the package, by name: every module of this package that
    defines ``PROBLEM``, found the first time the registry is read (not when the package is
    imported, so that a problem's module may import what imports the protocol), so that a
    new problem is its module alone."""

    def __init__(self) -> None:
        self._found: dict[str, Problem] | None = None

    def _problems(self) -> dict[str, Problem]:
        if self._found is None:
            found: dict[str, Problem] = {}
            for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
                module = importlib.import_module(f"{__name__}.{info.name}")
                problem = getattr(module, "PROBLEM", None)
                if problem is not None:
                    found[problem.name] = problem
            self._found = found
        return self._found

    def __getitem__(self, name: str) -> Problem:
        return self._problems()[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._problems())

    def __len__(self) -> int:
        return len(self._problems())

    def __contains__(self, name: object) -> bool:
        return name in self._problems()


BUNDLED: Mapping[str, Problem] = _Bundled()
"""The problems shipped with the package, by the name a case file gives them."""



def default_problem() -> str:
    """The problem of a case file that names none: the bundled problem that says it is
    (``default = True``; the paper's first case)."""
    chosen = [name for name, problem in BUNDLED.items() if getattr(problem, "default", False)]
    if len(chosen) != 1:
        raise LookupError(f"one bundled problem says default = True, not {len(chosen)}")
    return chosen[0]


def by_section() -> list[Problem]:
    """The bundled problems in the order of the paper's sections (their first demo run's;
    a problem without a demo run comes last)."""
    def section(problem: Problem) -> str:
        demo = getattr(problem, "demo", ())
        return demo[0].section if demo else "~"
    return sorted(BUNDLED.values(), key=section)


def examples(command: str) -> list[str]:
    """The example lines of ``command``'s help (``""``: the command's own help) that the
    bundled problems give (``examples``), in the order of the paper's sections: the help
    names no case of its own."""
    return [line for problem in by_section()
            for line in getattr(problem, "examples", {}).get(command, ())]


def __getattr__(name: str) -> Any:
    """A name a bundled problem gives the package (:func:`public_names`): a class, so
    CamelCase; any other name missing here is missing (a submodule not yet imported among
    them: the import system asks for it first)."""
    if name[:1].isupper():
        found = public_names()
        if name in found:
            return found[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def public_names() -> dict[str, Any]:
    """The objects the bundled problems give the package's namespace (``public``:
    ``pysph_edu.HeatResult``), by name."""
    return {name: obj for problem in BUNDLED.values()
            for name, obj in getattr(problem, "public", {}).items()}

_LOADED: dict[tuple[Path, str], Problem] = {}


def find_problem(name: Any, where: Path, source: str) -> Problem:
    """The problem a case file names: a bundled one, or ``file.py:Class`` with the file
    beside the case file (``where`` is its folder). One line for anything else.

    A problem file runs its code when it is loaded, as any Python file does; so it is
    loaded only when it lies in the case file's own folder: a plain file name (no ``/``, no
    ``..``, not hidden), and, on the real path, no link out of that folder. Anything else
    is refused before the file is read."""
    if isinstance(name, str) and name in BUNDLED:
        return BUNDLED[name]
    if not isinstance(name, str) or ":" not in name or not name.split(":")[0].endswith(".py"):
        near = difflib.get_close_matches(str(name), list(BUNDLED), n=1)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        raise CaseError(f"{source}: case.problem = {shown(repr(name))}: not a problem{hint}; "
                        f"allowed: {', '.join(BUNDLED)}, or file.py:Class beside the case file")
    file_name, class_name = name.rsplit(":", 1)
    where_said = f"{source}: case.problem = {shown(repr(name))}"
    if not is_safe_name(file_name) or not class_name.isidentifier():
        raise CaseError(f"{where_said}: a problem file is named by its file name alone, "
                        "beside the case file (no folder, no '..', no hidden file), then "
                        "':' and the class: file.py:Class")
    folder = where.resolve()
    path = folder / file_name
    if not path.is_file():
        raise CaseError(f"{where_said}: no file {file_name} beside the case file")
    real = path.resolve()
    if real.parent != folder or not real.is_file():
        raise CaseError(f"{where_said}: {file_name} is a link out of the case file's folder; "
                        "a problem file lies beside its case file (copy it there)")
    key = (real, class_name)
    if key not in _LOADED:
        _LOADED[key] = _load_user_problem(real, class_name, source)
    return _LOADED[key]


def user_problem_files() -> set[Path]:
    """The problem files this process loaded (an error raised inside one is the file's,
    and is said so with its file and line)."""
    return {path for path, _ in _LOADED}


def _load_user_problem(path: Path, class_name: str, source: str) -> Problem:
    """A problem class from a Python file, instantiated and checked against the protocol."""
    where = f"{source}: case.problem = '{path.name}:{class_name}'"
    if not path.is_file():
        raise CaseError(f"{where}: no file {path.name} beside the case file")
    module_name = f"pysph_edu_user_{path.stem}_{hashlib.sha1(str(path).encode()).hexdigest()[:8]}"
    spec = importlib.util.spec_from_file_location(module_name, path)
    if spec is None or spec.loader is None:
        raise CaseError(f"{where}: {path.name} is not a Python file")
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module  # dataclasses look their module up while it loads
    try:
        spec.loader.exec_module(module)
    except Exception as err:  # the student's file: say what broke, in one line
        del sys.modules[module_name]
        raise CaseError(f"{where}: {path.name} fails to load: {type(err).__name__}: "
                        f"{err}") from None
    cls = getattr(module, class_name, None)
    if not isinstance(cls, type):
        found = sorted(n for n, v in vars(module).items() if isinstance(v, type)
                       and v.__module__ == module_name)
        raise CaseError(f"{where}: {path.name} has no class {class_name}; its classes: "
                        f"{', '.join(found) or 'none'}")
    try:
        problem = cls()
    except Exception as err:
        raise CaseError(f"{where}: {class_name}() fails: {type(err).__name__}: {err}") from None
    _check_protocol(problem, where)
    return problem


def _check_protocol(problem: Any, where: str) -> None:
    """One line naming what a user's problem lacks of :class:`Problem`."""
    wanted = [n for n in ("name", "paper_figure", "sections", "check", "short", "start",
                          "rebuild", "figures", "compare_figure", "report")
              if not hasattr(problem, n)]
    if wanted:
        raise CaseError(f"{where}: not a Problem (pysph_edu.problems.base): it has no "
                        f"{', '.join(wanted)}")
    sections = problem.sections
    if not isinstance(sections, Mapping) or tuple(sections) != SECTION_NAMES or not all(
            dataclasses.is_dataclass(c) for c in sections.values()):
        raise CaseError(f"{where}: its sections must be the dataclasses of "
                        f"{', '.join(SECTION_NAMES)}, in that order")


def _named_problem(data: Mapping[str, Any], folder: Path, source: str) -> Problem:
    """The problem of a case file's data, a file of it looked for in ``folder`` (the case
    file's own)."""
    info = data.get("case", {})
    name = info.get("problem", default_problem()) if isinstance(info, Mapping) else None
    return find_problem(name, folder, source)


def load_case(name_or_path: str | Path, overrides: Mapping[str, Any] | None = None) -> Case:
    """Load, override and validate a case.

    Parameters
    ----------
    name_or_path : str or Path
        A TOML file, or the name of a bundled case (``pysph-edu list``).
    overrides : mapping, optional
        Keys (bare or ``section.key``) and values that replace the file's.

    Raises
    ------
    CaseError
        With a message naming the file, the key, the value and what is allowed.
    """
    path = resolve_case_path(name_or_path)
    source = str(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as err:
        raise CaseError(f"{source}: not valid TOML: {err}") from None
    except UnicodeDecodeError:
        raise CaseError(f"{source}: not a text file") from None
    except RecursionError:
        raise CaseError(f"{source}: not a case file: tables or arrays nested too deep") from None
    if not data:
        raise CaseError(needs(source))
    problem = _named_problem(data, path.parent, source)
    given = set_overrides(data, overrides or {}, source, problem,
                          lambda key, value: f"--set {key}={value!r}")
    return build_case(data, source, problem, given)


Case.load = staticmethod(old_spelling(load_case, "pysph_edu.Case.load(...)",
                                     "pysph_edu.load_case(...)"))  # README's API before 0.1


def case_from_dict(data: Mapping[str, Any], source: str,
                   case_file: str | Path | None = None, again: str = "") -> Case:
    """A case from nested plain data, as :meth:`Case.as_dict` gives it (a run's
    ``summary.json`` keeps it as ``resolved_case``), validated as a file would be.

    A run folder is data: reading it never imports code. A bundled problem is found by its
    name; a problem in a file only through ``case_file``, a case file that the user names
    again (``pysph-edu figures DIR --case CASE.toml``, ``pysph_edu.load(DIR, case=...)``),
    whose problem must be the one the data names; ``again`` is the command that does so,
    for the message that asks for it."""
    info = data.get("case", {})
    name = info.get("problem", default_problem()) if isinstance(info, Mapping) else None
    if isinstance(name, str) and name in BUNDLED:
        return build_case(data, source, BUNDLED[name])
    if case_file is None:
        again = again or "pysph-edu figures DIR --case CASE.toml, or pysph_edu.load(DIR, " \
            "case=CASE.toml)"
        raise CaseError(f"{source}: the run's problem {shown(repr(name))} is code in a file, "
                        f"and reading a run folder never imports code: name its case file "
                        f"again ({again})")
    named = load_case(Path(case_file))
    if named.case.problem != name:
        raise CaseError(f"{shown(named.source)}: its problem is {named.case.problem!r}, the "
                        f"run's ({source}) is {shown(repr(name))}: not the case file of that "
                        "run")
    return build_case(data, source, named.problem)


def schema_markdown() -> str:
    """The documentation of every case key, as ``docs/case_keys.md`` holds it."""
    lines = ["# Case keys", "",
             "Generated by `pysph-edu keys --markdown` from the schema of each problem in",
             "`pysph_edu/problems/`; a test checks that this file is what the command prints.",
             ""]
    for problem in BUNDLED.values():
        lines += [f"## {type(problem).__doc__.splitlines()[0]} (`problem = \"{problem.name}\"`)",
                  "", "| key | type | unit | default | allowed | meaning |",
                  "|---|---|---|---|---|---|"]
        for key, ftype, unit, default, allowed, doc in schema_rows(problem):
            shown = default if default.startswith("(") else f"`{default}`"
            lines.append(f"| `{key}` | {ftype} | {unit} | {shown} | {allowed} | {doc} |")
        if getattr(problem, "probes", False):
            lines.append("| `[[probes]]` | tables | m | (none) | name, x, y; `from` = "
                         "`\"fluid\"` (the default) or `\"wall\"`; at most 16 | pressure "
                         "probes: each point's pressure recorded as `probe_<name>`, from the "
                         "fluid by Eq. (4) normalised (Shepard) or from the type II wall "
                         "particle nearest the point |")
        lines.append("")
    return "\n".join(lines)
