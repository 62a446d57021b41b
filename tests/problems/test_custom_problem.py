"""A student's problem in one file (examples/custom_problem/): it runs from any folder by its
case file alone, compares with its reference, draws its figure, converges; and a problem file
that is missing, lacks the class or does not satisfy the protocol is one line of error."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

import pysph_edu
from pysph_edu.errors import CaseError

REPO = Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "examples" / "custom_problem"


def test_the_rod_runs_from_another_folder_and_meets_its_series(tmp_path: Path) -> None:
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "pysph_edu", "run", str(EXAMPLE / "rod.toml"),
                           "--out", str(out)], capture_output=True, text=True, cwd=tmp_path,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["problem"] == "rod.py:HeatedRod"
    assert summary["reference"] == "Fourier series of the heated rod"
    assert 1e-4 < summary["max_abs_error"] < 0.2  # 40 particles: about 0.07 degC of 100
    # its own verdict against the series (0.5 % of the 100 degC between the ends)
    assert summary["verdict"] == "within" and summary["verdict_tolerance"] == 0.5
    assert (out / "rod.png").stat().st_size > 10_000
    assert [r["routine"] for r in summary["routines_called"]][:2] == ["build_rod",
                                                                      "mirror_temperature"]
    assert summary["case_file"] == str(EXAMPLE / "rod.toml")  # absolute: works from anywhere
    with pytest.raises(CaseError, match="reading a run folder never imports code"):
        _ = pysph_edu.load(out).result  # the folder alone never imports the rod's file
    again = pysph_edu.load(out, case=EXAMPLE / "rod.toml")  # its case file named again
    assert again.result.summary["max_abs_error"] == summary["max_abs_error"]
    redraw = subprocess.run([sys.executable, "-m", "pysph_edu", "figures", str(out), "--case",
                             summary["case_file"]], capture_output=True, text=True, timeout=300)
    assert redraw.returncode == 0 and "rod.png" in redraw.stdout, redraw.stderr


def test_the_rod_converges_at_second_order() -> None:
    errors = []
    for n, dt in ((20, 2e-4), (40, 5e-5)):
        case = pysph_edu.load_case(EXAMPLE / "rod.toml", {"particles": n, "dt": dt})
        errors.append(pysph_edu.run(case).summary["max_abs_error"])
    assert 3.0 < errors[0] / errors[1] < 5.0, errors  # dx^2 and dt ~ dx^2


def _case_with(tmp_path: Path, problem: str, code: str | None = None) -> Path:
    if code is not None:
        (tmp_path / "mine.py").write_text(code)
    path = tmp_path / "mine.toml"
    path.write_text(f'[case]\nname = "mine"\nproblem = "{problem}"\n')
    return path


@pytest.mark.parametrize(("problem", "code", "says"), [
    ("nowhere.py:Rod", None, "no file nowhere.py beside the case file"),
    ("mine.py:Rod", "class Other:\n    pass\n", "has no class Rod; its classes: Other"),
    ("mine.py:Rod", "class Rod:\n    name = 'rod'\n", "not a Problem"),
    ("mine.py:Rod", "raise ValueError('typo')\n", "fails to load: ValueError: typo"),
    ("heat_diffusio", None, "did you mean 'heat_diffusion'"),
])
def test_a_bad_problem_is_one_line(tmp_path: Path, problem: str, code: str | None,
                                   says: str) -> None:
    with pytest.raises(CaseError, match="case.problem") as err:
        pysph_edu.load_case(_case_with(tmp_path, problem, code))
    assert says in str(err.value) and "\n" not in str(err.value)


def test_the_example_touches_nothing_in_the_package() -> None:
    package = "".join(p.read_text() for p in (REPO / "pysph_edu").rglob("*.py"))
    assert not any(name in package for name in ("RodRun", "rod_series", "build_rod"))
    assert "from pysph_edu" in (EXAMPLE / "rod.py").read_text()
