"""The Problem protocol is small and documented, every bundled problem satisfies it, and the
registry maps each case file's problem to its object."""

from __future__ import annotations

import ast
import inspect
import re
from pathlib import Path

from pysph_edu.case import SECTION_NAMES
from pysph_edu.case_files import bundled_cases
from pysph_edu.problems import BUNDLED, load_case
from pysph_edu.problems.base import Problem


def _members() -> list[str]:
    own = set(vars(Problem)) | set(Problem.__annotations__)
    return sorted(n for n in own if not n.startswith("_"))


def test_the_protocol_has_at_most_ten_documented_members() -> None:
    members = _members()
    assert 6 <= len(members) <= 10, members
    body = ast.parse(inspect.getsource(Problem)).body[0].body
    documented = set()
    for node, after in zip(body, body[1:] + [None], strict=True):
        if isinstance(node, ast.FunctionDef) and ast.get_docstring(node):
            documented.add(node.name)
        if isinstance(node, ast.AnnAssign) and isinstance(after, ast.Expr) and \
                isinstance(after.value, ast.Constant) and isinstance(after.value.value, str):
            documented.add(node.target.id)
    assert documented == set(members), set(members) - documented


def test_every_bundled_problem_satisfies_it() -> None:
    for name, problem in BUNDLED.items():
        assert isinstance(problem, Problem) and problem.name == name
        assert tuple(problem.sections) == SECTION_NAMES


def test_each_bundled_case_gets_its_problem_object() -> None:
    kinds = {}
    for name, path in bundled_cases().items():
        case = load_case(path)
        assert case.problem is BUNDLED[case.case.problem]
        kinds[name] = type(case.problem).__name__
    assert kinds == {"heat_plate": "HeatPlate", "still_tank": "StillTank",
                     "still_tank_eos": "StillTank", "dam_break": "DamBreak",
                     "dam_break_lobovsky": "DamBreak", "dam_break_second_code": "DamBreak",
                     "poiseuille": "Poiseuille", "couette": "Couette",
                     "taylor_green": "TaylorGreen", "elliptical_drop": "EllipticalDrop",
                     "oscillating_drop": "OscillatingDrop"}
    moved = load_case("heat_plate").with_(particles_per_side=12)
    assert moved.problem is BUNDLED["heat_diffusion"]


def _problem_modules() -> dict[str, set[str]]:
    """Each bundled problem's own modules in problems/: the one that defines it, those named
    after it (heat_plate_schema) and the problems' modules it builds on (channel, drop)."""
    folder = Path(inspect.getsourcefile(BUNDLED["heat_diffusion"].__class__)).parent
    own: dict[str, set[str]] = {}
    for name, problem in BUNDLED.items():
        stem = type(problem).__module__.rsplit(".", 1)[1]
        tree = ast.parse((folder / f"{stem}.py").read_text(encoding="utf-8"))
        used = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
                and node.level == 1 and node.module}
        own[name] = {stem, *(p.stem for p in folder.glob(f"{stem}_*.py")),
                     *(u for u in used if (folder / f"{u}.py").is_file() and u != "base")}
    return own


def test_a_problem_is_named_only_in_its_own_modules() -> None:
    # the demo, the golden record, the figures, the help and the defaults take every problem
    # from the registry: no other module of the package names one
    package = Path(inspect.getsourcefile(Problem)).parent.parent
    own = _problem_modules()
    for name, problem in BUNDLED.items():
        stem = type(problem).__module__.rsplit(".", 1)[1]
        words = re.compile(rf"\b({re.escape(name)}|{re.escape(stem)})\b")
        naming = {p.relative_to(package).as_posix() for p in package.rglob("*.py")
                  if words.search(p.read_text(encoding="utf-8"))}
        allowed = {f"problems/{m}.py" for m in own[name]}
        assert naming <= allowed, (name, sorted(naming - allowed))


def test_the_registry_gives_the_default_problem_and_the_help(tmp_path: Path) -> None:
    from pysph_edu.cli import build_parser
    from pysph_edu.problems import default_problem, examples

    assert default_problem() == "heat_diffusion"
    (tmp_path / "plain.toml").write_text('[case]\nname = "plain"\n')  # names no problem
    assert load_case(tmp_path / "plain.toml").case.problem == "heat_diffusion"
    lines = examples("run")
    assert lines and all(line.startswith("pysph-edu run ") for line in lines)
    text = build_parser().format_help()
    assert all(line in text for line in examples("")), text
