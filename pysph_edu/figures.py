"""`pysph-edu figures`: every figure of the paper that has content, with an index page.

Figures 2, 3, 4, 5 and 7 illustrate Section 3 with the package's own routines
(search, kernels, wall collisions); Figures 9 to 15 come from runs of the
three cases. Each figure is written with the numbers it shows (CSV or JSON),
so that a test can check the picture holds what its caption claims.
"""

from __future__ import annotations

import html
import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from ._fortran import KIND_REAL, core
from .driver import run_or_stop
from .explain import plot_flowchart
from .kernels import KERNEL_IDS, KERNEL_TITLES, kernel, support_factor
from .output import write_json, write_text
from .plotting import plot_convergence, save_figure, subplots
from .problems import BUNDLED, load_case
from .problems.base import DemoRun
from .progress import bar_wanted, say
from .report import print_summary, reference_line
from .results import figures as draw_figures
from .search import find_pairs
from .study import (
    LAPLACIAN_SIZES,
    convergence_jobs,
    laplacian_study,
    plot_laplacian_study,
    run_many,
)

CAPTIONS: dict[str, str] = {}

TABLE: list[tuple[str, str, str, str, float]] = []
"""The comparison with the references of the last ``make_all``: (run, reference, error
figures, verdict, wall time in s), one row per run."""


def _caption(name: str, text: str) -> None:
    CAPTIONS[name] = text


def fig2_influence_domain(out: Path) -> Path:
    """Fig. 2: a particle, its influence domain of radius kh and its neighbours, in the
    paper's last case (Sect. 5.3), as the paper draws it."""
    from matplotlib.patches import Circle  # here: not at the command's start-up
    case = load_case(demo_runs()[-1].case)
    start = case.problem.start(case).snapshot()  # steps 1 and 2: the particles at t = 0
    x = start["x"][start["kind"] == KIND_REAL]
    r_cut = case.numerics.support_radius * case.geometry.dx  # kh
    h = r_cut / support_factor(case.numerics.kernel)
    i, j = find_pairs(x, r_cut, "grid")
    a = int(np.argmin(np.sum((x - [0.07, 0.15]) ** 2, axis=1)))
    nb = np.concatenate([j[i == a], i[j == a]])
    r = np.linalg.norm(x[nb] - x[a], axis=1)
    w, _ = kernel(case.numerics.kernel, r, h)
    fig, (ax, bx) = subplots(1, 2, figsize=(11, 4.8))
    ax.scatter(x[:, 0], x[:, 1], s=4, c="0.75")
    ax.scatter(x[nb, 0], x[nb, 1], s=14, c=w, cmap="viridis")
    ax.plot(*x[a], "r*", ms=12)
    ax.add_patch(Circle(tuple(x[a]), r_cut, fill=False, color="r"))
    ax.set_xlim(x[a, 0] - 3 * r_cut, x[a, 0] + 3 * r_cut)
    ax.set_ylim(x[a, 1] - 3 * r_cut, x[a, 1] + 3 * r_cut)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    # on the lattice the four particles at exactly kh are in or out of the search by
    # round-off, and weigh nothing there (W(kh) = 0): count them apart, so that the count
    # is the lattice's, as `explain lattice` gives it
    inside = int(np.count_nonzero(r < r_cut * (1.0 - 1.0e-9)))
    edge = f"\n(+{nb.size - inside} at r = kh by round-off, W = 0)" if nb.size > inside else ""
    ax.set_title(f"(a) {inside} neighbours within kh = {r_cut * 1e3:.1f} mm{edge}")
    rr = np.linspace(0, r_cut, 200)
    ww, _ = kernel(case.numerics.kernel, rr, h)
    bx.plot(rr * 1e3, ww, "k-", label=f"W(r, h), {case.numerics.kernel}")
    bx.plot(r * 1e3, w, "o", label="the neighbours of a")
    bx.set_xlabel("r (mm)")
    bx.set_ylabel("W (1/m²)")
    bx.set_title("(b) the weight W of each neighbour")
    bx.legend()
    np.savetxt(out / "fig2_neighbours.csv", np.column_stack([nb, r, w]), delimiter=",",
               header="neighbour,r,W", comments="")
    _caption("fig2_influence_domain.png", "Fig. 2: influence domain of one particle of the "
             "dam-break column (radius kh) and the kernel weights of its neighbours.")
    return save_figure(fig, out / "fig2_influence_domain.png")


def fig3_search(out: Path) -> Path:
    """Fig. 3: direct search against the grid (cell linked list) on the same particles."""
    from matplotlib.patches import Circle, Rectangle  # here: not at the command's start-up
    rng = np.random.default_rng(3)
    x = rng.uniform(0, 1, size=(400, 2))
    r_cut = 0.12
    direct = set(zip(*(a.tolist() for a in find_pairs(x, r_cut, "direct")), strict=True))
    grid = set(zip(*(a.tolist() for a in find_pairs(x, r_cut, "grid")), strict=True))
    cells = np.floor(x / r_cut).astype(int)
    n_cells = cells.max(0) + 1
    counts = np.zeros(tuple(n_cells), dtype=int)
    np.add.at(counts, (cells[:, 0], cells[:, 1]), 1)
    grid_checks = 0
    for cx in range(n_cells[0]):
        for cy in range(n_cells[1]):
            around = counts[max(cx - 1, 0):cx + 2, max(cy - 1, 0):cy + 2].sum()
            grid_checks += counts[cx, cy] * (around - 1)
    grid_checks //= 2
    direct_checks = x.shape[0] * (x.shape[0] - 1) // 2
    a = int(np.argmin(np.sum((x - 0.5) ** 2, axis=1)))
    fig, (ax, bx) = subplots(1, 2, figsize=(11, 5.2))
    for panel in (ax, bx):
        panel.scatter(x[:, 0], x[:, 1], s=5, c="0.6")
        nb = [j for i, j in grid if i == a] + [i for i, j in grid if j == a]
        panel.scatter(x[nb, 0], x[nb, 1], s=18, c="tab:blue")
        panel.plot(*x[a], "r*", ms=12)
        panel.add_patch(Circle(tuple(x[a]), r_cut, fill=False, color="r"))
        panel.set_aspect("equal")
        panel.set_xlabel("x (in units of the square's side)")
        panel.set_ylabel("y")
    for k in range(x.shape[0]):
        ax.plot([x[a, 0], x[k, 0]], [x[a, 1], x[k, 1]], color="0.85", lw=0.3, zorder=0)
    ax.set_title(f"(a) direct: every pair tested, {direct_checks:,} distances")
    cx, cy = cells[a]
    for gx in range(n_cells[0] + 1):
        bx.axvline(gx * r_cut, color="0.8", lw=0.5)
    for gy in range(n_cells[1] + 1):
        bx.axhline(gy * r_cut, color="0.8", lw=0.5)
    bx.add_patch(Rectangle(((cx - 1) * r_cut, (cy - 1) * r_cut), 3 * r_cut, 3 * r_cut,
                               color="tab:orange", alpha=0.25))
    bx.set_xlim(0, 1)
    bx.set_ylim(0, 1)
    bx.set_title(f"(b) grid of cells kh wide: 9 cells tested, ~{grid_checks:,} distances")
    write_json(out / "fig3_search.json", {
        "particles": int(x.shape[0]), "r_cut": r_cut, "pairs_direct": len(direct),
        "pairs_grid": len(grid), "same_pairs": direct == grid,
        "distance_checks_direct": direct_checks, "distance_checks_grid": int(grid_checks)})
    _caption("fig3_search.png", f"Fig. 3: direct and grid search find the same {len(grid)} "
             f"pairs among 400 particles; the grid tests {grid_checks:,} distances instead of "
             f"{direct_checks:,}.")
    return save_figure(fig, out / "fig3_search.png")


def fig4_kernels(out: Path) -> Path:
    """Fig. 4: all five kernels and their first derivatives against r / kh, each at the h
    that makes its support kh = 1 (2D): their shapes side by side, not their supports (at
    equal h the supports are h, 2h and 3h)."""
    q = np.linspace(0, 1.05, 601)  # r / kh
    fig, (ax, bx) = subplots(1, 2, figsize=(11, 4.4))
    columns, header = [q], ["r_over_kh"]
    styles = ("-", "--", ":", "-.", (0, (5, 1, 1, 1, 1, 1)))  # the curves overlap: dash them
    for name, style in zip(KERNEL_IDS, styles, strict=True):
        w, dw = kernel(name, q, 1.0 / support_factor(name), 2)  # kh = 1
        ax.plot(q, w, linestyle=style, lw=1.6, label=KERNEL_TITLES[name])
        bx.plot(q, dw, linestyle=style, lw=1.6, label=KERNEL_TITLES[name])
        columns += [w, dw]
        header += [f"W_{name}", f"dWdr_{name}"]
    ax.set_title("(a) W at kh = 1, 2D normalisation")
    bx.set_title("(b) dW/dr at kh = 1")
    ax.set_ylabel("W (kh)² (2D)")
    bx.set_ylabel("(dW/dr) (kh)³")
    for panel in (ax, bx):
        panel.set_xlabel("r / kh (each kernel's support at 1)")
        panel.grid(True, alpha=0.3)
    ax.legend(fontsize=8, title="k: Lucy 1; Wendland, cubic,\nnew quartic 2; quintic 3",
              title_fontsize=7)
    np.savetxt(out / "fig4_kernels.csv", np.column_stack(columns), delimiter=",",
               header=",".join(header), comments="")
    _caption("fig4_kernels.png", "Fig. 4: the five kernels of the paper and their derivatives "
             "(the paper shows two), against r / kh, each at the smoothing length that puts "
             "its support at 1 (kh is h for Lucy's quartic, 2h for the cubic spline, the new "
             "quartic and Wendland's, 3h for the quintic spline); each integrates to 1.")
    return save_figure(fig, out / "fig4_kernels.png")


def fig5_collision(out: Path) -> Path:
    """Fig. 5: a particle reflected by two wall planes in one step, by the collision routine."""
    normals = np.array([[1.0, 0.0], [0.0, 1.0]]).T.copy(order="F")  # walls A: x = 0, B: y = 0
    offsets = np.zeros(2)
    c0 = np.array([0.3, 0.5])
    v = np.array([-1.0, -1.4])
    dt = 0.6
    c1 = c0 + dt * v
    x, vel = c1[None, :].copy(), v[None, :].copy()
    bounces = core.reflect_planes(normal=normals, offset=offsets, restitution=1.0, x=x.T,
                                  v=vel.T)
    cf = x[0]
    hit_a = c0 + v * (0 - c0[0]) / v[0]  # where the straight path crosses wall A
    fig, ax = subplots(figsize=(6, 5.5))
    ax.axvline(0, color="k", lw=2)
    ax.axhline(0, color="k", lw=2)
    ax.fill_between([-0.6, 0], -0.6, 0.8, color="0.9")
    ax.fill_between([-0.6, 0.8], -0.6, 0, color="0.9")
    ax.plot([c0[0], c1[0]], [c0[1], c1[1]], "k--", lw=1, label="path without walls")
    ax.plot([c0[0], hit_a[0], -hit_a[0] * 0 + 0], [c0[1], hit_a[1], hit_a[1]], "b-", lw=0)
    mid = np.array([-c1[0], c1[1]])  # after the reflection on A
    ax.plot([c0[0], hit_a[0], mid[0] * 0 + (-c1[0]) * 0 + 0.0], [c0[1], hit_a[1], hit_a[1]],
            alpha=0)
    ax.plot([c0[0], hit_a[0]], [c0[1], hit_a[1]], "tab:blue", lw=2)
    hit_b = hit_a + np.array([-v[0], v[1]]) * (0 - hit_a[1]) / v[1]
    ax.plot([hit_a[0], hit_b[0], cf[0]], [hit_a[1], hit_b[1], cf[1]], "tab:blue", lw=2,
            label="reflected path")
    for p, name in ((c0, "C0"), (c1, "C1"), (cf, "Cf")):
        ax.plot(*p, "o", ms=8)
        ax.annotate(name, p, textcoords="offset points", xytext=(6, 6), fontsize=12)
    ax.text(-0.05, 0.6, "A", ha="right", fontsize=12)
    ax.text(0.6, -0.05, "B", va="top", fontsize=12)
    ax.set_xlim(-0.6, 0.8)
    ax.set_ylim(-0.6, 0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x (any unit of length)")
    ax.set_ylabel("y")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"Fig. 5: two collisions in one step ({bounces} reflections)")
    np.savetxt(out / "fig5_path.csv", np.array([c0, c1, cf, vel[0]]), delimiter=",",
               header="x,y (rows: C0, C1, Cf, final velocity)", comments="")
    _caption("fig5_collision.png", "Fig. 5: a particle that would end at C1 behind both walls is "
             "reflected by plane A, then by plane B, to Cf (sph_boundaries::reflect_planes).")
    return save_figure(fig, out / "fig5_collision.png")


def fig7_supports(out: Path) -> Path:
    """Fig. 7: a complete and a truncated support in the plate, with the kernel's discrete sum."""
    from matplotlib.patches import Circle  # here: not at the command's start-up
    n, dx = 50, 1.0 / 50
    g = (np.arange(n) + 0.5) * dx
    xx, yy = np.meshgrid(g, g)
    x = np.ascontiguousarray(np.column_stack([xx.ravel(), yy.ravel()]))
    h = 2.5 * dx / 2
    sums = {}
    fig, axes = subplots(1, 2, figsize=(10, 5))
    for ax, (label, centre) in zip(axes, (("complete", (0.5, 0.5)), ("truncated", (0.01, 0.01))),
                                   strict=True):
        a = int(np.argmin(np.sum((x - centre) ** 2, axis=1)))
        r = np.linalg.norm(x - x[a], axis=1)
        w, _ = kernel("cubic_spline", r, h)
        sums[label] = float(np.sum(w) * dx * dx)
        inside = r < 2 * h
        ax.scatter(x[:, 0], x[:, 1], s=3, c="0.8")
        ax.scatter(x[inside, 0], x[inside, 1], s=25, c=w[inside], cmap="viridis")
        ax.add_patch(Circle(tuple(x[a]), 2 * h, fill=False, color="r"))
        ax.set_xlim(x[a, 0] - 4 * h, x[a, 0] + 4 * h)
        ax.set_ylim(x[a, 1] - 4 * h, x[a, 1] + 4 * h)
        ax.axvline(0, color="k")
        ax.axhline(0, color="k")
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.locator_params(nbins=4)  # tick labels that do not run into each other
        ax.set_title(f"({'a' if label == 'complete' else 'b'}) {label}: "
                     f"sum of V_b W_ab = {sums[label]:.3f}")
    write_json(out / "fig7_supports.json", sums)
    _caption("fig7_supports.png", "Fig. 7: a complete support in the middle of the plate and "
             "a support cut by two sides at a corner; the kernel's discrete integral drops from "
             f"{sums['complete']:.3f} to {sums['truncated']:.3f}, the particle inconsistency "
             "that CSPM corrects.")
    return save_figure(fig, out / "fig7_supports.png")


def demo_runs(beyond: bool = False) -> list[DemoRun]:
    """The runs of the figure book, from the registry: every bundled problem's ``demo``, in
    the order of the paper's sections; with ``beyond``, the runs beyond the paper after them."""
    runs = [r for problem in BUNDLED.values() for r in getattr(problem, "demo", ())]
    paper = sorted((r for r in runs if not r.beyond), key=lambda r: r.section)
    return paper + (sorted((r for r in runs if r.beyond), key=lambda r: r.section)
                    if beyond else [])


def study_case(kind: str) -> str:
    """The bundled case a study of the figure book starts from: the first demo run of the
    problem that has that study (``problem.studies``)."""
    for problem in BUNDLED.values():
        if kind in getattr(problem, "studies", ()) and getattr(problem, "demo", ()):
            return problem.demo[0].case
    raise LookupError(f"no bundled problem has the study {kind!r}")


def make_all(out: str | Path, quick: bool = False, beyond: bool = False) -> Path:
    """Write every figure and ``index.md``; ``quick`` runs the cases at reduced size.

    The runs are the bundled problems' ``demo`` (:func:`demo_runs`); ``beyond`` adds the
    runs beyond the paper, reported in the same comparison table.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    CAPTIONS.clear()
    for make in (fig2_influence_domain, fig3_search, fig4_kernels, fig5_collision, fig7_supports):
        make(out)
    runs = [(r.folder, r.case, dict(r.quick if quick else r.overrides))
            for r in demo_runs(beyond)]
    table = []
    for k, (folder, name, overrides) in enumerate(runs, 1):
        case = load_case(name, overrides)
        changed = _overrides_text(name, overrides)
        print(f"== {k}/{len(runs)} {folder}: {case.case.description}"
              + (f" [{changed}]" if changed else ""), flush=True)
        result = run_or_stop(case, out_dir=out / folder, overwrite=True,  # its own folder
                             progress=bar_wanted())
        print_summary(result.summary, result.case)
        say(f"writing the figures of {folder} to {out / folder}/ ...")
        for path in draw_figures(result, out / folder):
            caption = _run_caption(name, path.name, result.summary)
            if folder != name:  # a run beyond the paper: say which
                caption = f"Beyond the paper, {folder}: {caption}"
            if changed:
                caption = f"{caption} ({changed})"
            CAPTIONS[f"{folder}/{path.name}"] = caption
        if folder != name:
            table.append((folder, *reference_line(result.summary, result.case),
                          result.summary.get("verdict", "-"), result.summary["wall_time_s"]))
            continue
        flow = plot_flowchart(case, out / f"flowchart_{name}.png")
        CAPTIONS[flow.name] = (f"{case.problem.paper_figure}: the routines {name} switches on "
                               "(green) in the flowchart of Fig. 8.")
        table.append((folder, *reference_line(result.summary, result.case),
                      result.summary.get("verdict", "-"), result.summary["wall_time_s"]))
    sizes = (20, 30, 40) if quick else (50, 60, 70, 80, 90)
    plate = study_case("convergence")
    jobs = convergence_jobs(load_case(plate), sizes=sizes)
    print(f"== the paper's convergence study: {len(jobs)} runs of {plate} "
          f"({', '.join(map(str, sizes))} per side x every kernel), 2 processes", flush=True)
    rows = run_many(jobs, workers=2)
    plot_convergence(rows, out / "convergence.png")
    CAPTIONS["convergence.png"] = (f"The paper's convergence study ({', '.join(map(str, sizes))} "
                                   "particles per side, every kernel) against the series.")
    lap_sizes = (25, 50) if quick else LAPLACIAN_SIZES
    plot_laplacian_study(laplacian_study(sizes=lap_sizes), out / "laplacian.png")
    CAPTIONS["laplacian.png"] = (
        "Beyond the paper: the Laplacian on particles moved off the lattice by 0, 0.1 and 0.2 "
        "dx. Eq. (13) (Brookshaw) gets worse as the lattice is refined, CSPM stalls, the "
        "second-order consistent Laplacian is exact for the quadratic field and converges on "
        "the smooth one (pysph-edu study laplacian).")
    TABLE[:] = table
    index, _ = write_index(out)
    print(f"\n{'run':<18} {'reference':<16} {'error figures':<62} {'verdict':<12} "
          f"{'wall (s)':>8}")
    for folder, reference, figures, said, wall in table:
        print(f"{folder:<18} {reference:<16} {figures:<62} {said:<12} {wall:>8.1f}")
    return index


def _heading(caption: str) -> str:
    """A caption's heading: its first sentence, whole (a "Fig. N" or "Eq." does not end one)."""
    ends = [m.end() for m in re.finditer(r"[.;]\s", caption + " ")
            if not re.search(r"(Fig|Figs|Eq|Eqs|al|vs|e\.g|i\.e)\.\s$", caption[:m.end()])]
    return caption[: ends[0]].strip().rstrip(".;") if ends else caption


TITLE = "pysph-edu: the figures of Fraga Filho (CILAMCE 2016)"

_CSV_ROWS_SHOWN = 40
"""A CSV of at most this many rows is shown as a table in the index (a study's); a longer
one (a figure's data) is linked only."""


def _files(out: Path) -> tuple[list[Path], list[Path]]:
    """Every summary.json and every CSV below ``out``, relative to it, in order."""
    summaries = sorted(p.relative_to(out) for p in out.rglob("summary.json"))
    tables = sorted(p.relative_to(out) for p in out.rglob("*.csv"))
    return summaries, tables


def _csv_rows(path: Path) -> list[list[str]] | None:
    """The rows of a small CSV (header first), or None when it is too long to show."""
    import csv

    with path.open(newline="", encoding="utf-8") as f:
        rows = [row for row in csv.reader(f) if row and not row[0].startswith("#")]
    return rows if 1 < len(rows) <= _CSV_ROWS_SHOWN + 1 else None


def write_index(out: Path, intro: str | None = None) -> tuple[Path, Path]:
    """``index.md`` and ``index.html`` of ``out``: the paragraph ``intro`` (what was run), every
    figure of :data:`CAPTIONS` with its whole caption, the comparison :data:`TABLE`, and a link
    to every summary.json and CSV below ``out`` (the small CSVs, a study's, shown as tables)."""
    summaries, tables = _files(out)
    lines = [f"# {TITLE}", ""]
    if intro:
        lines += [intro, ""]
    for name, caption in CAPTIONS.items():
        lines += [f"## {_heading(caption)}", "", f"![{name}]({name})", "", caption, ""]
    lines += ["## Comparison with the references", "",
              "| run | reference | error figures | verdict | wall time (s) |",
              "|---|---|---|---|---|"]
    lines += [f"| {f} | {ref} | {fig} | {said} | {wall:.1f} |"
              for f, ref, fig, said, wall in TABLE]
    lines += ["", "## The runs' numbers and the tables", ""]
    lines += [f"- [{p}]({p.as_posix()})" for p in [*summaries, *tables]]
    for p in tables:
        rows = _csv_rows(out / p)
        if rows:
            lines += ["", f"### {p.as_posix()}", "", "| " + " | ".join(rows[0]) + " |",
                      "|" + "---|" * len(rows[0])]
            lines += ["| " + " | ".join(r) + " |" for r in rows[1:]]
    md = out / "index.md"
    write_text(md, "\n".join(lines) + "\n")
    return md, write_index_html(out / "index.html", TABLE, intro, summaries, tables)


def write_index_html(path: Path, table: list, intro: str | None = None,
                     summaries: list[Path] | None = None,
                     tables: list[Path] | None = None) -> Path:
    """The index as a page a browser shows: ``intro``, every figure with its caption, the
    comparison table, then the links to the runs' numbers and the small CSVs as tables."""
    esc = html.escape
    parts = ["<!DOCTYPE html>", "<html lang='en'><head><meta charset='utf-8'>",
             f"<title>{esc(TITLE)}</title>",
             "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}"
             "img{max-width:100%;border:1px solid #ddd}table{border-collapse:collapse}"
             "td,th{border:1px solid #ccc;padding:4px 8px;text-align:left}</style></head><body>",
             f"<h1>{esc(TITLE)}</h1>"]
    if intro:
        parts.append(f"<p>{esc(intro)}</p>")
    for name, caption in CAPTIONS.items():
        parts += [f"<h2>{html.escape(_heading(caption))}</h2>",
                  f"<figure><img src='{html.escape(name)}' alt='{html.escape(name)}'>"
                  f"<figcaption>{html.escape(caption)}</figcaption></figure>"]
    parts += ["<h2>Comparison with the references</h2>", "<table><tr><th>run</th>"
              "<th>reference</th><th>error figures</th><th>verdict</th><th>wall time (s)</th>"
              "</tr>"]
    parts += [f"<tr><td>{html.escape(str(f))}</td><td>{html.escape(str(ref))}</td>"
              f"<td>{html.escape(str(fig))}</td><td>{html.escape(str(said))}</td>"
              f"<td>{wall:.1f}</td></tr>" for f, ref, fig, said, wall in table]
    parts.append("</table>")
    listed = [*(summaries or []), *(tables or [])]
    if listed:
        parts += ["<h2>The runs' numbers and the tables</h2>", "<ul>"]
        parts += [f"<li><a href='{esc(p.as_posix())}'>{esc(p.as_posix())}</a></li>"
                  for p in listed]
        parts.append("</ul>")
    for p in tables or []:
        rows = _csv_rows(path.parent / p)
        if rows:
            parts += [f"<h3>{esc(p.as_posix())}</h3>", "<table><tr>"
                      + "".join(f"<th>{esc(c)}</th>" for c in rows[0]) + "</tr>"]
            parts += ["<tr>" + "".join(f"<td>{esc(c)}</td>" for c in r) + "</tr>"
                      for r in rows[1:]]
            parts.append("</table>")
    parts.append("</body></html>")
    write_text(path, "\n".join(parts) + "\n")
    return path


def _overrides_text(name: str, overrides: dict[str, Any]) -> str:
    """What a figure run changes from its case file, as 'dx = 0.02 (the case file: 0.01)'."""
    if not overrides:
        return ""
    plain = load_case(name).sections()
    parts = []
    for key, value in overrides.items():
        was = next((d[key] for d in plain.values() if key in d), None)
        parts.append(f"{key} = {value:g} (the case file: {was:g})"
                     if isinstance(value, float) and isinstance(was, float)
                     else f"{key} = {value} (the case file: {was})")
    return "here " + ", ".join(parts)


def _run_caption(name: str, file: str, s: dict[str, Any]) -> str:
    if file.startswith("fig9"):
        return (f"Fig. 9: (a) the {s['particles_per_side']} x {s['particles_per_side']} particles "
                f"and the wall temperatures; (b) the field at the steady state, t = "
                f"{s['t_end']:.3f} s (paper: 0.431 s).")
    if file.startswith("error_map"):
        return (f"Error map of the plate: largest |T_SPH - T_series| {s['max_abs_error']:.2f} "
                f"degC next to a hot corner, mean {s['mean_abs_error']:.3f} degC.")
    if file.startswith("fig11"):
        return f"Fig. 11: initial fluid (red) and virtual (blue) particles of {name}."
    if file.startswith("fig12"):
        return (f"Fig. 12: {name} at t = {s['t_end']:.1f} s: positions, pressure (rms error "
                f"{100 * s['pressure_rms_error']:.2f} % of rho0 g H) and kinetic energy.")
    if file.startswith("fig14"):
        return "Fig. 14: the dam break at t = 0, 0.25, 0.5, 0.75 and 1 s, coloured by pressure."
    if file.startswith("front"):
        shift = s.get("front_best_shift_T")
        after = (f"; dashed, the same front at T - {shift:.3f}, the one shift that fits Martin "
                 "& Moyce best (their gate took time to lift)") if shift is not None else ""
        return ("Dam break against Martin & Moyce (1952) and Koshizuka & Oka (1996): surge front "
                f"and residual column height, with the instant release as run{after}.")
    if file.startswith("energy_budget"):
        return ("The energy budget: kinetic, potential and elastic energy (Eq. 8) against the "
                "work of the artificial viscosity, the density diffusion and the walls; the "
                "residual E - E0 less that work is at most "
                f"{100 * s.get('energy_residual_max_rel', math.nan):.3f} % of the potential "
                "energy released (the time integration's error).")
    if file.startswith("wall_pressure"):
        return "The pressure at each probe of the case over t* = t sqrt(g/H)."
    return f"Animation: {name}, coloured by speed."
