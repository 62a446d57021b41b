"""Fluid routines through the wrapper: density, pressure, viscosity, walls, time step."""

from __future__ import annotations

import numpy as np
import pytest

from pysph_edu._fortran import core
from pysph_edu.kernels import KERNEL_IDS, kernel, pair_kernels
from pysph_edu.search import _find_pairs_fortran

from .conftest import lattice


def pairs_and_kernels(x: np.ndarray, h: float, name: str = "cubic_spline"):
    x = np.ascontiguousarray(x)
    pi, pj = _find_pairs_fortran(x, 2 * h, "grid")
    w, f = pair_kernels(KERNEL_IDS[name], x.T, h, pi, pj)
    return pi, pj, w, f


def test_summation_density_of_a_uniform_lattice_is_rho0() -> None:
    dx, rho0 = 0.01, 1000.0
    x = lattice(30, dx)
    h = 1.3 * dx
    pi, pj, w, f = pairs_and_kernels(x, h)
    m = np.full(x.shape[0], rho0 * dx * dx)
    w0, _ = kernel("cubic_spline", [0.0], h)
    rho = core.summation_rho(m, float(w0[0]), pi, pj, w)
    inside = np.all((x > 3 * dx) & (x < x.max(0) - 3 * dx), axis=1)
    # the lattice sum of the cubic spline at h = 1.3 dx is 1 to within 0.5 %
    np.testing.assert_allclose(rho[inside], rho0, rtol=5e-3)
    assert np.ptp(rho[inside]) < 1e-9 * rho0  # and the same at every interior particle
    edge = np.any((x < 0.5 * dx) | (x > x.max(0) - 0.5 * dx), axis=1)  # the outer row
    assert rho[edge].max() < 0.8 * rho0  # the truncated support at the edges (Fig. 7b)
    shepard = core.shepard_rho(m, np.full_like(m, rho0), float(w0[0]), pi, pj, w)
    np.testing.assert_allclose(shepard, rho0, rtol=1e-12)  # CSPM: exact for a uniform fluid


def test_uniform_pressure_gives_no_force_inside() -> None:
    dx = 0.01
    x = lattice(24, dx)
    pi, pj, w, f = pairs_and_kernels(x, 1.3 * dx)
    n = x.shape[0]
    m, rho, p = np.full(n, 0.1), np.full(n, 1000.0), np.full(n, 5.0e4)
    dvdt = np.zeros((n, 2))
    core.pressure_force(m, rho, p, x.T, pi, pj, f, dvdt.T)
    inside = np.all((x > 3 * dx) & (x < x.max(0) - 3 * dx), axis=1)
    edge_push = np.abs(dvdt[~inside]).max()
    assert edge_push > 1.0  # the update arrived, and the edges feel the missing neighbours
    assert np.abs(dvdt[inside]).max() < 1e-9 * edge_push


def test_pair_forces_conserve_momentum_in_an_isolated_cloud(rng) -> None:
    n, h = 300, 0.05
    x = rng.uniform(0, 0.5, size=(n, 2))
    v = rng.normal(size=(n, 2))
    m = rng.uniform(0.5, 1.5, size=n)
    rho = rng.uniform(900, 1100, size=n)
    p = rng.uniform(-1e3, 1e4, size=n)
    pi, pj, w, f = pairs_and_kernels(x, h)
    dvdt = np.zeros((n, 2))
    core.pressure_force(m, rho, p, x.T, pi, pj, f, dvdt.T)
    core.artificial_force(m, rho, 30.0, 0.1, 0.1, h, x.T, v.T, pi, pj, f, dvdt.T)
    core.morris_force(m, rho, 1e-3, h, x.T, v.T, pi, pj, f, dvdt.T)
    total = (m[:, None] * dvdt).sum(0)
    scale = np.abs(m[:, None] * dvdt).sum()
    assert scale > 1.0
    assert np.abs(total).max() < 1e-13 * scale
    drho = core.continuity(m, x.T, v.T, pi, pj, f)
    assert drho.dtype == np.float64 and np.isfinite(drho).all()


def test_lennard_jones_is_zero_beyond_r0_and_repulsive_inside() -> None:
    r0, d = 0.01, 10.0
    wall = np.array([[0.0, 0.0]])
    for r, sign in ((0.5 * r0, 1.0), (0.9 * r0, 1.0), (1.0 * r0, 0.0), (1.5 * r0, 0.0)):
        x = np.vstack([[0.0, r], wall])
        dvdt = np.zeros((2, 2))
        core.lj_force(d, r0, x.T, np.array([1], np.int32), np.array([2], np.int32), 1, dvdt.T)
        q = r0 / r
        expected = d * (q**12 - q**4) / r if r < r0 else 0.0
        assert dvdt[0, 1] == pytest.approx(expected, rel=1e-12, abs=1e-300)
        assert np.sign(dvdt[0, 1]) == sign and dvdt[0, 0] == 0.0
        assert np.all(dvdt[1] == 0.0)  # the virtual particle does not move


def test_reflection_off_two_planes_in_one_step() -> None:
    # Fig. 5: a particle that would end at C1 beyond the corner of two walls
    normals = np.array([[1.0, 0.0], [0.0, 1.0]]).T.copy(order="F")  # x >= 0 and y >= 0
    offsets = np.zeros(2)
    x = np.array([[-0.2, -0.1]])
    v = np.array([[-1.0, -2.0]])
    _, _, bounces = core.reflect(normals, offsets, 1.0, x.T, v.T)
    np.testing.assert_allclose(x, [[0.2, 0.1]])
    np.testing.assert_allclose(v, [[1.0, 2.0]])
    assert bounces == 2


def test_tait_round_trip_and_time_step() -> None:
    rho = np.linspace(990.0, 1010.0, 11)
    b = 1000.0 * 20.0**2 / 7.0
    p = core.tait_eos(rho, 1000.0, b, 7.0)
    assert p[5] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(core.tait_rho(p, 1000.0, b, 7.0), rho, rtol=1e-14)
    v = np.array([[0.0, 3.0], [1.0, 0.0]])
    a = np.array([[0.0, -9.81], [0.0, 0.0]])
    dt, limit = core.cfl_dt(0.2, 0.01, 20.0, 0.0, v.T, a.T)
    assert dt == pytest.approx(0.2 * 0.01 / 23.0) and limit == 1


def test_adami_wall_pressure_extends_hydrostatics() -> None:
    dx, rho0, g, depth = 0.01, 1000.0, 9.81, 0.2
    xs = (np.arange(30) + 0.5) * dx
    fluid = np.array([(x, y) for y in (np.arange(20) + 0.5) * dx for x in xs])
    wall = np.array([(x, -(k + 0.5) * dx) for k in range(3) for x in xs])
    x = np.ascontiguousarray(np.vstack([fluid, wall]))
    nf = fluid.shape[0]
    h = 1.3 * dx
    pi, pj, w, f = pairs_and_kernels(x, h)
    rho = np.full(x.shape[0], rho0)
    p = np.zeros(x.shape[0])
    p[:nf] = rho0 * g * (depth - fluid[:, 1])
    v = np.zeros_like(x)
    b = rho0 * 20.0**2 / 7.0
    core.adami_walls(nf, rho0, b, 7.0, np.array([0.0, -g]), 0, x.T, v.T, rho, p, pi, pj, w)
    # the wall particles within the support of the fluid (the third layer is not)
    middle = (wall[:, 0] > 5 * dx) & (wall[:, 0] < 25 * dx) & (wall[:, 1] > -2 * dx)
    expected = rho0 * g * (depth - wall[middle, 1])
    np.testing.assert_allclose(p[nf:][middle], expected, rtol=1e-3)
    assert np.all(rho[nf:][middle] > rho0)
    assert np.all(p[nf:][wall[:, 1] < -2 * dx] == 0.0)  # no fluid around: P = 0
