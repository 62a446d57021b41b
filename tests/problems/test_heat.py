"""Section 5.1 end to end: the paper's numbers, type II virtual particles, CSPM, outputs."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import pysph_edu
from pysph_edu import load_case
from pysph_edu.problems import heat_plate as heat
from pysph_edu.study import convergence_jobs, mean_error_falls, run_many

EXACT_STOP = math.log(8000) / (2 * math.pi**2)  # 0.455 s


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory) -> heat.HeatResult:
    out = tmp_path_factory.mktemp("paper")
    return pysph_edu.run(load_case("heat_plate"), out_dir=out)


def test_paper_case_stops_at_0431s(paper_run) -> None:
    s = paper_run.summary
    assert s["stopped_by"] == "accuracy"
    assert s["t_end"] == pytest.approx(0.431, rel=0.01)
    assert s["last_change"] <= 1e-6


def test_paper_case_errors(paper_run) -> None:
    s = paper_run.summary
    x, y = s["max_abs_error_at"]
    assert y > 0.9 and (x < 0.1 or x > 0.9), "largest error next to a hot corner"
    assert s["mean_abs_error"] < 1.0
    assert 6.5 < s["max_abs_error"] < 8.5  # the paper's setting: about 7.6 degC
    err = paper_run.error
    assert np.abs(err).max() == pytest.approx(s["max_abs_error"])
    assert s["rms_error"] == pytest.approx(float(np.sqrt(np.mean(err**2))))


def test_paper_case_writes_summary_and_state(paper_run) -> None:
    out = Path(paper_run.out_dir)
    summary = json.loads((out / "summary.json").read_text())
    for key in ("case", "kernel", "particles", "steps", "t_end", "wall_time_s", "max_abs_error",
                "max_abs_error_at", "mean_abs_error", "rms_error"):
        assert key in summary
    assert summary["case"] == "heat_plate" and summary["particles"] == 2500
    assert summary["steps"] == paper_run.summary["steps"]
    final = np.load(out / "final.npz")
    assert final["temperature"].dtype == np.float64
    np.testing.assert_array_equal(final["temperature"], paper_run.temperature)
    snaps = sorted((out / "snapshots").glob("step_*.npz"))
    assert len(snaps) == 2 + summary["steps"] // 2000  # every 2000 steps, and the last one
    with np.load(snaps[-1]) as last:
        assert float(last["t"]) == pytest.approx(summary["t_end"])
        np.testing.assert_array_equal(last["temperature"], final["temperature"])
    assert not list(out.rglob("*.tmp"))


def test_type2_virtual_particles_match_the_series() -> None:
    s = pysph_edu.run(load_case("heat_plate", {"boundary": "type2"})).summary
    assert s["max_abs_error"] < 1.0
    assert s["mean_abs_error"] < 0.05
    assert s["t_end"] == pytest.approx(EXACT_STOP, rel=0.01)


def test_cspm_reduces_the_error_of_the_papers_setting(paper_run) -> None:
    s = pysph_edu.run(load_case("heat_plate", {"cspm": True})).summary
    assert s["mean_abs_error"] < 0.1 * paper_run.summary["mean_abs_error"]
    assert s["max_abs_error"] < paper_run.summary["max_abs_error"]


def test_virtual_particles_are_never_updated_and_real_ones_stay_in_range(paper_run) -> None:
    plate = paper_run.plate
    n = plate.n_real
    np.testing.assert_array_equal(paper_run.temperature[n:], plate.temperature[n:])
    assert paper_run.temperature[:n].min() >= 0.0
    assert paper_run.temperature[:n].max() <= 100.0


def test_grid_and_direct_search_give_the_same_run() -> None:
    base = load_case("heat_plate", {"particles_per_side": 16, "t_end": 0.02, "accuracy": False})
    a = pysph_edu.run(base.with_(search="direct"))
    b = pysph_edu.run(base.with_(search="grid"))
    assert a.summary["steps"] == b.summary["steps"] == 2000
    np.testing.assert_allclose(a.temperature, b.temperature, rtol=0, atol=1e-12)


def test_mean_error_falls_with_resolution_for_every_kernel_reduced() -> None:
    rows = run_many(convergence_jobs(load_case("heat_plate"), sizes=(16, 24, 32)), workers=2)
    assert len(rows) == 15
    assert all(mean_error_falls(rows).values()), rows


class _StepByStep(heat.PlateRun):
    """The plate one step per call, every stage from Python (the loop before it ran in
    Fortran between two records)."""

    def advance(self, clock) -> None:
        self._first_step(clock)


@pytest.mark.parametrize("changes", [{}, {"boundary": "type2"}, {"cspm": True},
                                     {"boundary": "type2", "laplacian": "consistent"},
                                     {"energy_equation": False, "accuracy": False},
                                     {"boundary_conditions": False, "accuracy": False},
                                     {"accuracy": False}])
def test_the_fortran_loop_between_records_is_the_step_by_step_loop_to_the_last_bit(
        changes: dict, monkeypatch) -> None:
    case = load_case("heat_plate", {"particles_per_side": 12, "t_end": 0.05, "every": 250,
                                    **changes})
    fast = pysph_edu.run(case)
    monkeypatch.setattr(case.problem, "start", lambda c: _StepByStep(c))
    slow = pysph_edu.run(case)
    assert fast.summary["steps"] == slow.summary["steps"] and fast.summary["steps"] > 300
    assert fast.temperature.tobytes() == slow.temperature.tobytes()
    assert fast.history.tobytes() == slow.history.tobytes()
    assert fast.summary["stopped_by"] == slow.summary["stopped_by"]
    assert "plate_time_steps" in {r["routine"] for r in fast.summary["routines_called"]}
