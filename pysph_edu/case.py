"""Cases as data: a TOML file per case, loaded into frozen dataclasses.

Every key has a type, a unit, an allowed range and a one-line meaning, given
once in a dataclass field made by :func:`spec` (the schema). Each problem
(:mod:`pysph_edu.problems`) declares its own sections with it; this module
knows no problem. Building a case rejects unknown keys (with the nearest known
key), wrong types and out-of-range values, naming the file, the key, the value
and what is allowed, before any Fortran runs.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from typing import Any

from .errors import CaseError
from .kernels import KERNEL_ALIASES, kernel_name
from .paths import NAME_RULE, is_safe_name, shown

FLOWCHART_ROUTINES: tuple[str, ...] = (
    "initial_conditions",
    "boundary_conditions",
    "neighbour_search",
    "pressure",
    "kernel_definition",
    "mass_conservation",
    "surface_forces",
    "external_forces",
    "energy_equation",
    "momentum_equation",
    "time_integration",
    "output",
    "accuracy",
)
"""The 13 routines of the paper's flowchart (Fig. 8), in its order."""


def spec(default: Any, unit: str, doc: str, check: Callable[[Any], bool] | None = None,
         allowed: str = "", choices: tuple[str, ...] = (), fixed: str = "") -> Any:
    """A schema entry: default value plus unit, meaning and allowed values. ``fixed`` (for a
    [routines] flag) says why the flag is not a switch for the problem: it keeps its default."""
    meta = {"unit": unit, "doc": doc, "check": check, "allowed": allowed, "choices": choices,
            "fixed": fixed}
    return field(default=default, metadata=meta)


def positive(v: float) -> bool:
    return v > 0


def length(v: float) -> bool:
    """A length in metres that squares and sums without overflow or underflow."""
    return 1e-6 <= v <= 1e6


def non_negative(v: float) -> bool:
    return v >= 0


def temperature(v: float) -> bool:
    """A temperature in degC: from absolute zero to a million degrees, so that sums and
    squares of temperatures stay finite."""
    return -273.15 <= v <= 1e6


TEMPERATURE_RANGE = "-273.15 to 1e6"

FLOAT_MOST = 1e12
"""No float key may be larger than this in magnitude: products of a few keys stay finite."""

FIGURE_TIMES_MOST = 16
"""The most snapshots Fig. 12 / Fig. 14 draw (output.figure_times), one panel each."""


def _safe_name(v: str) -> bool:
    return is_safe_name(v)


def _problem_name(v: str) -> bool:
    """A bundled problem's name, or ``file.py:Class`` beside the case file (empty: the
    problem found for a case file that names none)."""
    return v.isprintable() and len(v) <= 200



@dataclass(frozen=True)
class CaseInfo:
    name: str = spec("case", "", "name of the case, used in outputs", _safe_name,
                     NAME_RULE)
    problem: str = spec("", "", "which physics the case solves: a bundled problem, or "
                        "file.py:Class beside the case file (omitted: the paper's first "
                        "problem, the heat plate's)", _problem_name,
                        "a bundled problem (pysph-edu keys), or file.py:Class")
    description: str = spec("", "", "one line shown by `pysph-edu list`",
                            lambda v: v.isprintable() and len(v) <= 500,
                            "one line of printable text, up to 500 characters")


OUTPUT_FORMATS = ("npz", "vtk", "both")
"""The snapshot formats every problem writes (output.format)."""

SECTION_NAMES = ("case", "geometry", "physics", "numerics", "output", "routines")
"""The sections of every case, in a case file's order; a problem gives a dataclass for each."""

PROBES_MOST = 16
"""The most pressure probes a case may name (``[[probes]]``)."""

PROBE_SOURCES = ("fluid", "wall")
"""Where a probe's pressure comes from: interpolated from the fluid (Shepard-normalised,
Eq. 4) or from the type II wall particle nearest it (its pressure, Adami et al.'s)."""


@dataclass(frozen=True)
class Probe:
    """A point whose pressure a run writes as a time series: ``[[probes]]`` in a case file
    (name, x, y in m; ``from`` = "fluid" or "wall")."""

    name: str
    x: float
    y: float
    source: str = "fluid"


def _probes(raw: Any, source: str) -> tuple[Probe, ...]:
    """The ``[[probes]]`` of a case's data, checked: a list of tables with a unique safe
    name, finite x and y, and where the pressure comes from."""
    if not isinstance(raw, list) or not all(isinstance(r, Mapping) for r in raw):
        raise CaseError(f"{source}: probes must be tables, each written [[probes]] with name, "
                        "x and y")
    if len(raw) > PROBES_MOST:
        raise CaseError(f"{source}: {len(raw)} probes; allowed at most {PROBES_MOST}")
    probes: list[Probe] = []
    for k, r in enumerate(raw, 1):
        where = f"{source}: probe {k}"
        unknown = [key for key in r if key not in ("name", "x", "y", "from")]
        if unknown:
            raise CaseError(f"{where}: unknown key {shown(str(unknown[0]))}; allowed: name, x, "
                            "y, from")
        for key in ("name", "x", "y"):
            if key not in r:
                raise CaseError(f"{where}: no {key}; a probe is name, x and y (m)")
        name = r["name"]
        if not isinstance(name, str) or not is_safe_name(name):
            raise CaseError(f"{where}: name = {name!r}: allowed {NAME_RULE}")
        if any(q.name == name for q in probes):
            raise CaseError(f"{where}: name {name!r} is given twice")
        x = _coerce(r["x"], float, f"{where} ({name}).x")
        y = _coerce(r["y"], float, f"{where} ({name}).y")
        src = r.get("from", "fluid")
        if src not in PROBE_SOURCES:
            raise CaseError(f"{where} ({name}).from = {src!r}: allowed values are "
                            + ", ".join(PROBE_SOURCES))
        probes.append(Probe(name=name, x=x, y=y, source=src))
    return tuple(probes)


MOST_STEPS = 10**9
"""The most time steps a run may ask for (t_end over the time step)."""

FIXED_STARTS = "a run starts from the particles this step sets up"
FIXED_PAIRS = "every SPH sum runs over the pairs this step finds"
FIXED_LOOP = "the loop is the time integration: without it nothing would be a run"
"""Why a [routines] flag that every problem keeps is not a switch (``spec(fixed=...)``): set-up,
search and the loop; a problem states its own reasons for the others."""


@dataclass(frozen=True)
class Renamed:
    """An old spelling of a key that a case file may still use: ``old`` (``"numerics.t_max"``)
    is now ``new``. ``convert`` turns the old value into the new key's, given the old key's
    section as written; with ``value``, only that old value is renamed."""

    old: str
    new: str
    convert: Callable[[Any, Mapping[str, Any]], Any] | None = None
    value: Any = None

    def matches(self, section: str, key: str, value: Any) -> bool:
        return self.old == f"{section}.{key}" and (self.value is None or value == self.value)


_NOTED: set[str] = set()


def _toml(value: Any) -> str:
    """A value as a case file writes it (``true``, ``'text'``, ``2.5``)."""
    return str(value).lower() if isinstance(value, bool) else repr(value)


def old_spelling(function: Callable[..., Any], old: str, new: str) -> Callable[..., Any]:
    """``function`` under an old name of the API (``Case.load``, ``case.run``): it works, and
    says the new spelling once, as an old case key does."""
    def call(*args: Any, **kwargs: Any) -> Any:
        deprecated(f"{old} is an old spelling; write {new}")
        return function(*args, **kwargs)

    call.__doc__ = f"The old spelling of ``{new}``: it works, with a note."
    return call


def deprecated(text: str) -> None:
    """A one-line deprecation note on standard error, once per process (``-q`` or not)."""
    if text not in _NOTED:
        _NOTED.add(text)
        print(f"pysph-edu: note: {text}", file=sys.stderr, flush=True)


def _rename(data: dict[str, Any], section: str, key: str, value: Any, renamed: Any,
            where: str) -> bool:
    """Write an old key's value under its new name in ``data``, with its note; False for a
    key that is not an old spelling."""
    for r in renamed:
        if r.matches(section, key, value):
            raw = data.get(section, {})
            new_value = r.convert(value, raw) if r.convert is not None else value
            new_section, new_key = r.new.split(".")
            data.setdefault(new_section, {})[new_key] = new_value
            said = f" = {_toml(value)}" if r.value is not None or r.convert is not None else ""
            deprecated(f"{where}: {r.old}{said} is an old spelling; write {r.new} = "
                       f"{_toml(new_value)}")
            return True
    return False


def upgrade(data: Mapping[str, Any], source: str, problem: Any) -> dict[str, Any]:
    """A case's data with every old spelling (``problem.renamed``, kernel aliases) written
    the new way, each with a one-line note; an old key beside its new one is refused."""
    out = {k: dict(v) if isinstance(v, Mapping) else v for k, v in data.items()}
    for r in getattr(problem, "renamed", ()):
        section, key = r.old.split(".")
        raw = out.get(section)
        if not isinstance(raw, dict) or key not in raw or not r.matches(section, key, raw[key]):
            continue
        new_section, new_key = r.new.split(".")
        value = raw.pop(key)
        target = out.get(new_section)
        if isinstance(target, dict) and new_key in target:
            raise CaseError(f"{source}: {r.old} and {r.new} are both given; {r.old} is the old "
                            f"spelling of {r.new}: keep {r.new}")
        _rename(out, section, key, value, (r,), source)
    numerics = out.get("numerics")
    if isinstance(numerics, dict) and isinstance(numerics.get("kernel"), str) and \
            numerics["kernel"] in KERNEL_ALIASES:
        old = numerics["kernel"]
        numerics["kernel"] = KERNEL_ALIASES[old]
        deprecated(f"{source}: numerics.kernel = {old!r} is an old spelling; write "
                   f"numerics.kernel = {numerics['kernel']!r}")
    return out


def set_overrides(data: dict[str, Any], overrides: Mapping[str, Any], source: str,
                  problem: Any, where: Callable[[str, Any], str]) -> dict[tuple[str, str], str]:
    """Put ``--set`` values (bare or ``section.key``) into a case's data; an old spelling is
    written the new way with its note, after the others (it may read them: the kernel). The
    keys as the user typed them, by (section, key)."""
    given: dict[tuple[str, str], str] = {}
    renamed = getattr(problem, "renamed", ())
    late = []
    for key, value in overrides.items():
        section, name = locate(key, where(key, value), problem.sections, renamed)
        if (section, name) == ("case", "problem"):
            raise CaseError(f"--set {shown(key)}: case.problem is not a key that --set or a "
                            "sweep may change: the problem is the case file's own (name "
                            "another case file instead)")
        if (section, name) in given:
            raise CaseError(f"--set {shown(given[(section, name)])} and --set {shown(key)}: "
                            f"both set {section}.{name}; give it once")
        data.setdefault(section, {})
        if not isinstance(data[section], dict):
            raise CaseError(f"{source}: [{section}] must be a table")
        if any(r.old == f"{section}.{name}" for r in renamed):
            late.append((section, name, value, key))
            continue
        if (section, name) == ("numerics", "kernel") and isinstance(value, str) and \
                value in KERNEL_ALIASES:
            deprecated(f"--set {key}: numerics.kernel = {value!r} is an old spelling; write "
                       f"numerics.kernel = {KERNEL_ALIASES[value]!r}")
            value = KERNEL_ALIASES[value]
        data[section][name] = value
        given[(section, name)] = key
    for section, name, value, key in late:
        for r in renamed:
            new = tuple(r.new.split("."))
            if r.matches(section, name, value) and new in given:
                raise CaseError(f"--set {key} and --set {given[new]}: both set {r.new} "
                                f"({section}.{name} is its old spelling); keep {r.new}")
        if not _rename(data, section, name, value, renamed, f"--set {key}"):
            data[section][name] = value  # the old key, with a value that is not renamed
        given.update({tuple(r.new.split(".")): key for r in renamed
                      if r.matches(section, name, value)})
    return given


def fixed_routines(sections: Mapping[str, type]) -> dict[str, tuple[bool, str]]:
    """The [routines] flags of a schema that are not switches: their value and why. Every
    other flag switches its stage of Fig. 8 on or off (docs/case_keys.md)."""
    return {f.name: (f.default, f.metadata["fixed"]) for f in fields(sections["routines"])
            if f.metadata.get("fixed")}


def enabled(routines: Any) -> list[str]:
    """Names of the [routines] flags switched on, in the flowchart's order."""
    return [f.name for f in fields(routines) if getattr(routines, f.name)]



@dataclass(frozen=True)
class Case:
    """A fully resolved case: every key has a value of the right type and range, and
    ``problem`` is the problem object that owns its schema and runs it."""

    case: CaseInfo
    geometry: Any
    physics: Any
    numerics: Any
    output: Any
    routines: Any
    probes: tuple = ()
    """The pressure probes of ``[[probes]]`` (:class:`Probe`; a problem whose ``probes`` is
    true takes them)."""
    source: str = "<defaults>"
    problem: Any = field(default=None, compare=False, repr=False)

    @property
    def name(self) -> str:
        return self.case.name

    def with_(self, **overrides: Any) -> Case:
        """A copy with some keys changed (bare ``key`` or ``section.key``), re-validated."""
        data: dict[str, Any] = self.as_dict()
        set_overrides(data, overrides, self.source, self.problem, lambda k, v: self.source)
        return build_case(data, self.source, self.problem)

    def as_dict(self) -> dict[str, dict[str, Any]]:
        """The case as nested plain data, as written to ``summary.json`` (``probes``, a list of
        tables as a case file writes them, only when there are some)."""
        data: dict[str, Any] = {s: dataclasses.asdict(getattr(self, s)) for s in SECTION_NAMES}
        if self.probes:
            data["probes"] = [{"name": q.name, "x": q.x, "y": q.y, "from": q.source}
                              for q in self.probes]
        return data

    def sections(self) -> dict[str, dict[str, Any]]:
        """The keys of the six sections alone, as plain data (``as_dict`` less the probes)."""
        return {s: dataclasses.asdict(getattr(self, s)) for s in SECTION_NAMES}


def locate(key: str, source: str, sections: Mapping[str, type],
           renamed: Any = ()) -> tuple[str, str]:
    """Section and field of a key given bare (``dt``) or qualified (``numerics.dt``); an old
    spelling (``renamed``) is found where it was."""
    SECTIONS = sections  # noqa: N806 - the schema of the case's problem
    names = {s: {f.name for f in fields(cls)} for s, cls in SECTIONS.items()}
    for r in renamed:
        old_section, old_key = r.old.split(".")
        names.setdefault(old_section, set()).add(old_key)
    if "." in key:
        section, name = key.split(".", 1)
        if section in SECTIONS and name in names[section]:
            return section, name
    else:
        owners = [s for s in SECTIONS if key in names[s]]
        if len(owners) == 1:
            return owners[0], key
        if len(owners) > 1:
            raise CaseError(f"{source}: key {key!r} is ambiguous; write one of "
                            + ", ".join(f"{s}.{key}" for s in owners))
    known = [f"{s}.{f.name}" for s, cls in SECTIONS.items() for f in fields(cls)]
    known += [f.name for cls in SECTIONS.values() for f in fields(cls)]
    near = difflib.get_close_matches(key, known, n=1)
    hint = f"; did you mean {near[0]!r}?" if near else ""
    raise CaseError(f"{source}: unknown key {key!r}{hint}")


def _coerce(value: Any, ftype: type, where: str) -> Any:
    """Check a TOML value against the field's type (ints are accepted for floats)."""
    if ftype is bool:
        if isinstance(value, bool):
            return value
    elif ftype is int:
        if isinstance(value, float) and value.is_integer() and abs(value) <= 2**53:
            value = int(value)
        if isinstance(value, int) and not isinstance(value, bool):
            if abs(value) > 2**53:
                raise CaseError(f"{where} = {value!r}: allowed a whole number of magnitude at "
                                "most 2**53")
            return value
    elif ftype is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if not math.isfinite(value) or abs(value) > FLOAT_MOST:
                raise CaseError(f"{where} = {value!r}: allowed a finite number of magnitude "
                                f"at most {FLOAT_MOST:.0e}")
            return float(value)
    elif ftype is str:
        if isinstance(value, str):
            return value
    elif ftype is tuple:
        if isinstance(value, (list, tuple)) and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            if not all(math.isfinite(v) and abs(v) <= FLOAT_MOST for v in value):
                raise CaseError(f"{where} = {value!r}: allowed finite numbers only, of "
                                f"magnitude at most {FLOAT_MOST:.0e}")
            if len(value) > FIGURE_TIMES_MOST:
                raise CaseError(f"{where}: {len(value)} values; allowed at most "
                                f"{FIGURE_TIMES_MOST} (one panel of the figure each)")
            return tuple(float(v) for v in value)
        raise CaseError(f"{where} = {value!r}: expected a list of numbers")
    raise CaseError(f"{where} = {value!r}: expected {ftype.__name__}, got {type(value).__name__}")


_TYPES = {"bool": bool, "int": int, "float": float, "str": str, "tuple": tuple}


def build_case(data: Mapping[str, Any], source: str, problem: Any,
               given: Mapping[tuple[str, str], str] | None = None) -> Case:
    """Validate nested data against ``problem.sections`` (old spellings written the new way
    first), build the frozen case, then apply the rules that involve several keys: the fixed
    [routines] flags and ``problem.check``."""
    SECTIONS = problem.sections  # noqa: N806 - the schema of this problem
    data = upgrade(data, source, problem)
    probes: tuple[Probe, ...] = ()
    takes_probes = bool(getattr(problem, "probes", False))
    if "probes" in data:
        if not takes_probes:
            raise CaseError(f"{source}: [[probes]]: problem {getattr(problem, 'name', '?')} "
                            "takes no pressure probes (the tanks do)")
        probes = _probes(data["probes"], source)
    unknown = [s for s in data if s not in SECTIONS and s != "probes"]
    for s in unknown:
        near = difflib.get_close_matches(s, list(SECTIONS), n=1)
        hint = f"; did you mean [{near[0]}]?" if near else ""
        raise CaseError(f"{source}: unknown section [{shown(s)}]{hint}; allowed: "
                        + ", ".join(f"[{k}]" for k in SECTIONS))
    built: dict[str, Any] = {}
    for section, cls in SECTIONS.items():
        raw = data.get(section, {})
        if not isinstance(raw, Mapping):
            raise CaseError(f"{source}: [{section}] must be a table, got {raw!r}")
        names = {f.name: f for f in fields(cls)}
        for key in raw:
            if key not in names:
                near = difflib.get_close_matches(key, list(names), n=1)
                hint = f"; did you mean {near[0]!r}?" if near else ""
                raise CaseError(f"{source}: unknown key {section}.{shown(key)}{hint}")
        values = {}
        for name, f in names.items():
            # a value from --set is named as the user typed it, the file's by file and key
            where = (f"--set {given[(section, name)]}: {section}.{name}"
                     if given and (section, name) in given else f"{source}: {section}.{name}")
            value = _coerce(raw[name], _TYPES[f.type] if isinstance(f.type, str) else f.type,
                            where) if name in raw else f.default
            meta = f.metadata
            if meta["choices"] and value not in meta["choices"]:
                raise CaseError(f"{where} = {value!r}: allowed values are "
                                + ", ".join(meta["choices"]))
            if meta["check"] is not None and not meta["check"](value):
                unit = f" (unit: {meta['unit']})" if meta["unit"] else ""
                raise CaseError(f"{where} = {value!r}: allowed {meta['allowed']}{unit}")
            values[name] = value
        if section == "case" and not values.get("problem"):
            values["problem"] = problem.name  # the default problem, found by the registry
        if section == "numerics" and "kernel" in values:
            values["kernel"] = kernel_name(values["kernel"])
        built[section] = cls(**values)
    info = data.get("case")
    if not isinstance(info, Mapping) or "name" not in info:
        raise CaseError(needs(source))
    case = Case(source=source, problem=problem, probes=probes, **built)
    for name, (value, why) in fixed_routines(SECTIONS).items():
        if getattr(case.routines, name) != value:
            raise CaseError(f"{source}: routines.{name} = {str(not value).lower()}: fixed "
                            f"at {str(value).lower()} for problem {case.case.problem}: {why}")
    problem.check(case)
    return case




def needs(source: str) -> str:
    """What a case file must hold, for one that holds nothing of it."""
    return (f"{source}: a case file needs a [case] table with its name (and its problem; "
            "the paper's first if omitted), then the keys of that problem that differ from "
            "the defaults (`pysph-edu keys`), as the bundled cases do (`pysph-edu list`)")


