"""The Laplacian of Eq. (13), its CSPM correction, the Euler step and the accuracy test."""

from __future__ import annotations

import numpy as np
import pytest

from pysph_edu._fortran import core
from pysph_edu.kernels import KERNEL_IDS, pair_kernels
from pysph_edu.search import _find_pairs_fortran, neighbour_lists

from .conftest import lattice


def operator(x: np.ndarray, dx: float, kernel: str = "cubic_spline", kh: float = 2.5):
    """Neighbour lists, F_ab and Laplacian weights for a lattice of volume dx^2 per particle."""
    x = np.ascontiguousarray(x)
    r_cut = kh * dx
    h = r_cut / core.kernel_support(KERNEL_IDS[kernel])
    pi, pj = _find_pairs_fortran(x, r_cut, "grid")
    lists = neighbour_lists(pi, pj, x.shape[0])
    v = np.full(x.shape[0], dx * dx)
    _, f = core.neighbour_kernel_values(KERNEL_IDS[kernel], x.T, h, lists.start, lists.neighbour)
    c = core.heat_laplacian_weights(v, lists.start, lists.neighbour, f)
    return lists, v, f, c


def interior(x: np.ndarray, margin: float) -> np.ndarray:
    lo, hi = x.min(0) + margin, x.max(0) - margin
    return np.all((x > lo) & (x < hi), axis=1)


def test_laplacian_of_r_squared_is_four_at_interior_particles() -> None:
    dx = 0.02
    x = lattice(40, dx)
    lists, v, f, c = operator(x, dx)
    field = (x**2).sum(1)
    lap = core.temperature_laplacian(field, lists.start, lists.neighbour, c)
    inside = interior(x, 2.5 * dx)
    assert inside.sum() > 900
    np.testing.assert_allclose(lap[inside], 4.0, rtol=0.01)


def test_laplacian_of_a_linear_field_vanishes_inside_and_not_at_the_edge() -> None:
    dx = 0.1
    x = lattice(20, dx)
    lists, v, f, c = operator(x, dx)
    field = 3.0 * x[:, 0] - 2.0 * x[:, 1] + 1.0
    lap = core.temperature_laplacian(field, lists.start, lists.neighbour, c)
    inside = interior(x, 2.5 * dx)
    assert np.abs(lap[inside]).max() < 1e-9
    assert np.abs(lap[~inside]).max() > 1.0  # the truncated support of Fig. 7b


def test_cspm_weights_fix_linear_fields_everywhere_and_quadratics_inside() -> None:
    dx = 0.05
    x = lattice(16, dx)
    lists, v, f, c = operator(x, dx)
    c_star, status = core.cspm_weights(x.T, v, lists.start, lists.neighbour, f, c)
    assert status == 0
    edge = ~interior(x, 2.5 * dx)

    linear = 1.0 + 2.0 * x[:, 0] - x[:, 1]  # lap = 0
    plain = core.temperature_laplacian(linear, lists.start, lists.neighbour, c)
    corrected = core.temperature_laplacian(linear, lists.start, lists.neighbour, c_star)
    assert np.abs(plain[edge]).max() > 10.0  # Eq. (13) at the truncated support (Fig. 7b)
    assert np.abs(corrected).max() < 1e-9

    quadratic = 0.5 * (x**2).sum(1)  # lap = 2
    plain = core.temperature_laplacian(quadratic, lists.start, lists.neighbour, c)
    corrected = core.temperature_laplacian(quadratic, lists.start, lists.neighbour, c_star)
    np.testing.assert_allclose(corrected[~edge], 2.0, rtol=1e-9)
    assert np.abs(corrected - 2.0).max() < 0.2 * np.abs(plain - 2.0).max()


def test_euler_step_updates_the_callers_array_in_place() -> None:
    t = np.zeros(5)
    lap = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    out = core.heat_euler_step(0.1, 2.0, lap, t)
    np.testing.assert_allclose(t, [0.2, 0.4, 0.6, 0.8, 1.0])  # the update arrived
    assert np.shares_memory(out, t)
    view = np.zeros(8)[:5]
    core.heat_euler_step(1.0, 1.0, lap, view)
    np.testing.assert_allclose(view, lap)


def test_euler_is_first_order_and_exact_for_a_constant_rate() -> None:
    # constant rate: q(t) = c t exactly (order 1 integrates t^1 exactly)
    q = np.zeros(1)
    for _ in range(1000):
        core.heat_euler_step(1e-3, 1.0, np.array([2.5]), q)
    assert q[0] == pytest.approx(2.5, rel=1e-12)

    # dq/dt = -q: the error at t = 1 halves when dt halves
    def error(dt: float) -> float:
        q = np.ones(1)
        for _ in range(round(1 / dt)):
            core.heat_euler_step(dt, 1.0, -q.copy(), q)
        return abs(q[0] - np.exp(-1.0))

    ratio = error(1e-2) / error(5e-3)
    assert ratio == pytest.approx(2.0, rel=0.02)


def test_steady_change_is_dt_alpha_max_abs_lap_and_nan_is_never_steady() -> None:
    lap = np.array([0.5, -3.0, 2.0])
    assert core.steady_change(1e-5, 2.0, lap) == pytest.approx(6e-5, rel=1e-14)
    assert np.isnan(core.steady_change(1e-5, 1.0, np.array([1.0, np.nan, 0.0])))


def test_dt_limit_is_the_gershgorin_bound() -> None:
    dx = 0.02
    x = lattice(12, dx)
    lists, v, f, c = operator(x, dx)
    d = np.array([np.abs(c[lists.start[a] - 1 : lists.start[a + 1] - 1]).sum()
                  for a in range(x.shape[0])])
    assert core.heat_dt_limit(0.5, lists.start, c) == pytest.approx(1 / (0.5 * d.max()), rel=1e-14)


def test_mirror_temperatures_antisymmetric_and_corners() -> None:
    t = np.array([10.0, 20.0, 30.0])
    mirror = np.array([1, 2, 3], dtype=np.int32)
    t_wall = np.array([100.0, 0.0, 0.0])
    corner = np.array([0, 0, 1], dtype=np.int32)
    np.testing.assert_allclose(core.mirror_temperatures(t, mirror, t_wall, corner),
                               [190.0, -20.0, 30.0])


def test_every_returned_array_is_float64() -> None:
    dx = 0.1
    x = lattice(6, dx)
    lists, v, f, c = operator(x, dx)
    w, dwdr, _ = core.kernel_values(2, 2, np.linspace(0, 1, 7), 0.5)
    w_pairs, f_pairs = pair_kernels(2, x.T, 0.1, *_find_pairs_fortran(x, 0.25, "grid"))
    lap = core.temperature_laplacian(x[:, 0].copy(), lists.start, lists.neighbour, c)
    c_star, _ = core.cspm_weights(x.T, v, lists.start, lists.neighbour, f, c)
    ghosts = core.mirror_temperatures(np.ones(3), np.array([1, 2], dtype=np.int32),
                                      np.zeros(2), np.zeros(2, dtype=np.int32))
    for arr in (w, dwdr, w_pairs, f_pairs, f, c, lap, c_star, ghosts):
        assert arr.dtype == np.float64
    assert isinstance(core.steady_change(1.0, 1.0, lap), float)
