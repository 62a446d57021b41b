"""Every run says whether it is within its reference's tolerance (summary.json's ``verdict``),
with the tolerance and where it comes from; the exit status stays 0."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

import pysph_edu
from pysph_edu.experiments import experiments_disagreement
from pysph_edu.problems.base import VERDICTS, verdict, verdict_line


def test_the_verdict_says_within_outside_or_no_reference() -> None:
    assert verdict("e", 0.01, 0.02, "b")["verdict"] == "within"
    assert verdict("e", 0.02, 0.02, "b")["verdict"] == "within"
    assert verdict("e", 0.03, 0.02, "b")["verdict"] == "outside"
    assert verdict("e", None, 0.02, "b")["verdict"] == "no reference"
    assert verdict("e", math.nan, 0.02, "b")["verdict"] == "no reference"
    line = verdict_line(verdict("front_error_mean", 0.0894, 0.055, "the experiments", "%"))
    assert "outside" in line and "8.94 %" in line and "> 5.5 %" in line


def test_the_experiments_differ_by_what_the_notes_say() -> None:
    # Koshizuka & Oka against Martin & Moyce, measured as a run's front_error_mean is
    assert experiments_disagreement() == pytest.approx(0.0555, abs=0.001)


@pytest.mark.parametrize(("boundary", "expected"), [("type2", "within"), ("type1", "outside"),
                                                    ("reflection", "outside")])
def test_the_walls_that_no_sum_sees_are_outside(boundary: str, expected: str,
                                                tmp_path: Path) -> None:
    case = pysph_edu.load_case("still_tank_eos", {"dx": 0.05, "t_end": 0.5,
                                                  "boundary": boundary})
    s = pysph_edu.run(case, out_dir=tmp_path).summary
    assert s["verdict"] == expected, (s["verdict_value"], s["verdict_tolerance"])
    assert s["verdict_measure"] == "pressure_rms_error"
    assert s["verdict_tolerance"] == pytest.approx(0.5 * 0.05 / case.geometry.column_height)
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["verdict"] == expected and on_disk["verdict_basis"]


@pytest.mark.parametrize("boundary", ["type2", "type1"])
def test_the_modified_pressure_tank_has_no_verdict_it_cannot_fail(boundary: str,
                                                                 tmp_path: Path) -> None:
    # nothing moves under Batchelor's modified pressure, with any walls: 0 % by construction
    case = pysph_edu.load_case("still_tank", {"dx": 0.05, "t_end": 0.2, "boundary": boundary})
    s = pysph_edu.run(case, out_dir=tmp_path).summary
    assert s["pressure_rms_error"] < 1e-9
    assert s["verdict"] == "no reference" and "cannot fail" in s["verdict_basis"]


def test_every_run_prints_its_verdict_and_still_exits_0(tmp_path: Path) -> None:
    out = subprocess.run([sys.executable, "-m", "pysph_edu", "run", "taylor_green", "--set",
                          "nx=16", "--set", "t_end=0.2", "--no-figures", "--out",
                          str(tmp_path / "tg")], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    said = [line for line in out.stdout.splitlines() if line.strip().startswith("verdict:")]
    assert len(said) == 1 and ("within" in said[0] or "outside" in said[0])
    s = json.loads((tmp_path / "tg" / "summary.json").read_text())
    assert s["verdict"] in VERDICTS and s["verdict_tolerance"] == 0.02


def test_a_dam_break_that_stops_before_the_window_has_no_reference(tmp_path: Path) -> None:
    case = pysph_edu.load_case("dam_break", {"dx": 0.146 / 8, "t_end": 0.05})
    s = pysph_edu.run(case, out_dir=tmp_path).summary
    assert s["verdict"] == "no reference" and s["verdict_value"] is None
