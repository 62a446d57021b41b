"""Kernels of Section 3: normalisation, shape and derivative, against formulas written here."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pysph_edu import kernel, support_factor
from pysph_edu._fortran import STATUS_BAD_ARGUMENT, core
from pysph_edu.kernels import KERNEL_IDS, kernel_name

NAMES = list(KERNEL_IDS)


def f_reference(name: str, q: np.ndarray) -> np.ndarray:
    """The un-normalised shape f(R) of each kernel, written independently of the Fortran."""
    if name == "lucy_quartic":
        return np.where(q < 1, (1 + 3 * q) * (1 - q) ** 3, 0.0)
    if name == "cubic_spline":
        return np.where(q < 1, 2 / 3 - q**2 + q**3 / 2, np.where(q < 2, (2 - q) ** 3 / 6, 0.0))
    if name == "new_quartic":
        return np.where(q < 2, 2 / 3 - 9 / 8 * q**2 + 19 / 24 * q**3 - 5 / 32 * q**4, 0.0)
    if name == "quintic_spline":
        p = lambda a: np.clip(a - q, 0, None) ** 5  # noqa: E731
        return p(3) - 6 * p(2) + 15 * p(1)
    if name == "wendland_quintic":
        return np.where(q < 2, (1 - q / 2) ** 4 * (2 * q + 1), 0.0)
    raise KeyError(name)


ALPHA_2D = {  # times h^2
    "lucy_quartic": 5 / math.pi,
    "cubic_spline": 15 / (7 * math.pi),
    "new_quartic": 15 / (7 * math.pi),
    "quintic_spline": 7 / (478 * math.pi),
    "wendland_quintic": 7 / (4 * math.pi),
}


def radial_integral(name: str, h: float, dim: int, n: int = 200_000) -> float:
    """Integral of W over its support in dim dimensions (midpoint rule in r)."""
    rmax = support_factor(name) * h
    r = (np.arange(n) + 0.5) * rmax / n
    w, _ = kernel(name, r, h, dim)
    shell = {1: 2.0, 2: 2 * math.pi * r, 3: 4 * math.pi * r**2}[dim]
    return float(np.sum(w * shell) * rmax / n)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_kernel_integrates_to_one(name: str, dim: int) -> None:
    assert radial_integral(name, h=0.37, dim=dim) == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("name", NAMES)
def test_kernel_matches_independent_formula_2d(name: str) -> None:
    h = 0.8
    r = np.linspace(0, support_factor(name) * h * 1.1, 501)
    w, _ = kernel(name, r, h, 2)
    expected = ALPHA_2D[name] / h**2 * f_reference(name, r / h)
    np.testing.assert_allclose(w, expected, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("name", [n for n in NAMES if n != "new_quartic"])
def test_kernel_non_negative_non_increasing_compact(name: str) -> None:
    h = 1.3
    k = support_factor(name)
    r = np.linspace(0, 1.2 * k * h, 4001)
    w, dwdr = kernel(name, r, h, 2)
    assert np.all(w >= 0)
    assert np.all(np.diff(w) <= 1e-15)
    assert np.all(dwdr <= 1e-15)
    assert np.all(w[r >= k * h] == 0) and np.all(dwdr[r >= k * h] == 0)
    assert w[0] > 0


def test_new_quartic_is_the_published_polynomial_with_its_small_negative_lobe() -> None:
    # Liu, Liu & Lam (2003): f(R) = (R - 2)^2 (1/6 + R/6 - 5 R^2/32), which is negative for
    # R0 < R < 2 with R0 = (1/6 + sqrt(1/36 + 5/48)) / (5/16) = 1.6957...
    h = 1.0
    r = np.linspace(0, 2.4, 24001)
    w, dwdr = kernel("new_quartic", r, h, 2)
    r0 = (1 / 6 + math.sqrt(1 / 36 + 5 / 48)) / (5 / 16)
    assert np.all(w[r < r0 - 1e-3] > 0) and np.all(w[(r > r0 + 1e-3) & (r < 2)] < 0)
    assert w.min() > -0.0025 * w[0]  # the dip is at most 0.25 % of W(0)
    assert np.all(dwdr[r < 1.8] <= 0)  # non-increasing up to its minimum at R = 1.8
    assert np.all(w[r >= 2] == 0)


@pytest.mark.parametrize("name", NAMES)
def test_derivative_matches_finite_difference(name: str) -> None:
    h = 0.5
    eps = 1e-6
    r = np.linspace(0.01, support_factor(name) * h - 0.01, 300)
    _, dwdr = kernel(name, r, h, 2)
    w_plus, _ = kernel(name, r + eps, h, 2)
    w_minus, _ = kernel(name, r - eps, h, 2)
    fd = (w_plus - w_minus) / (2 * eps)
    np.testing.assert_allclose(dwdr, fd, rtol=1e-5, atol=1e-6 * np.abs(dwdr).max())


def test_support_factors_are_the_papers() -> None:
    assert {n: support_factor(n) for n in NAMES} == {
        "lucy_quartic": 1, "cubic_spline": 2, "new_quartic": 2, "quintic_spline": 3,
        "wendland_quintic": 2}


def test_cubic_spline_values_by_hand() -> None:
    # W(0) = 15/(7 pi h^2) * 2/3 and W(h) = 15/(7 pi h^2) / 6 for h = 1
    w, dwdr = kernel("cubic_spline", [0.0, 1.0, 2.0], 1.0, 2)
    assert w[0] == pytest.approx(10 / (7 * math.pi), rel=1e-14)
    assert w[1] == pytest.approx(15 / (42 * math.pi), rel=1e-14)
    assert w[2] == 0.0
    assert dwdr[1] == pytest.approx(-0.5 * 15 / (7 * math.pi), rel=1e-14)


def test_aliases_and_errors() -> None:
    assert kernel_name("lucy") == "lucy_quartic"
    assert kernel_name("Wendland") == "wendland_quintic"
    with pytest.raises(ValueError, match="unknown kernel 'gauss'"):
        kernel_name("gauss")
    with pytest.raises(ValueError, match="h = -1.0: allowed a number > 0"):
        kernel("cubic_spline", [0.5], -1.0, 2)
    with pytest.raises(ValueError, match="dim = 4"):
        kernel("cubic_spline", [0.5], 1.0, 4)
    # the Fortran facade refuses them too, for a caller that skips the Python checks
    for h, dim in ((-1.0, 2), (1.0, 4), (float("nan"), 2)):
        *_, status = core.kernel(id=2, dim=dim, r=np.array([0.5]), h=h)
        assert status == STATUS_BAD_ARGUMENT


def test_kernel_returns_float64_with_input_shape() -> None:
    w, dwdr = kernel("cubic_spline", np.ones((3, 4), dtype=np.float32), 1.0)
    assert w.dtype == np.float64 and dwdr.dtype == np.float64
    assert w.shape == (3, 4)


def test_lattice_moments_of_the_notes_and_their_limit() -> None:
    from pysph_edu.kernels import lattice_moments

    # the figures of the notes to the paper: the cubic spline at h = 1.3 dx over-reads a
    # gradient on the lattice by 1 %, Wendland at 2 dx and the quintic spline at 1.2 dx do not
    s, m, n = lattice_moments("cubic_spline", 1.3)
    assert m == pytest.approx(1.0105, abs=5e-5) and n == 20
    assert lattice_moments("wendland_quintic", 2.0)[1] == pytest.approx(0.9992, abs=5e-5)
    assert lattice_moments("quintic_spline", 1.2)[1] == pytest.approx(0.9994, abs=5e-5)
    # a wide support samples the integrals well: both moments tend to 1
    for name in ("cubic_spline", "quintic_spline", "wendland_quintic"):
        s, m, _ = lattice_moments(name, 4.0)
        assert abs(s - 1) < 1e-3 and abs(m - 1) < 1e-3, name
    with pytest.raises(Exception, match="h_factor"):
        lattice_moments("cubic_spline", -1.0)


def test_lattice_moment_agrees_with_a_direct_sum() -> None:
    from pysph_edu.kernels import lattice_moments

    n = 8
    g = np.arange(-n, n + 1.0)
    xx, yy = np.meshgrid(g, g)
    r = np.hypot(xx, yy).ravel()
    sel = r > 0
    for name, h in (("cubic_spline", 1.3), ("wendland_quintic", 1.5), ("new_quartic", 1.2)):
        w, dwdr = kernel(name, r, h)
        s, m, _ = lattice_moments(name, h)
        assert s == pytest.approx(w.sum(), rel=1e-13)
        direct = np.sum(-xx.ravel()[sel] ** 2 * dwdr[sel] / r[sel])
        assert m == pytest.approx(direct, rel=1e-13)
