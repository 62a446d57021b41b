"""The series solution of Pletcher, Tannehill & Anderson for the plate."""

from __future__ import annotations

import numpy as np
import pytest

from pysph_edu.reference import plate_series, slowest_mode_stop_time


def test_centre_is_exactly_a_quarter_of_the_hot_side() -> None:
    assert plate_series(0.5, 0.5, terms=45) == pytest.approx(25.0, abs=1e-12)
    assert plate_series(1.0, 1.0, t_hot=60.0, length=2.0, terms=200) == pytest.approx(15.0,
                                                                                    abs=1e-12)


def test_four_rotated_problems_sum_to_the_hot_temperature(rng) -> None:
    x, y = rng.uniform(0.02, 0.98, size=(2, 500))
    top = plate_series(x, y, terms=2000)
    bottom = plate_series(x, 1 - y, terms=2000)
    left = plate_series(y, 1 - x, terms=2000)   # hot side at x = 0
    right = plate_series(1 - y, x, terms=2000)  # hot side at x = 1
    np.testing.assert_allclose(top + bottom + left + right, 100.0, atol=1e-6)


def test_symmetry_boundaries_and_no_overflow() -> None:
    x = np.linspace(0.05, 0.95, 19)
    np.testing.assert_allclose(plate_series(x, 0.3), plate_series(1 - x, 0.3), atol=1e-12)
    assert np.all(plate_series(x, 0.0) == 0.0)
    t = plate_series(0.3, 0.999, terms=100_000)  # sinh(1e5 pi) would overflow
    assert np.isfinite(t) and 95 < t < 100


def test_exact_stop_time_of_the_steady_rule() -> None:
    assert slowest_mode_stop_time(1e-6, 1e-5) == pytest.approx(np.log(8000) / (2 * np.pi**2))
    with pytest.raises(ValueError):
        plate_series(0.5, 0.5, terms=0)
