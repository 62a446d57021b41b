"""Figures a teacher puts on a slide: what each one shows, read back from the figure."""

from __future__ import annotations

from pathlib import Path

import pytest

import pysph_edu
from pysph_edu import explain, figures, plotting, plotting_fluid


@pytest.fixture
def captured(monkeypatch):
    """The figures the package draws, kept instead of (as well as) written."""
    kept = []

    def keep(fig, path):
        kept.append(fig)
        path.parent.mkdir(parents=True, exist_ok=True)
        return path

    monkeypatch.setattr(figures, "save_figure", keep)
    monkeypatch.setattr(plotting, "save_figure", keep)
    monkeypatch.setattr(plotting_fluid, "save_figure", keep)
    monkeypatch.setattr(explain, "save_figure", keep)
    return kept


def test_fig4_draws_every_kernel_with_its_own_line_style(captured, tmp_path: Path) -> None:
    figures.fig4_kernels(tmp_path)
    lines = captured[0].axes[0].get_lines()
    assert len(lines) == 5
    # the cubic spline and the new quartic overlap: only their dashes tell them apart
    assert len({str(line._unscaled_dash_pattern) for line in lines}) == 5


def test_fig7_keeps_its_tick_labels_apart(captured, tmp_path: Path) -> None:
    figures.fig7_supports(tmp_path)
    for ax in captured[0].axes:
        assert len(ax.get_xticks()) <= 6


def test_fig14_uses_a_uniform_map_and_one_y_axis(captured, tmp_path: Path) -> None:
    case = pysph_edu.load_case("dam_break", {"dx": 0.146 / 8, "t_end": 0.5})
    result = pysph_edu.run(case)
    plotting_fluid.plot_fig14(result, tmp_path / "f.png")
    fig = captured[0]
    panels = [ax for ax in fig.axes if ax.get_title().startswith("t = ")]
    assert len(panels) == 3
    assert panels[0].collections[0].get_cmap().name == "viridis"
    assert panels[0].yaxis.get_major_ticks()[0].label1.get_visible()
    for ax in panels[1:]:  # one y axis for the row: the others' labels would overlap
        assert not any(t.label1.get_visible() for t in ax.yaxis.get_major_ticks())
        assert ax.get_ylabel() == ""


def test_fig9_labels_its_isotherms_and_fig12_has_the_depth_profile(captured,
                                                                  tmp_path: Path) -> None:
    plate = pysph_edu.run(pysph_edu.load_case("heat_plate", {"particles_per_side": 20}))
    plotting.plot_fig9(plate, tmp_path / "f9.png")
    field = next(ax for ax in captured[0].axes if ax.get_title().startswith("(b)"))
    texts = [t.get_text() for t in field.texts]
    assert any(t.endswith("°C") for t in texts), texts
    tank = pysph_edu.run(pysph_edu.load_case("still_tank_eos", {"dx": 0.05, "t_end": 0.2}))
    plotting_fluid.plot_fig12(tank, tmp_path / "f12.png")
    profile = next(ax for ax in captured[1].axes if ax.get_title().startswith("(c) pressure"))
    assert "ρ0 g (H − y)" in [line.get_label() for line in profile.get_lines()]


def test_the_flowchart_names_the_routines_each_box_calls(captured, tmp_path: Path) -> None:
    explain.plot_flowchart(pysph_edu.load_case("dam_break"), tmp_path / "f.png")
    texts = " ".join(t.get_text() for t in captured[0].axes[0].texts)
    # the fused pass (the default): each box names the pair functions of its terms
    for name in ("wall_state", "grid_search", "continuity_pair", "density_diffusion_pair",
                 "pressure_pair", "add_gravity", "cfl_time_step", "momentum_balance"):
        assert name in texts
    assert "lennard_jones" not in texts  # type II layers alone, with the backstop
    boxes = [p for p in captured[0].axes[0].patches if hasattr(p, "get_x")]
    cspm = next(p for p in boxes if p.get_x() < 0.5)
    assert cspm.get_x() >= captured[0].axes[0].get_xlim()[0]  # inside the axes, not clipped
    explain.plot_flowchart(pysph_edu.load_case("dam_break", {"contour": True}), tmp_path / "g.png")
    texts = " ".join(t.get_text() for t in captured[1].axes[0].texts)
    assert "wall_state" in texts and "lennard_jones" in texts  # the contour line repels


def test_index_headings_are_sentences_and_there_is_an_html_page(tmp_path: Path) -> None:
    assert figures._heading("Fig. 2: one particle. More.") == "Fig. 2: one particle"
    figures.CAPTIONS.clear()
    figures.CAPTIONS["a.png"] = "Fig. 3: direct and grid search <find> the same pairs."
    page = figures.write_index_html(tmp_path / "index.html", [("run", "ref", "1 %", "within", 1.0)])
    text = page.read_text()
    assert "<img src='a.png'" in text and "&lt;find&gt;" in text and "<table>" in text
    assert "{'" not in text  # no Python dict reprs


def test_the_index_opens_with_what_ran_and_links_every_summary_and_table(tmp_path: Path) -> None:
    """index.md and index.html: the intro paragraph first, whole captions as headings (no
    "..."), a link to every summary.json and CSV below the folder, a small CSV as a table."""
    long = ("Fig. 9: " + "a caption whose first sentence is long, " * 4 + "and ends here. More.")
    figures.CAPTIONS.clear()
    figures.CAPTIONS["a.png"] = long
    figures.TABLE[:] = [("heat_plate", "series solution", "max 7.6 degC", "outside", 1.0)]
    (tmp_path / "heat_plate").mkdir()
    (tmp_path / "heat_plate" / "summary.json").write_text("{}")
    (tmp_path / "studies").mkdir()
    (tmp_path / "studies" / "boundaries.csv").write_text("boundary,n,mean\ntype1,50,0.867\n"
                                                         "type2,50,0.0036\n")
    (tmp_path / "fig4_kernels.csv").write_text("r\n" + "\n".join(map(str, range(100))) + "\n")
    md, page = figures.write_index(tmp_path, intro="What the demo ran: <everything>.")
    text, html_text = md.read_text(), page.read_text()
    assert text.splitlines()[2] == "What the demo ran: <everything>."
    intro = html_text.index("<p>What the demo ran: &lt;everything&gt;.</p>")
    assert intro < html_text.index("<h2>")
    heading = figures._heading(long)
    assert heading.endswith("and ends here") and "..." not in heading
    assert f"## {heading}" in text and f"<h2>{heading}</h2>" in html_text
    for link in ("heat_plate/summary.json", "studies/boundaries.csv", "fig4_kernels.csv"):
        assert f"]({link})" in text and f"href='{link}'" in html_text
    assert "| type2 | 50 | 0.0036 |" in text and "<td>0.0036</td>" in html_text
    assert "| 99 |" not in text  # a figure's long data file is linked, not shown
    # the comparison table says each run's verdict
    assert "| heat_plate | series solution | max 7.6 degC | outside | 1.0 |" in text
    assert "<th>verdict</th>" in html_text and "<td>outside</td>" in html_text


def _unlabelled(fig) -> list[str]:
    """The axes of a figure that show numbers along an axis without saying what they are."""
    fig.canvas.draw()  # the tick labels get their text when drawn
    missing = []
    for k, ax in enumerate(fig.axes):
        if not ax.axison or ax.get_label() == "<colorbar>":
            continue  # a diagram drawn without axes, or a colour bar (labelled by its own call)
        if not (ax.lines or ax.collections or ax.images or ax.patches or ax.containers):
            continue
        for name, axis, label in (("x", ax.xaxis, ax.get_xlabel()),
                                  ("y", ax.yaxis, ax.get_ylabel())):
            shown = axis.get_visible() and any(
                t.label1.get_visible() and t.label1.get_text() != ""
                for t in axis.get_major_ticks())
            if shown and not label.strip():
                missing.append(f"{k}:{ax.get_title()[:40]!r} has no {name} label")
    return missing


def _legends_on_data(fig) -> list[str]:
    """The legends drawn over a data point of their own axes (lines' vertices and scatter
    points, in display coordinates): where a legend hides what the figure shows."""
    import numpy as np

    fig.canvas.draw()
    found = []
    for k, ax in enumerate(fig.axes):
        legend = ax.get_legend()
        if legend is None:
            continue
        box = legend.get_window_extent()
        points = [line.get_transform().transform(line.get_xydata()) for line in ax.get_lines()
                  if line.get_visible() and len(line.get_xydata())]
        points += [c.get_offset_transform().transform(c.get_offsets())
                   for c in ax.collections if len(c.get_offsets())]
        if not points:
            continue
        xy = np.vstack(points)
        inside = int(np.count_nonzero((xy[:, 0] > box.x0) & (xy[:, 0] < box.x1)
                                      & (xy[:, 1] > box.y0) & (xy[:, 1] < box.y1)))
        if inside:
            found.append(f"{k}:{ax.get_title()[:40]!r}: its legend covers {inside} points")
    return found


def test_every_figure_of_the_demo_says_what_its_axes_are(captured, tmp_path: Path) -> None:
    """Each figure `make demo` draws, at test sizes: an axis that shows numbers has a label;
    fig. 2 counts the neighbours that `explain lattice` counts; the dam break's legend says
    the time shift as the console does."""
    for make in (figures.fig2_influence_domain, figures.fig3_search, figures.fig4_kernels,
                 figures.fig5_collision, figures.fig7_supports):
        make(tmp_path)
    title = captured[0].axes[0].get_title()
    case = pysph_edu.load_case("dam_break")
    reach = case.numerics.support_radius  # kh in dx: the lattice's neighbours inside it
    lattice = sum(1 for i in range(-9, 10) for j in range(-9, 10)
                  if 0 < i * i + j * j < reach**2)
    assert title.startswith(f"(a) {lattice} neighbours"), title
    results = {}
    for name, overrides in (("heat_plate", {"particles_per_side": 20}),
                            ("still_tank", {"dx": 0.05, "t_end": 0.2}),
                            ("still_tank_eos", {"dx": 0.05, "t_end": 0.2}),
                            ("dam_break", {"dx": 0.146 / 8, "t_end": 0.5})):
        results[name] = pysph_edu.run(pysph_edu.load_case(name, overrides))
        figures.draw_figures(results[name], tmp_path / name)
    assert len(captured) >= 12, len(captured)
    problems = [f"figure {k}: {m}" for k, fig in enumerate(captured) for m in _unlabelled(fig)]
    assert not problems, "\n".join(problems)
    covered = [f"figure {k}: {m}" for k, fig in enumerate(captured) for m in _legends_on_data(fig)]
    assert not covered, "\n".join(covered)
    shift = results["dam_break"].summary["front_best_shift_T"]
    said = f"T - {shift:.3f}"
    labels = [line.get_label() for fig in captured for ax in fig.axes for line in ax.get_lines()]
    assert any(said in label for label in labels), labels
    report = results["dam_break"].case.problem.report(results["dam_break"].summary)
    assert any(said in line for line in report.lines), report.lines


def test_the_plate_error_maps_show_the_interior_beside_the_corners(captured,
                                                                   tmp_path: Path) -> None:
    """A logarithmic colour scale beyond the stop rule's floor (linear within it), so that
    the interior's errors show beside the corners'; compare's maps are the same size."""
    from matplotlib.colors import SymLogNorm

    from pysph_edu.reference import stop_rule_floor

    runs = [pysph_edu.run(pysph_edu.load_case("heat_plate", {"particles_per_side": 20,
                                                             "cspm": cspm}))
            for cspm in (False, True)]
    plotting.plot_error_map(runs[0], tmp_path / "e.png")
    plotting.plot_compare_plate([("paper", runs[0]), ("cspm", runs[1])], tmp_path / "c.png")
    num = runs[0].case.numerics
    floor = stop_rule_floor(num.steady_tolerance, num.dt)
    assert abs(floor - 1e-6 / (2 * 3.141592653589793**2 * 1e-5)) < 1e-12  # 0.0051 degC
    single = captured[0].axes[0].images[0].norm
    assert isinstance(single, SymLogNorm) and single.linthresh == floor
    assert single.vmax == -single.vmin >= float(abs(runs[0].error).max())
    maps = [ax for ax in captured[1].axes if ax.images]
    assert len(maps) == 2
    widths = [ax.get_position().width for ax in maps]
    assert abs(widths[0] - widths[1]) < 1e-9, widths


def test_the_convergence_plot_labels_its_ticks_plainly(captured, tmp_path: Path) -> None:
    """Errors within a decade: at least three y tick labels per panel, written 0.9, not
    9 x 10^-1."""
    rows = [{"kernel": k, "particles_per_side": n, "mean_abs_error": m * 50 / n,
             "max_abs_error": 7.5 * (50 / n) ** 0.02}
            for k, m in (("cubic_spline", 0.87), ("quintic_spline", 0.81))
            for n in (50, 60, 70, 80, 90)]
    plotting.plot_convergence(rows, tmp_path / "c.png")
    fig = captured[0]
    fig.canvas.draw()
    for ax in fig.axes:
        labels = [t.get_text() for t in ax.get_yticklabels() if t.get_text()]
        inside = [t for t, v in zip(ax.get_yticklabels(), ax.get_yticks(), strict=True)
                  if t.get_text() and ax.get_ylim()[0] <= v <= ax.get_ylim()[1]]
        assert len(inside) >= 3, labels
        assert not any("times" in t or "^" in t for t in labels), labels


def test_fig9_writes_the_wall_temperatures_clear_of_the_particles(captured,
                                                                  tmp_path: Path) -> None:
    """Type II layers reach farther out than the type I line: the side temperatures sit
    beyond them, over no particle."""
    import numpy as np

    for boundary in ("type1", "type2"):
        plate = pysph_edu.run(pysph_edu.load_case("heat_plate", {"particles_per_side": 20,
                                                                 "boundary": boundary}))
        plotting.plot_fig9(plate, tmp_path / f"f9_{boundary}.png")
        fig = captured[-1]
        fig.canvas.draw()
        ax = fig.axes[0]
        xy = np.vstack([c.get_offset_transform().transform(c.get_offsets())
                        for c in ax.collections])
        texts = [t for t in ax.texts if t.get_text().endswith("°C")]
        assert len(texts) == 4
        for text in texts:
            box = text.get_window_extent()
            over = np.count_nonzero((xy[:, 0] > box.x0) & (xy[:, 0] < box.x1)
                                    & (xy[:, 1] > box.y0) & (xy[:, 1] < box.y1))
            assert over == 0, (boundary, text.get_text(), over)


def test_the_height_plot_names_the_returning_surge(captured, tmp_path: Path) -> None:
    """The back wall's height rises again late in the run: the figure says why (the surge
    thrown back by the far wall), and says nothing before it comes."""
    import numpy as np

    tau = np.linspace(0, 8, 81)
    height = np.maximum(0.292 * (1 - tau / 4), 0.02)
    assert plotting_fluid._surge_back(tau, height) is None      # drains, never rises
    height[75:] = 0.05                                     # 2.5 times its lowest: it is back
    assert plotting_fluid._surge_back(tau, height) == 75
    case = pysph_edu.load_case("dam_break", {"dx": 0.146 / 8, "t_end": 1.0, "output": False})
    result = pysph_edu.run(case)
    plotting_fluid.plot_front_and_height(result, tmp_path / "f.png")
    notes = [t.get_text() for ax in captured[0].axes for t in ax.texts]
    back = plotting_fluid._surge_back(result.history["t"] * np.sqrt(9.81 / 0.146),
                                result.history["height"])
    assert back is not None  # at a/8 too the surge is back at the wall before t = 1 s
    assert any("reflected" in n for n in notes), notes


def test_the_animations_show_the_water_large_and_each_tank_has_one(tmp_path: Path) -> None:
    """The GIF's frame is cropped to where the water goes (the dam break's walls are 6a high,
    the water stays lower), with the bed drawn, about 800 pixels wide; the still tanks get one
    too."""
    from PIL import Image

    case = pysph_edu.load_case("dam_break", {"dx": 0.146 / 8, "t_end": 0.3})
    result = pysph_edu.run(case, out_dir=tmp_path / "dam")
    files = sorted((tmp_path / "dam" / "snapshots").glob("step_*.npz"))
    fig, _, _ = plotting_fluid.animation_figure(result, files)
    ax = fig.axes[0]
    g = case.geometry
    assert g.column_height <= ax.get_ylim()[1] < 0.6 * g.tank_height
    bed = [line for line in ax.get_lines() if 0.0 in line.get_ydata()]
    assert bed and bed[0].get_zorder() > ax.collections[0].get_zorder()
    gif = plotting_fluid.animate(result, tmp_path / "dam.gif")
    with Image.open(gif) as im:
        assert im.size[0] >= 700 and im.n_frames == len(files)
    tank = pysph_edu.run(pysph_edu.load_case("still_tank_eos", {"dx": 0.05, "t_end": 0.3}),
                         out_dir=tmp_path / "tank")
    drawn = tank.case.problem.figures(tank, tmp_path / "tank")
    assert (tmp_path / "tank" / "still_tank_eos.gif") in drawn


def test_the_exact_flows_figures_say_what_their_axes_are(captured, tmp_path: Path) -> None:
    """The channels' profiles and the vortex's decay: every axis labelled, no legend on the
    data, one profile per compared time over its series."""
    for name, overrides in (("poiseuille", {"particles_across": 8, "t_end": 0.25,
                                            "figure_times": [0.045, 0.225]}),
                            ("couette", {"particles_across": 8, "t_end": 0.25,
                                         "figure_times": [0.045, 0.225]}),
                            ("taylor_green", {"nx": 16, "t_end": 0.2})):
        result = pysph_edu.run(pysph_edu.load_case(name, overrides))
        figures.draw_figures(result, tmp_path / name)
    assert len(captured) == 3
    problems = [f"figure {k}: {m}" for k, fig in enumerate(captured) for m in _unlabelled(fig)]
    assert not problems, "\n".join(problems)
    covered = [f"figure {k}: {m}" for k, fig in enumerate(captured) for m in _legends_on_data(fig)]
    assert not covered, "\n".join(covered)
    profiles = captured[0].axes[0]
    assert [ln.get_label() for ln in profiles.get_lines()][::2] == ["t = 0.045 s", "t = 0.225 s"]
