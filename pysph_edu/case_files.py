"""Where a case comes from: the bundled case files, a case named by a path or a bare name
(:func:`resolve_case_path`, and the words that say which it took), the ``--set`` values of
the command line, and the schema's rows for ``pysph-edu keys``. The schema itself is
:mod:`pysph_edu.case`.
"""

from __future__ import annotations

import difflib
import os
import tomllib
from collections.abc import Iterable
from dataclasses import fields
from importlib import resources
from pathlib import Path
from typing import Any

from .case import Case
from .errors import CaseError
from .paths import shown


def bundled_cases() -> dict[str, Path]:
    """Names and paths of the cases shipped with the package."""
    found: dict[str, Path] = {}
    for root in _case_dirs():
        for path in sorted(root.glob("*.toml")):
            found.setdefault(path.stem, path)
    return found


def _case_dirs() -> list[Path]:
    """Where bundled cases live: the installed package, then a source checkout."""
    dirs = [Path(str(resources.files("pysph_edu") / "cases"))]
    dirs.append(Path(__file__).resolve().parent.parent / "cases")
    return [d for d in dirs if d.is_dir()]


def names_a_file(name_or_path: str | Path) -> bool:
    """Whether a case is named as a file: a path (it holds a folder separator, or it is a
    :class:`~pathlib.Path`) or a name ending in ``.toml``. Anything else is a bare name, which
    is a bundled case and never a file in the current folder."""
    text = str(name_or_path)
    return isinstance(name_or_path, Path) or "/" in text or os.sep in text or \
        text.endswith(".toml")


def resolve_case_path(name_or_path: str | Path) -> Path:
    """A case given as the path of a TOML file (``./my_case.toml``, ``cases/x.toml``, any
    name ending in ``.toml``) or as the bare name of a bundled case (``pysph-edu list``). A bare
    name is looked up among the bundled cases only: a file or folder of that name in the
    current folder is never taken for it."""
    if names_a_file(name_or_path):
        path = Path(name_or_path)
        if not path.is_file():
            what = "a folder, not a case file" if path.is_dir() else "no such case file"
            raise CaseError(f"{shown(path)}: {what}")
        return path
    name = str(name_or_path)
    cases = bundled_cases()
    if name in cases:
        return cases[name]
    near = difflib.get_close_matches(name, list(cases), n=1)
    hint = f"; did you mean {near[0]!r}?" if near else ""
    here = ""
    if Path(name).is_file():
        here = (f"; the file {name!r} here is not taken for a case name: name a case file by "
                f"its path, ./{name}")
    raise CaseError(f"no case named {name!r}{hint}{here}; bundled cases (a bare name is one "
                    "of them, a case file is named by its path): " + ", ".join(cases))


def case_origin(case: Case) -> str:
    """Which case a run took, in words: ``the bundled case my_case`` or ``the case file
    ./mine.toml`` (a bare name is always a bundled case; a file is named by its path)."""
    source = Path(case.source)
    bundled = bundled_cases()
    if source.is_file() and any(source.resolve() == p.resolve() for p in bundled.values()):
        return f"the bundled case {source.stem}"
    return f"the case file {shown(case.source)}"


def case_file_path(case: Case) -> str:
    """The case file of a run as ``summary.json`` records it: an absolute path, so that a
    command naming it again works from any folder (the case's source, when not a file)."""
    source = Path(case.source)
    return str(source.absolute()) if source.is_file() else case.source


def parse_override(text: str) -> tuple[str, Any]:
    """``key=value`` from the command line; the value is read as TOML, else as a string."""
    if "=" not in text:
        raise CaseError(f"--set {text!r}: expected key=value")
    key, raw = (part.strip() for part in text.split("=", 1))
    if not key:
        raise CaseError(f"--set {text!r}: the key is empty")
    if any(c in key for c in "\n\r\x1b") or not key.isprintable():
        raise CaseError(f"--set {text!r}: the key has control characters")
    if "\n" in raw or "\r" in raw:  # one value, never a TOML document of several keys
        raise CaseError(f"--set {key}: the value spans several lines; give one value")
    try:
        parsed = tomllib.loads(f"v = {raw}")
        value = parsed["v"] if list(parsed) == ["v"] else raw
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value



def parse_overrides(pairs: Iterable[str]) -> dict[str, Any]:
    """Every ``--set key=value`` of a command line (:func:`parse_override`), the same key
    given twice refused (the second spelling of one key, ``t_end`` and ``numerics.t_end``,
    is refused when the case resolves them: :func:`set_overrides`)."""
    out: dict[str, Any] = {}
    for text in pairs:
        key, value = parse_override(text)
        if key in out:
            raise CaseError(f"--set {shown(key)} is given twice; give it once")
        out[key] = value
    return out


def _shown_default(problem: Any, section: str, f: Any) -> tuple[str, str]:
    """The default and the allowed values of a key as the tables show them, per problem."""
    meta = f.metadata
    allowed = meta["allowed"] or (", ".join(meta["choices"]) if meta["choices"] else "any")
    if section == "case" and f.name == "name":
        return "(required)", "a name for the outputs"
    if meta.get("fixed"):
        return repr(f.default), f"fixed: {meta['fixed']}"
    if section == "case" and f.name == "problem":
        return "(required)", repr(problem.name)
    return repr(f.default), allowed


def schema_rows(problem: Any) -> list[tuple[str, str, str, str, str, str]]:
    """(key, type, unit, default, allowed, meaning) for every key of a problem's schema."""
    rows = []
    for section, cls in problem.sections.items():
        for f in fields(cls):
            meta = f.metadata
            default, allowed = _shown_default(problem, section, f)
            ftype = f.type if isinstance(f.type, str) else f.type.__name__
            rows.append((f"{section}.{f.name}", ftype, meta["unit"], default, allowed,
                         meta["doc"]))
    return rows
