"""`pysph-edu explain`: every wrapped routine is listed with its equation and file:line."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from pysph_edu import explain


def test_docs_equations_is_what_explain_generates() -> None:
    docs = Path(__file__).resolve().parent.parent / "docs" / "equations.md"
    assert docs.read_text(encoding="utf-8") == explain.markdown()


def test_every_facade_routine_has_the_name_of_the_core_routine_it_calls() -> None:
    # one name from Python to the equation: no table maps facade names to core names
    facade = (explain.fortran_dir() / "sph_facade.f90").read_text()
    wrapped = set(re.findall(r"^\s*subroutine\s+(\w+)", facade, re.M)) - {"build_info",
                                                                          "tables", "threads"}
    core = {r.name for r in explain.routines()}
    assert wrapped <= core, wrapped - core
    for name in wrapped:  # and each one calls it, renamed core_<name> on `use`
        body = facade.split(f"subroutine {name}(", 1)[1].split(f"end subroutine {name}", 1)[0]
        assert f"core_{name}" in body, name
    assert {r.name for r in explain.routines() if r.wrapped} == wrapped
    for r in explain.routines():
        lines = r.path.read_text().splitlines()
        assert re.search(rf"\b(subroutine|function)\s+{r.name}\b", lines[r.line - 1])
        assert r.doc, f"{r.name} has no comment block"


def test_equations_point_at_the_routines_that_implement_them() -> None:
    assert explain.find("eq13")[0].name in ("laplacian_weights", "laplacian")
    assert explain.find("tait")[0].name == "tait_pressure"
    assert explain.find("cubic_spline")[0].name == "kernel"
    assert explain.find("grid_search")[0].name == "grid_search"
    eq8 = {r.name for r in explain.find("eq8")}
    assert {"tait_pressure", "tait_density"} <= eq8
    text = explain.describe(explain.find("eq13")[0])
    assert "heat_plate" in text and "end subroutine" in text


def test_cli_explain(tmp_path: Path) -> None:
    run = [sys.executable, "-m", "pysph_edu", "explain"]
    table = subprocess.run(run, capture_output=True, text=True, cwd=tmp_path)
    assert table.returncode == 0 and "fortran/sph_heat.f90:" in table.stdout
    one = subprocess.run(run + ["eq9"], capture_output=True, text=True, cwd=tmp_path)
    assert one.returncode == 0 and "continuity_rate" in one.stdout and "dam_break" in one.stdout
    bad = subprocess.run(run + ["eq99"], capture_output=True, text=True, cwd=tmp_path)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr


def test_cases_are_the_ones_that_really_call_a_routine() -> None:
    from pysph_edu import load_case

    by_name = {r.name: r for r in explain.routines()}
    # every bundled fluid case has type II walls, none the contour line (whose Lennard-Jones
    # force braked the dam break's surge); the dam breaks reflect what crosses a wall plane
    assert explain.cases_using(by_name["lennard_jones"]) == []
    assert explain.cases_using(by_name["reflect_planes"]) == ["dam_break", "dam_break_lobovsky"]
    # the searches write the contour's pairs apart themselves: no case splits a list after
    assert explain.cases_using(by_name["split_pairs"]) == []
    assert explain.uses(load_case("still_tank_eos", {"boundary": "type1"}))["lennard_jones"]
    assert explain.cases_using(by_name["wall_state"]) == [
        "couette", "dam_break", "dam_break_lobovsky", "dam_break_second_code", "poiseuille",
        "still_tank", "still_tank_eos"]
    # the still tank switches the density diffusion off (its case file says why); the drops
    # run the dam break's scheme
    assert explain.cases_using(by_name["density_diffusion_pair"]) == [
        "dam_break", "dam_break_lobovsky", "dam_break_second_code", "elliptical_drop",
        "oscillating_drop"]
    assert explain.cases_using(by_name["central_force"]) == ["oscillating_drop"]
    assert explain.uses(load_case("still_tank_eos", {"density_diffusion": True}))[
        "density_diffusion_pair"]
    assert explain.cases_using(by_name["mirror_temperature"]) == []  # the paper's type I plate
    assert explain.cases_using(by_name["laplacian"]) == ["heat_plate"]


def test_equations_are_tagged_only_where_implemented_and_all_are_listed() -> None:
    by_name = {r.name: r for r in explain.routines()}
    assert by_name["neighbour_lists"].equations == []  # mentions Eq. (13), implements none
    assert by_name["diffusion_dt_limit"].equations == []
    assert by_name["kernel"].equations == ["Eq. (3)"]
    rows = {eq: who for eq, _, who in explain.equation_rows()}
    assert list(rows) == [f"Eq. ({n})" for n in range(1, 15)]
    for n in (1, 2, 12):
        assert rows[f"Eq. ({n})"].startswith("no routine"), n
    assert rows["Eq. (11)"] == "temperature_rate"  # the plate's dT/dt = alpha lap T
    assert "continuity_rate" in rows["Eq. (5)"] and "laplacian" in rows["Eq. (13)"]


def test_cli_explain_answers_every_equation_and_stage() -> None:
    run = [sys.executable, "-m", "pysph_edu", "explain"]
    for eq in ("eq1", "eq2", "eq5", "eq11", "eq12"):
        proc = subprocess.run(run + [eq], capture_output=True, text=True, timeout=60)
        assert proc.returncode == 0 and "no routine or equation" not in proc.stderr, eq
        assert proc.stdout.strip(), eq
    stage = subprocess.run(run + ["neighbour_search"], capture_output=True, text=True,
                           timeout=60)
    assert stage.returncode == 0
    assert {"direct_search", "grid_search", "neighbour_lists"} <= {
        line.split()[0] for line in stage.stdout.splitlines() if "(sph_search," in line}


def test_keys_per_problem_and_for_one_case() -> None:
    run = [sys.executable, "-m", "pysph_edu", "keys"]
    table = subprocess.run(run, capture_output=True, text=True, timeout=60).stdout
    fluid = table.split("== still_tank")[1]
    name_row = next(line for line in fluid.splitlines() if line.startswith("case.name"))
    assert "(required)" in name_row and "heat_plate" not in name_row
    assert "meaning" in table.splitlines()[1]
    one = subprocess.run(run + ["dam_break", "--set", "dx=0.009125"], capture_output=True,
                         text=True, timeout=60).stdout
    dx_row = next(line for line in one.splitlines() if line.startswith("geometry.dx"))
    assert "0.009125 *" in dx_row  # this case's value, marked as changed from the default


def test_the_demo_says_which_overrides_it_applies() -> None:
    from pysph_edu.figures import _overrides_text

    text = _overrides_text("still_tank_eos", {"dx": 0.02})
    assert text == "here dx = 0.02 (the case file: 0.01)"
    assert _overrides_text("heat_plate", {}) == ""


def test_a_routine_no_case_calls_is_shown_with_a_run_that_calls_it() -> None:
    # the suggested --set is seen to call the routine in a short run's record: a per-equation
    # term needs passes=per_equation, the Shepard density both cspm and summation
    by_name = {r.name: r for r in explain.routines()}
    assert explain.case_for_setting(by_name["artificial_viscosity"], "artificial_viscosity=true") \
        == ("still_tank", "--set artificial_viscosity=true --set passes=per_equation")
    name, options = explain.case_for_setting(by_name["shepard_density"],
                                             "cspm=true density=summation")
    assert name != "CASE" and options == "--set cspm=true --set density=summation"


def test_every_routine_a_case_calls_is_in_a_box_its_flowchart_lights() -> None:
    # explain --case and the flowchart read the same record: a routine of a stage whose
    # [routines] flag is off (step 9 of the isothermal fluids) would be listed in a grey box
    from pysph_edu import load_case
    from pysph_edu.case_files import bundled_cases

    for name in bundled_cases():
        case = load_case(name)
        for row in explain.record(case):
            stage = row["stage"]
            assert getattr(case.routines, stage, True), (name, row["routine"], stage)
