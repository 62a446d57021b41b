"""`pysph-edu explain`: a paper equation or routine, its formula, its Fortran and its cases.

Everything here is read from the Fortran sources as installed with the package
(the comment block above each public routine is its documentation), so the
table of equations cannot drift from the code: ``docs/equations.md`` is the
output of ``pysph-edu explain --markdown`` and a test compares the two.
"""

from __future__ import annotations

import functools
import importlib
import inspect
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ._fortran import STAGE_OF_MODULE, fortran_dir
from .case import Case, CaseError, fixed_routines
from .case_files import bundled_cases, parse_overrides
from .driver import run
from .plotting import save_figure, subplots
from .problems import BUNDLED, by_section, load_case

TOGGLE_OF_ROUTINE = {
    "artificial_viscosity": "artificial_viscosity",
    "morris_viscosity": "morris_viscosity",
    "cspm_gradient_matrices": "cspm",
    "pressure_acceleration_cspm": "cspm",
    "shepard_density": "cspm",
}
"""Routines with a toggle of their own."""

SETTING_OF_ROUTINE = {"predictor_corrector": "integrator=predictor_corrector",
                      "predictor": "integrator=predictor_corrector",
                      "reflect_planes": "boundary=reflection", "summation_density":
                      "density=summation", "shepard_density": "cspm=true density=summation"}
"""The --set (one or several, separated by spaces) that makes a case call a routine no
bundled case calls (beyond the toggles)."""

ALIASES = {
    "tait": "tait_pressure", "eos": "tait_pressure", "laplacian": "laplacian",
    "cubic_spline": "kernel", "lucy_quartic": "kernel", "new_quartic": "kernel",
    "quintic_spline": "kernel", "wendland_quintic": "kernel", "lucy": "kernel",
    "wendland": "kernel", "cspm": "cspm_laplacian_weights", "euler": "explicit_euler",
    "cfl": "cfl_time_step", "adami": "adami_wall_state", "lennard_jones": "lennard_jones",
    "gravity": "add_gravity", "continuity": "continuity_rate", "summation": "summation_density",
    "reflection": "reflect_planes", "steady_state": "largest_change",
}


@dataclass
class Routine:
    """A public routine of a core module, with its documentation and source."""

    name: str
    module: str
    path: Path
    line: int
    doc: list[str]
    source: list[str]
    equations: list[str] = field(default_factory=list)
    wrapped: bool = False  # the facade has a routine of this name, which Python calls
    references: list[str] = field(default_factory=list)
    python: str = ""  # a routine written in Python: its dotted name
    stage: str = ""  # the flowchart stage of a Python routine (a Fortran one: its module's)

    @property
    def where(self) -> str:
        return f"{self.path.parent.name}/{self.path.name}:{self.line}"


_START = re.compile(r"^\s*(?:pure\s+|elemental\s+|real\(dp\)\s+|integer\s+|logical\s+)*"
                    r"(subroutine|function)\s+(\w+)", re.I)
_EQ = re.compile(r"Eqs?\.\s*\((\d+)\)(?:\s*(?:and|,|-)\s*\((\d+)\))?")
_REF = re.compile(r"([A-Z][a-z]+(?:(?:,| &| and) [A-Z][a-z]+)*(?: et al\.)?(?: &)?"
                  r"(?: [A-Z][a-z]+)? \(?(?:19|20)\d\d[a-z]?\)?)")


def _parse(path: Path) -> list[Routine]:
    lines = path.read_text(encoding="utf-8").splitlines()
    module = path.stem
    public: set[str] = set()
    for line in lines:
        m = re.match(r"^\s*public\s*::\s*(.*)", line)
        if m:
            public |= {n.strip() for n in m.group(1).split(",") if n.strip()}
    found = []
    for i, line in enumerate(lines):
        m = _START.match(line)
        if not m or line.strip().lower().startswith("end") or m.group(2) not in public:
            continue
        name, kind = m.group(2), m.group(1).lower()
        j = i - 1
        while j >= 0 and lines[j].strip().startswith("!>"):
            j -= 1
        doc = [ln.strip()[2:].strip() if len(ln.strip()) > 2 else "" for ln in lines[j + 1:i]]
        k = i
        while k < len(lines) and not re.match(rf"^\s*end\s+{kind}\s+{name}\b", lines[k], re.I):
            k += 1
        # the equations a routine implements are named in the first line of its comment
        # block (STYLE.md); later mentions (a correction, a comparison) are not tags
        equations = []
        for eq in _EQ.finditer(doc[0] if doc else ""):
            equations += [f"Eq. ({n})" for n in eq.groups() if n]
        references = [" ".join(m.group(1).replace("(", " ").replace(")", " ").split())
                      for text in doc for m in _REF.finditer(text)]
        found.append(Routine(name=name, module=module, path=path, line=i + 1, doc=doc,
                             source=lines[j + 1:k + 1], equations=list(dict.fromkeys(equations)),
                             references=list(dict.fromkeys(references))))
    return found


def routines() -> list[Routine]:
    """Every public routine of the core modules, in the flowchart's order of modules."""
    root = fortran_dir()
    found = [r for m in STAGE_OF_MODULE for r in _parse(root / f"{m}.f90")]
    facade = (root / "sph_facade.f90").read_text(encoding="utf-8")
    wrapped = set(re.findall(r"^\s*subroutine\s+(\w+)", facade, re.M | re.I))
    for r in found:  # the facade routine has the core routine's name: no table maps them
        r.wrapped = r.name in wrapped
    return found


RECORD_STEPS = 12
"""Steps of the short run whose record :func:`record` reads: more than the fluids' check and
record intervals (10 steps), so that every routine of the loop is called."""


def record(case: Case) -> list[dict[str, str]]:
    """The routines ``case`` calls, with their stages, in the flowchart's order: the record
    (``routines_called``) of the same code path run for a few steps into a scratch folder,
    never a second table of what a case would call."""
    short = case.problem.short(case, RECORD_STEPS)
    with tempfile.TemporaryDirectory() as tmp:
        summary = run(short, out_dir=Path(tmp) / "run", checkpoint_every=0).summary
    return list(summary["routines_called"])


def uses(case: Case) -> dict[str, bool]:
    """Which routines a case calls, by name, read from its :func:`record`."""
    return {r["routine"]: True for r in record(case)}


@functools.cache
def _bundled_record(name: str) -> frozenset[str]:
    return frozenset(r["routine"] for r in record(load_case(name)))


def cases_using(routine: Routine) -> list[str]:
    """The bundled cases that call this routine, from each case's own record."""
    return [name for name in bundled_cases() if routine.name in _bundled_record(name)]


def case_for_setting(routine: Routine, setting: str) -> tuple[str, str]:
    """A bundled case that calls ``routine`` once given ``setting`` (``KEY=VALUE ...``), and the
    ``--set`` options that make it do so: ``setting`` alone, or with ``passes=per_equation``
    (a routine of the per-equation loops is not called in the fused pass), the paper's cases
    first, seen in the record of a short run. ``("CASE", ...)`` if none does."""
    paper = [run.case for problem in by_section() for run in getattr(problem, "demo", ())]
    for settings in (setting.split(), [*setting.split(), "passes=per_equation"]):
        for name in dict.fromkeys([*paper, *bundled_cases()]):
            try:
                case = load_case(name, parse_overrides(settings))
            except CaseError:
                continue
            if routine.name in {r["routine"] for r in record(case)}:
                return name, " ".join(f"--set {s}" for s in settings)
    return "CASE", " ".join(f"--set {s}" for s in setting.split())


PAPER_EQUATIONS: dict[int, tuple[str, str]] = {
    1: ("f(X) = integral of f(X') delta(X' - X) dX' (the printed one lost its delta)",
        "no routine: the exact identity SPH starts from; there is nothing to compute"),
    2: ("f(X) ~ integral of f(X') W(X' - X, h) dX', the kernel estimate",
        "no routine: the continuous estimate; its discrete form is Eq. (4)"),
    3: ("the cubic spline kernel", ""),
    4: ("A_a = sum_b m_b A_b / rho_b W_ab, the particle approximation", ""),
    5: ("div A_a = (1/rho_a) sum_b m_b (A_b - A_a) . grad W_ab", ""),
    6: ("grad A_a = rho_a sum_b m_b (A_a/rho_a^2 + A_b/rho_b^2) grad W_ab", ""),
    7: ("the Laplacian of a scalar (Brookshaw form)", ""),
    8: ("the Tait equation of state", ""),
    9: ("mass conservation (Table 1, lost in the text)", ""),
    10: ("momentum balance (Table 1, lost in the text)",
         "momentum_balance: the sum of the surface forces (Eqs. 6, 14) and the external ones "
         "(gravity, walls), each term from its own accumulator"),
    11: ("energy conservation (Table 1, lost in the text); for the plate dT/dt = alpha lap T",
         "no routine for the whole equation: no case has flow work, dissipation or heat "
         "sources; the plate keeps its conduction term, Eq. (13)"),
    12: ("Laplace's equation, the plate's steady state",
         "no routine: it is where the time loop of Eq. (13) ends; largest_change decides when"),
    13: ("the temperature Laplacian of the plate", ""),
    14: ("the momentum equation with the modified pressure", ""),
}
"""Every numbered equation of the paper: what it is, and why none computes it where none does."""

STAGE_MODULES: dict[str, tuple[str, ...]] = {
    stage: tuple(m for m, s in STAGE_OF_MODULE.items() if s == stage)
    for stage in dict.fromkeys(STAGE_OF_MODULE.values())}
"""The core modules of each stage of the flowchart (a stage may have several: the fluid's
walls, the plate's mirror and a gate's lift are all boundary conditions)."""


def equation_text(number: int) -> str:
    """What ``pysph-edu explain eqN`` says of an equation that no routine implements."""
    if number not in PAPER_EQUATIONS:
        return f"Eq. ({number}): the paper numbers its equations 1 to {max(PAPER_EQUATIONS)}"
    what, why = PAPER_EQUATIONS[number]
    return f"Eq. ({number}): {what}\n{why}"


PYTHON_ROUTINES = {
    "build_tank": ("fluid.state", "build_tank", "initial_conditions"),
    "write_snapshot": ("output", "SnapshotWriter", "output"),
}
"""The routines of the flowchart that are written in Python (the set-up of the particles,
the integrators, the output): the name a run's record gives them, their module and object.
A problem adds its own (``python_routines``: name -> (object, stage))."""


def python_routines() -> list[Routine]:
    """The Python routines of :data:`PYTHON_ROUTINES` and of the bundled problems, with
    their docstrings and source."""
    named: list[tuple[str, Any, str]] = []
    for name, (module, attr, stage) in PYTHON_ROUTINES.items():
        obj: Any = importlib.import_module(f"pysph_edu.{module}")
        for part in attr.split("."):
            obj = getattr(obj, part)
        named.append((name, obj, stage))
    named += [(name, obj, stage) for problem in BUNDLED.values()
              for name, (obj, stage) in getattr(problem, "python_routines", {}).items()]
    found = []
    for name, obj, stage in sorted(named, key=lambda entry: entry[0]):
        source, line = inspect.getsourcelines(obj)
        doc = (inspect.getdoc(obj) or "").splitlines()
        equations = [f"Eq. ({n})" for n in re.findall(r"Eq\.\s*\((\d+)\)", doc[0] if doc else "")]
        module = obj.__module__
        found.append(Routine(name=name, module=module,
                             path=Path(inspect.getsourcefile(obj) or ""), line=line, doc=doc,
                             source=[s.rstrip("\n") for s in source], equations=equations,
                             python=f"{module}.{obj.__qualname__}", stage=stage))
    return found


def find(query: str) -> list[Routine]:
    """Routines matching a name, an alias (``tait``), an equation (``eq13``) or a stage of
    the flowchart (its Fortran module's routines and its Python ones)."""
    q = query.strip().lower().replace("-", "_")
    python = python_routines()
    staged = [r for r in python if r.stage == q]
    if q in STAGE_MODULES or staged:
        return [r for r in routines() if r.module in STAGE_MODULES.get(q, ())] + staged
    everything = routines() + python
    m = re.fullmatch(r"eq\.?\s*\(?(\d+)\)?", q)
    if m:
        eq = f"Eq. ({m.group(1)})"
        return [r for r in everything if eq in r.equations]
    q = ALIASES.get(q, q)
    exact = [r for r in everything if r.name == q]
    return exact or [r for r in everything if q in r.name]


def describe(routine: Routine) -> str:
    """The full text that ``pysph-edu explain NAME`` prints for one routine."""
    users = cases_using(routine)
    setting = SETTING_OF_ROUTINE.get(routine.name) or (
        f"{TOGGLE_OF_ROUTINE[routine.name]}=true" if routine.name in TOGGLE_OF_ROUTINE else "")
    if not users and setting:
        name, options = case_for_setting(routine, setting)
        users = [f"none of the bundled cases; {options} makes one call it (pysph-edu run "
                 f"{name} {options})"]
    called_as = routine.python or (f"core.{routine.name}" if routine.wrapped
                                   else "- (used inside the core)")
    lines = [f"{routine.name}  ({routine.module}, {routine.where})",
             "equations: " + (", ".join(routine.equations) or "-"),
             "follows: " + ("; ".join(routine.references) or "-"),
             "called from Python as: " + called_as,
             "cases that call it: " + (", ".join(users) or "-"), "",
             *routine.source]
    return "\n".join(lines)


def routine_markdown(name: str) -> str:
    """One routine as a notebook shows it beside its equation: the comment block (the
    formula, in LaTeX, which a notebook's Markdown renders) and the Fortran (or Python)
    source, both read from the file as it is."""
    found = [r for r in routines() + python_routines() if r.name == name]
    if not found:
        raise ValueError(f"no routine named {name!r}; pysph-edu explain lists them")
    r = found[0]
    language = "python" if r.python else "fortran"
    return (f"**`{r.name}`** ({r.module}, `{r.where}`)\n\n" + "\n".join(r.doc)
            + f"\n\n```{language}\n" + "\n".join(r.source) + "\n```\n")


def table_rows() -> list[tuple[str, str, str, str, str, str]]:
    """(equations, routine, module, file:line, called from Python, reference) for every
    public routine."""
    return [(", ".join(r.equations) or "-", r.name, r.module, r.where,
             f"core.{r.name}" if r.wrapped else "-",
             r.references[0] if r.references else "-") for r in routines()]


def equation_rows() -> list[tuple[str, str, str]]:
    """(equation, what it is, the routines that implement it or why none does)."""
    everything = routines() + python_routines()
    rows = []
    for number, (what, why) in PAPER_EQUATIONS.items():
        names = [r.name for r in everything if f"Eq. ({number})" in r.equations]
        rows.append((f"Eq. ({number})", what, ", ".join(names) if names else why))
    return rows


def term_rows() -> list[tuple[str, str, str, str, str, str]]:
    """sph_terms' table of the fluid's terms, as the core states it: each term's name, its
    equation, what switches it on (and off), its entry of the energy budget and the routines
    of each loop form."""
    from .fluid.tables import tables

    rows = []
    for term in tables().terms:
        when = " and ".join(term.when) or "always"
        if term.unless:
            when += " unless " + " or ".join(term.unless)
        routines = " ".join(term.fused)
        if term.per_equation and term.per_equation != term.fused:
            routines += f" (per equation: {' '.join(term.per_equation)})"
        rows.append((term.name, term.equation, when + (" (the time loop)" if term.loop else ""),
                     term.budget or "-", routines, ""))
    return rows


def terms_text() -> str:
    """``pysph-edu explain terms``: the fluid's terms, one block each."""
    out = ["the fluid's terms (fortran/sph_terms.f90, one row each; the budget entry is where "
           "its work goes):"]
    for name, equation, when, budget, routines, _ in term_rows():
        out.append(f"  {name:<24} {equation}\n  {'':<24} on: {when}; budget: {budget}\n"
                   f"  {'':<24} routines: {routines}")
    return "\n".join(out)


def markdown() -> str:
    """The table of equations, as ``docs/equations.md`` holds it."""
    lines = ["# Equations and routines", "",
             "Generated by `pysph-edu explain --markdown` from the comment blocks of the Fortran",
             "sources; a test checks that this file is what the command prints. "
             "`pysph-edu explain NAME` shows one routine in full.", "",
             "| paper equation | routine | module | file:line | called from Python | follows |",
             "|---|---|---|---|---|---|"]
    lines += [f"| {eq} | `{name}` | `{mod}` | {where} | {fac} | {ref} |"
              for eq, name, mod, where, fac, ref in table_rows()]
    lines += ["", "## Every equation of the paper", "",
              "| equation | what it is | routines, or why none |", "|---|---|---|"]
    lines += [f"| {eq} | {what} | {who} |" for eq, what, who in equation_rows()]
    lines += ["", "## The fluid's terms", "",
              "The rows of `fortran/sph_terms.f90` (`pysph-edu explain terms`): what a fluid "
              "case evaluates, what switches each term on, where its work goes in the energy "
              "budget, and the routines of each loop form.", "",
              "| term | equation | on when | budget entry | routines |", "|---|---|---|---|---|"]
    lines += [f"| `{name}` | {eq} | {when} | {budget} | {routines} |"
              for name, eq, when, budget, routines, _ in term_rows()]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- the flowchart of a case

FLOWCHART_LABELS = {
    "initial_conditions": "1 Initial conditions",
    "boundary_conditions": "2 Boundary conditions definition",
    "neighbour_search": "3 Searching for the neighbouring particles",
    "pressure": "4 Pressure calculus (Eq. 8)",
    "kernel_definition": "5 Kernel definition (Eq. 3)",
    "mass_conservation": "6 Mass conservation (Eq. 4 or 9)",
    "surface_forces": "7 Surface forces (Eqs. 6, 14)",
    "external_forces": "8 External forces (gravity, walls)",
    "energy_equation": "9 Energy conservation (Eq. 13)",
    "momentum_equation": "10 Momentum balance (Eq. 10)",
    "time_integration": "11 Temporal integration (CFL)",
    "output": "12 Output files",
    "accuracy": "13 Accuracy",
}


def plot_flowchart(case: Any, path: str | Path | None) -> Any:
    """The paper's Fig. 8 with the routines the case switches on highlighted, the rest greyed
    (Figs. 10, 13 and 15), drawn from the case file alone."""
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch


    routines = case.routines
    names = list(FLOWCHART_LABELS)
    fixed = fixed_routines(case.problem.sections)  # not switches for this problem: marked
    calls: dict[str, list[str]] = {}
    for r in record(case):  # what the case's own run calls, stage by stage
        calls.setdefault(r["stage"], []).append(r["routine"])
    fig, ax = subplots(figsize=(8.5, 12.0))
    ax.set_xlim(-0.3, 10.3)
    ax.set_ylim(-0.5, len(names) + 0.8)
    ax.axis("off")
    y_of = {}
    for k, name in enumerate(names):
        y = len(names) - k - 0.5
        y_of[name] = y
        on = bool(getattr(routines, name, False))
        box = FancyBboxPatch((1.35, y - 0.36), 6.3, 0.72, boxstyle="round,pad=0.05",
                             fc="#4c9f70" if on else "#e6e6e6", ec="#2f6b4a" if on else "#b0b0b0",
                             lw=1.5)
        ax.add_patch(box)
        what = ", ".join(calls.get(name, [])) if on else ""
        label = FLOWCHART_LABELS[name] + ("  [fixed]" if name in fixed else "")
        ax.text(4.5, y + (0.13 if what else 0.0), label, ha="center",
                va="center", fontsize=10, color="white" if on else "#9a9a9a",
                weight="bold" if on else "normal")
        if what:  # the routine(s) the box calls: grep for them in fortran/ or pysph_edu/
            ax.text(4.5, y - 0.17, what, ha="center", va="center", fontsize=7,
                    color="#eaf5ee", family="monospace")
        if k:
            ax.add_patch(FancyArrowPatch((4.5, y + 0.67), (4.5, y + 0.36), arrowstyle="-|>",
                                         mutation_scale=12, color="#555555"))
    # the loop: from accuracy back to the boundary conditions (step 13 -> step 2)
    y13, y2 = y_of["accuracy"], y_of["boundary_conditions"]
    ax.plot([7.75, 8.4, 8.4], [y13, y13, y2], color="#555555", lw=1.2)
    ax.add_patch(FancyArrowPatch((8.4, y2), (7.75, y2), arrowstyle="-|>", mutation_scale=12,
                                 color="#555555"))
    ax.text(9.2, 0.5 * (y13 + y2), "next\niteration", ha="center", va="center", fontsize=9,
            color="#555555")
    cspm = bool(getattr(routines, "cspm", False))
    ax.add_patch(FancyBboxPatch((0.0, y_of["surface_forces"] - 0.36), 1.05, 1.72,
                                boxstyle="round,pad=0.05", fc="#d98c3f" if cspm else "#f2f2f2",
                                ec="#9a5a1c" if cspm else "#c8c8c8", lw=1.2))
    ax.text(0.52, y_of["surface_forces"] + 0.5, "CSPM\n(steps\n6-7)", ha="center", va="center",
            fontsize=8, color="white" if cspm else "#a0a0a0")
    ax.set_title(f"{case.problem.paper_figure}: the routines of {case.name} (Fig. 8, "
                 "switched-on ones in green)",
                 fontsize=11)
    return save_figure(fig, path)
