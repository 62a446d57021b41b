"""Poiseuille and Couette flow against their start-up series (Morris, Fox & Zhu 1997), small:
the error falls with refinement at every compared time, the moving wall drags the water,
and the periodic channel keeps its particles inside its box."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import pysph_edu
from pysph_edu.reference import channel_steady_speed, channel_velocity


def test_the_series_starts_from_rest_and_ends_in_the_steady_profiles() -> None:
    y = np.linspace(0.0, 1e-3, 41)
    for force, wall in ((1e-4, 0.0), (0.0, 1.25e-5)):
        v0 = channel_steady_speed(1e-3, 1e-6, force, wall)
        assert v0 == pytest.approx(1.25e-5, rel=1e-12)
        inside = channel_velocity(y[1:-1], 1e-5, 1e-3, 1e-6, force, wall)  # the walls: 0 and V
        assert np.abs(inside).max() <= 1e-3 * v0
        steady = force / 2e-6 * y * (1e-3 - y) + wall * y / 1e-3
        late = channel_velocity(y, 5.0, 1e-3, 1e-6, force, wall)
        assert np.abs(late - steady).max() <= 1e-12 * v0
    # the centre of the Poiseuille channel accelerates at F while the walls are far away
    assert channel_velocity(np.array([5e-4]), 1e-3, 1e-3, 1e-6, 1e-4, 0.0)[0] == \
        pytest.approx(1e-4 * 1e-3, rel=1e-6)


@pytest.mark.parametrize("flow", ["poiseuille", "couette"])
def test_the_error_against_the_series_falls_with_refinement(flow: str, tmp_path: Path) -> None:
    errors = {}
    for n in (8, 16):
        case = pysph_edu.load_case(flow, {"particles_across": n, "t_end": 0.25,
                                          "figure_times": [0.045, 0.225]})
        s = pysph_edu.run(case, out_dir=tmp_path / f"{flow}{n}").summary
        assert s["compared_times"] == [0.045, 0.225]
        assert s["max_velocity_error_rel"] == max(s["velocity_errors_rel"])
        assert s["density_deviation_max"] < 1e-4
        errors[n] = np.array(s["velocity_errors_rel"])
    assert np.all(errors[16] < errors[8] / 2.2), errors  # an order above 1.1 at both times
    assert errors[16].max() < 0.03


def test_the_moving_wall_drags_the_water_and_the_box_keeps_it(tmp_path: Path) -> None:
    case = pysph_edu.load_case("couette", {"particles_across": 8, "t_end": 0.5})
    result = pysph_edu.run(case, out_dir=tmp_path / "c")
    tank, nf = result.tank, result.tank.n_fluid
    y, vx = tank.x[:nf, 1], tank.v[:nf, 0]
    top, bottom = y > 0.75e-3, y < 0.25e-3
    assert vx[top].mean() > 2.5 * vx[bottom].mean() > 0
    assert np.all((tank.x[:nf, 0] >= 0) & (tank.x[:nf, 0] < tank.period[0]))
    assert result.summary["particles_outside"] == 0
    # the walls stand where they were, the upper ones moving at the wall speed
    assert np.all(tank.v[nf:][tank.x[nf:, 1] > 1e-3, 0] == case.physics.wall_speed)
    assert np.all(tank.v[nf:][tank.x[nf:, 1] < 0, 0] == 0.0)


def test_morris_eta_weakens_the_viscosity(tmp_path: Path) -> None:
    """Eq. (14)'s 1/(r^2 + eta^2) with Morris et al.'s eta^2 = 0.01 h^2: the steady Poiseuille
    profile comes out faster than the series (less drag), by more than with the case's 1e-4."""
    got = {}
    for eta2 in (0.01, 1e-4):
        case = pysph_edu.load_case("poiseuille", {"particles_across": 16, "t_end": 1.0,
                                                  "viscosity_eta2": eta2, "output": False,
                                                  "figure_times": [1.0]})
        result = pysph_edu.run(case, out_dir=tmp_path / f"e{eta2}")
        centre = result.summary
        got[eta2] = centre["final_velocity_error_rel"]
        nf = result.tank.n_fluid
        mid = np.abs(result.tank.x[:nf, 1] - 0.5e-3) < 0.6 * result.tank.dx
        assert result.tank.v[:nf][mid, 0].mean() > 1.25e-5 * (1 + 0.2 * got[eta2])
    assert got[0.01] > got[1e-4] + 0.005
