"""The teaching layer: figures hold what they show, VTK round-trips, the tutorial runs."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pysph_edu
from pysph_edu import figures
from pysph_edu.explain import plot_flowchart
from pysph_edu.kernels import KERNEL_IDS

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def section3(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("figs")
    for make in (figures.fig2_influence_domain, figures.fig3_search, figures.fig4_kernels,
                 figures.fig5_collision, figures.fig7_supports):
        assert make(out).stat().st_size > 10_000
    return out


def test_fig4_plots_kernels_that_integrate_to_one(section3: Path) -> None:
    data = np.genfromtxt(section3 / "fig4_kernels.csv", delimiter=",", names=True)
    r = data["r_over_kh"]  # each kernel at kh = 1: its support ends at r = 1
    for name in KERNEL_IDS:
        w = data[f"W_{name}"]
        integral = np.trapezoid(w * 2 * math.pi * r, r)
        assert integral == pytest.approx(1.0, abs=2e-3), name
        assert np.all(w[r >= 1.0] == 0) and w[0] > 0, name  # (the new quartic dips below 0
        #                                                      just inside its support)


def test_fig3_direct_and_grid_agree_and_the_grid_tests_fewer(section3: Path) -> None:
    info = json.loads((section3 / "fig3_search.json").read_text())
    assert info["same_pairs"] and info["pairs_grid"] > 100
    assert info["distance_checks_grid"] < 0.2 * info["distance_checks_direct"]


def test_fig5_two_reflections_bring_the_particle_back(section3: Path) -> None:
    c0, c1, cf, v = np.genfromtxt(section3 / "fig5_path.csv", delimiter=",", skip_header=1)
    assert np.all(c1 < 0) and np.all(cf > 0)
    np.testing.assert_allclose(cf, -c1)  # mirrored through both planes
    np.testing.assert_allclose(v, [1.0, 1.4])


def test_fig2_and_fig7(section3: Path) -> None:
    nb = np.genfromtxt(section3 / "fig2_neighbours.csv", delimiter=",", skip_header=1)
    from pysph_edu import load_case
    from pysph_edu.fluid import h_factor
    from pysph_edu.kernels import lattice_moments

    num = load_case("dam_break").numerics
    inside = lattice_moments(num.kernel, h_factor(num))[2]  # 44 at h = 2 dx
    # every lattice neighbour, plus at most the 4 on the rim (r = kh to round-off, W = 0)
    assert inside <= nb.shape[0] <= inside + 4
    assert np.all(np.diff(nb[np.argsort(nb[:, 1]), 2]) <= 1e-12)
    sums = json.loads((section3 / "fig7_supports.json").read_text())
    assert sums["complete"] == pytest.approx(1.0, abs=0.01)
    assert 0.25 < sums["truncated"] < 0.7


@pytest.mark.parametrize("suffix", ["png", "svg"])
def test_flowchart_from_the_case_file(tmp_path: Path, suffix: str) -> None:
    path = plot_flowchart(pysph_edu.load_case("heat_plate"), tmp_path / f"f.{suffix}")
    assert path.stat().st_size > 5_000


def test_vtk_is_read_back_by_meshio_and_equals_the_npz(tmp_path: Path) -> None:
    meshio = pytest.importorskip("meshio")
    case = pysph_edu.load_case("dam_break", {"dx": 0.0146, "t_end": 0.05, "format": "both"})
    pysph_edu.run(case, out_dir=tmp_path)
    run = pysph_edu.load(tmp_path)
    assert len(run) >= 3 and (tmp_path / "snapshots" / "series.pvd").is_file()
    snap = run[2]
    mesh = meshio.read(tmp_path / "snapshots" / "step_00002.vtu")
    np.testing.assert_array_equal(mesh.points[:, :2], snap["x"])
    np.testing.assert_array_equal(mesh.point_data["pressure"].ravel(), snap["p"])
    np.testing.assert_array_equal(mesh.point_data["density"].ravel(), snap["rho"])
    np.testing.assert_array_equal(mesh.point_data["velocity"][:, :2], snap["v"])
    np.testing.assert_array_equal(mesh.point_data["kind"].ravel(), snap["kind"])


def test_load_round_trips_a_run(tmp_path: Path) -> None:
    case = pysph_edu.load_case("heat_plate", {"particles_per_side": 12, "every": 500})
    result = pysph_edu.run(case, out_dir=tmp_path)
    run = pysph_edu.load(tmp_path)
    assert run.summary["steps"] == result.summary["steps"]
    np.testing.assert_array_equal(run.final["temperature"], result.temperature)
    np.testing.assert_array_equal(run[len(run) - 1]["temperature"].shape, (result.plate.n,))
    assert run.times[0] == 0.0 and np.all(np.diff(run.times) > 0)


TOGGLES = ROOT / "notebooks" / "04_toggles.py"
"""The notebook on the toggles, which a plain Python also runs as a script."""


def test_the_toggles_notebook_runs_as_a_script(tmp_path: Path) -> None:
    env = {**os.environ, "PYSPH_EDU_QUICK": "1", "PYSPH_EDU_OUT": str(tmp_path),
           "MPLBACKEND": "Agg"}
    proc = subprocess.run([sys.executable, str(TOGGLES)], capture_output=True, text=True,
                          timeout=300, env=env)
    assert proc.returncode == 0, proc.stderr
    assert "with CSPM" in proc.stdout and "artificial viscosity off" in proc.stdout
    assert (tmp_path / "cspm" / "summary.json").is_file()


def test_compare_command(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "pysph_edu", "compare", "heat_plate",
                           "--toggle", "cspm", "--set", "particles_per_side=12", "--out", "c"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "c" / "compare.png").stat().st_size > 10_000
    bad = subprocess.run([sys.executable, "-m", "pysph_edu", "compare", "heat_plate",
                          "--toggle", "kernel"], cwd=tmp_path, capture_output=True, text=True)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr


@pytest.mark.full
def test_figures_command_writes_every_figure_of_its_index(tmp_path: Path) -> None:
    index = figures.make_all(tmp_path, quick=True)
    text = index.read_text()
    images = [line.split("(")[-1].rstrip(")") for line in text.splitlines()
              if line.startswith("![")]
    expected = {"fig2_influence_domain.png", "fig3_search.png", "fig4_kernels.png",
                "fig5_collision.png", "fig7_supports.png", "heat_plate/fig9_heat_plate.png",
                "still_tank/fig11_initial.png", "still_tank/fig12_still_tank.png",
                "dam_break/fig14_dam_break.png", "dam_break/front_and_height.png",
                "flowchart_heat_plate.png", "flowchart_still_tank.png",
                "flowchart_dam_break.png", "convergence.png", "dam_break/dam_break.gif",
                "still_tank/still_tank.gif", "still_tank_eos/still_tank_eos.gif"}
    assert expected <= set(images)
    for name in images:
        assert (tmp_path / name).stat().st_size > 10_000, name
    assert "| dam_break | Martin & Moyce |" in text


def test_the_tutorial_as_a_notebook_keeps_its_backend(tmp_path: Path) -> None:
    # a notebook sets its (inline) backend before importing anything; "svg" stands in for it
    code = ("import matplotlib; matplotlib.use('svg'); import runpy; "
            f"runpy.run_path({str(TOGGLES)!r}, run_name='__main__'); "
            "import matplotlib.pyplot as plt; print('backend', matplotlib.get_backend())")
    env = {**os.environ, "PYSPH_EDU_QUICK": "1", "PYSPH_EDU_OUT": str(tmp_path)}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=600, env=env)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "backend svg"
    assert (tmp_path / "plain" / "summary.json").is_file()  # the notebook ran to its end


def test_load_gives_one_set_of_names_slices_and_a_short_repr(tmp_path: Path) -> None:
    import pysph_edu

    case = pysph_edu.load_case("still_tank_eos", {"dx": 0.05, "t_end": 0.1, "interval": 0.05})
    pysph_edu.run(case.with_(format="npz"), out_dir=tmp_path / "npz")
    pysph_edu.run(case.with_(format="vtk"), out_dir=tmp_path / "vtk")
    a, b = pysph_edu.load(tmp_path / "npz"), pysph_edu.load(tmp_path / "vtk")
    assert len(a) == len(b) == 3
    for i in range(3):
        assert set(a[i]) == set(b[i]) == {"t", "x", "v", "rho", "p", "kind", "id"}
        for k in a[i]:
            assert a[i][k].shape == b[i][k].shape, k
            np.testing.assert_array_equal(a[i][k], b[i][k])
    part = a[1:3]
    assert isinstance(part, list) and len(part) == 2
    np.testing.assert_array_equal(part[0]["x"], a[1]["x"])
    assert len(repr(a)) < 200 and "\n" not in repr(a) and "3 snapshots" in repr(a)
    assert "<table>" in a._repr_html_()


def test_plot_returns_the_figures_for_a_notebook(tmp_path: Path) -> None:
    from matplotlib.figure import Figure

    import pysph_edu

    result = pysph_edu.run(pysph_edu.load_case("heat_plate", {"particles_per_side": 12}))
    figs = pysph_edu.plot(result)
    assert len(figs) == 2 and all(isinstance(f, Figure) for f in figs)
    assert figs[0].axes[0].get_title().startswith("(a) t = 0")
    assert not list(tmp_path.iterdir())  # nothing written
