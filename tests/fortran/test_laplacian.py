"""Beyond the paper's lattice: the consistent Laplacian, jittered plates and the transient
series that the plate's error is measured against."""

from __future__ import annotations

import numpy as np
import pytest

import pysph_edu
from pysph_edu.reference import hot_corners, plate_series_sides, plate_transient_sides
from pysph_edu.study import laplacian_errors, laplacian_study


def test_the_consistent_laplacian_is_exact_for_quadratics_on_a_jittered_lattice() -> None:
    for jitter in (0.1, 0.2):
        rows = {(r["operator"], r["field"]): r["error"] for r in laplacian_errors(20, jitter)}
        assert rows[("consistent", "quadratic")] <= 1e-10
        assert rows[("brookshaw", "quadratic")] > 1.0  # Eq. (13) off the lattice: O(1) wrong
        assert rows[("cspm", "quadratic")] > 1e-3      # CSPM fixes linear fields, not these


def test_the_consistent_laplacian_converges_where_eq13_does_not() -> None:
    rows = laplacian_study(sizes=(25, 50), jitters=(0.1,))
    order = {r["operator"]: r["order"] for r in rows if r["field"] == "smooth" and r["n"] == 50}
    error = {r["operator"]: r["error"] for r in rows if r["field"] == "smooth" and r["n"] == 50}
    assert order["consistent"] >= 1.0
    assert order["brookshaw"] < 0  # it gets worse as the lattice is refined
    assert error["consistent"] < 0.1 * error["cspm"] < 0.01 * error["brookshaw"]


def test_jitter_moves_the_real_particles_and_the_ghosts_mirror_them() -> None:
    case = pysph_edu.load_case("heat_plate", {"boundary": "type2", "jitter": 0.2,
                                              "particles_per_side": 10})
    plate = pysph_edu.problems.heat_plate.build_plate(case)
    lattice = pysph_edu.problems.heat_plate.build_plate(case.with_(jitter=0.0))
    moved = plate.x[: plate.n_real] - lattice.x[: plate.n_real]
    assert 0 < np.abs(moved).max() <= 0.2 * plate.dx
    ghosts, real = plate.x[plate.n_real:], plate.x[plate.mirror - 1]
    # across the left wall x -> -x, the bottom y -> -y, the right 2L - x, the top 2L - y
    for axis in (0, 1):
        out_low, out_high = ghosts[:, axis] < 0, ghosts[:, axis] > 1.0
        np.testing.assert_allclose(ghosts[out_low, axis], -real[out_low, axis], atol=1e-15)
        np.testing.assert_allclose(ghosts[out_high, axis], 2.0 - real[out_high, axis],
                                   atol=1e-15)
        inside = ~(out_low | out_high)
        np.testing.assert_allclose(ghosts[inside, axis], real[inside, axis], atol=1e-15)
    again = pysph_edu.problems.heat_plate.build_plate(case)
    np.testing.assert_array_equal(again.x, plate.x)  # seeded: the same particles every time


def test_the_transient_series_starts_at_t0_and_ends_at_the_steady_one() -> None:
    case = pysph_edu.load_case("heat_plate")
    x, y = np.array([0.5, 0.3, 0.7]), np.array([0.5, 0.8, 0.2])
    steady = plate_series_sides(x, y, t_top=100.0)
    np.testing.assert_allclose(plate_transient_sides(case, x, y, 50.0), steady, atol=1e-12)
    assert np.abs(plate_transient_sides(case, x, y, 0.0)).max() < 0.5  # T0 = 0, 400 terms
    # at the exact solution's stop time the centre is below 25 degC by the slowest mode's
    # amplitude, epsilon / (2 pi^2 dt) = 0.0051 degC (NOTES: what the stop rule leaves)
    centre = plate_transient_sides(case, np.array([0.5]), np.array([0.5]), 0.4553)[0]
    assert 25.0 - centre == pytest.approx(1e-6 / (2 * np.pi**2 * 1e-5), rel=0.02)


def test_the_plate_reports_its_hot_corners_apart() -> None:
    case = pysph_edu.load_case("heat_plate", {"search": "grid"})  # the paper's 50 per side
    s = pysph_edu.run(case).summary
    assert s["corner_max_abs_error"] == pytest.approx(s["max_abs_error"], rel=0.01)
    assert s["transient_interior_max_abs_error"] < s["corner_max_abs_error"]
    plate = pysph_edu.problems.heat_plate.build_plate(case)
    near = hot_corners(case, plate.x[: plate.n_real])
    assert near.any() and np.all(plate.x[: plate.n_real][near, 1] > 0.85)  # the top corners
