"""The figures' canvas and saving, and the plate's figures, drawn from a result: Fig. 9,
the error map, the convergence plot and the plate's comparison (the fluid's figures are
:mod:`pysph_edu.plotting_fluid`).

A library: each problem (:mod:`pysph_edu.problems`) says which of them are its figures.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._fortran import KIND_REAL
from .kernels import KERNEL_TITLES
from .output import atomic_path
from .reference import stop_rule_floor

if TYPE_CHECKING:  # matplotlib is loaded by the first figure, not by the command's start-up
    from matplotlib.figure import Figure


def subplots(nrows: int = 1, ncols: int = 1, **kw: Any) -> tuple[Figure, Any]:
    """A figure and its axes, made with matplotlib's object-oriented API.

    The figure has its own Agg canvas and never goes through pyplot, so drawing
    the paper's figures leaves the caller's backend (a notebook's inline one, a
    desktop window) as it was.
    """
    squeeze = kw.pop("squeeze", True)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=kw.pop("figsize", None))
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols, squeeze=squeeze, **kw)


def save_figure(fig: Any, path: str | Path | None) -> Any:
    """Write the figure to ``path`` and return the path; with no path, return the figure
    itself (for a notebook, which shows it)."""
    if path is None:
        return fig
    path = Path(path)
    with atomic_path(path) as tmp:  # a fresh name, then a rename: no half figure, no link
        fig.savefig(tmp, dpi=130, bbox_inches="tight")
    return path


def plot_fig9(result: Any, path: str | Path | None) -> Any:
    """Fig. 9: (a) initial particles and the boundary temperatures, (b) the steady field."""
    plate = result.plate
    x, kind = plate.x, plate.kind
    real = kind == KIND_REAL
    fig, (ax_a, ax_b) = subplots(1, 2, figsize=(12, 5.4))
    size = max(1.0, 6000.0 / max(plate.n_real, 1))
    ax_a.scatter(x[real, 0], x[real, 1], s=size, c="0.45", label="real particles, T0")
    virt = ~real
    # type I particles carry their wall's temperature; type II ones stand behind it
    shown = plate.t_wall if plate.t_wall.size else plate.temperature[virt]
    sc = ax_a.scatter(x[virt, 0], x[virt, 1], s=size * 1.6, c=shown,
                      cmap="coolwarm", vmin=0, vmax=max(100.0, float(plate.temperature.max())),
                      marker="s", label="virtual particles")
    fig.colorbar(sc, ax=ax_a, label="wall temperature (°C)")
    n = result.case.geometry.particles_per_side
    length = result.case.geometry.plate_length
    ax_a.set_title(f"(a) t = 0, {n} × {n} particles, {result.case.numerics.boundary} virtual")
    ax_a.set_aspect("equal")
    # below the plate, clear of its particles and of the wall temperatures around it
    ax_a.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, fontsize=8)
    phys = result.case.physics
    style = {"ha": "center", "va": "center", "fontsize": 10, "weight": "bold",
             "bbox": {"facecolor": "white", "alpha": 0.8, "edgecolor": "none"}}
    # each side's temperature just beyond its outermost virtual particles (type II layers
    # reach farther out than the type I line), clear of them
    lo = float(min(x[:, 0].min(), x[:, 1].min(), 0.0))
    hi = float(max(x[:, 0].max(), x[:, 1].max(), length))
    gap = 0.06 * length
    ax_a.text(0.5 * length, hi + gap, f"{phys.t_top:g} °C", **style)
    ax_a.text(0.5 * length, lo - gap, f"{phys.t_bottom:g} °C", **style)
    ax_a.text(lo - gap, 0.5 * length, f"{phys.t_left:g} °C", rotation=90, **style)
    ax_a.text(hi + gap, 0.5 * length, f"{phys.t_right:g} °C", rotation=90, **style)
    ax_a.set_xlim(lo - 2.2 * gap, hi + 2.2 * gap)
    ax_a.set_ylim(lo - 1.9 * gap, hi + 1.9 * gap)
    t_real = result.temperature[: plate.n_real]
    field = t_real.reshape(n, n)
    im = ax_b.imshow(field, origin="lower", extent=(0, length, 0, length), cmap="inferno",
                     vmin=0, vmax=100)
    levels = [5, 10, 25, 50, 75]
    iso = ax_b.contour(field, levels=levels, origin="lower", extent=(0, length, 0, length),
                       colors="w", linewidths=0.7)
    ax_b.clabel(iso, fmt="%g °C", fontsize=8, inline=True)
    ax_b.contour(result.reference.reshape(n, n), levels=levels, origin="lower",
                 extent=(0, length, 0, length), colors="c", linewidths=0.7, linestyles="--")
    fig.colorbar(im, ax=ax_b, label="T (°C)")
    s = result.summary
    ax_b.set_title(f"(b) t = {s['t_end']:.3f} s ({s['stopped_by']}), {s['kernel']}\n"
                   "white: SPH isotherms, cyan dashed: series")
    ax_b.set_aspect("equal")
    for ax in (ax_a, ax_b):
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    return save_figure(fig, path)


def plot_error_map(result: Any, path: str | Path | None) -> Any:
    """T_SPH - T_series at every real particle, with the largest error marked."""
    n = result.case.geometry.particles_per_side
    length = result.case.geometry.plate_length
    err = result.error.reshape(n, n)
    norm, floor = _error_norm(result.case, float(np.abs(err).max()))
    fig, ax = subplots(figsize=(6.4, 5.4))
    im = ax.imshow(err, origin="lower", extent=(0, length, 0, length), cmap="RdBu_r", norm=norm)
    fig.colorbar(im, ax=ax, ticks=_error_ticks(norm), label=f"T_SPH − T_series (°C); "
                 f"linear within ±{floor:.2g}, logarithmic beyond")
    s = result.summary
    mx, my = s["max_abs_error_at"]
    ax.plot(mx, my, "k+", ms=12, mew=2)
    ax.set_title(f"error: max {s['max_abs_error']:.3f} °C at ({mx:.3f}, {my:.3f}), "
                 f"mean {s['mean_abs_error']:.3f} °C\n{s['kernel']}, {s['boundary']}, "
                 f"cspm={s['cspm']}, {n}×{n}")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    return save_figure(fig, path)


def _error_norm(case: Any, largest: float) -> tuple[Any, float]:
    """A colour scale for an error map of the plate that shows the interior's small errors
    beside the corners' large ones: symmetric and logarithmic beyond the stop rule's floor
    (reference.stop_rule_floor: errors below it say nothing of the SPH), linear within."""
    from matplotlib.colors import SymLogNorm

    num = case.numerics
    floor = stop_rule_floor(num.steady_tolerance, num.dt, case.geometry.plate_length,
                            case.physics.diffusivity)
    lim = max(largest, 10.0 * floor)
    return SymLogNorm(linthresh=floor, linscale=0.5, vmin=-lim, vmax=lim, base=10), floor


def _error_ticks(norm: Any) -> list[float]:
    """0 and the decades from just above the floor to the largest error, both signs."""
    first = int(np.ceil(np.log10(norm.linthresh * 1.01)))
    last = int(np.floor(np.log10(norm.vmax)))
    decades = [10.0**k for k in range(first, last + 1)]
    return [-d for d in reversed(decades)] + [0.0] + decades


def plot_convergence(rows: Sequence[dict[str, Any]], path: str | Path | None) -> Any:
    """Mean and largest |T_SPH - T_series| against particles per side, one line per kernel."""
    fig, (ax_mean, ax_max) = subplots(1, 2, figsize=(12, 4.8))
    kernels = list(dict.fromkeys(r["kernel"] for r in rows))
    for k in kernels:
        sel = sorted((r for r in rows if r["kernel"] == k), key=lambda r: r["particles_per_side"])
        n = [r["particles_per_side"] for r in sel]
        ax_mean.loglog(n, [r["mean_abs_error"] for r in sel], "o-", label=KERNEL_TITLES.get(k, k))
        ax_max.loglog(n, [r["max_abs_error"] for r in sel], "o-", label=KERNEL_TITLES.get(k, k))
    all_n = sorted({r["particles_per_side"] for r in rows})
    if len(all_n) > 1:
        ref = np.array(all_n, dtype=float)
        first = np.mean([r["mean_abs_error"] for r in rows if r["particles_per_side"] == all_n[0]])
        ax_mean.loglog(ref, first * (ref / ref[0]) ** -1, "k:", label="slope −1")
    ax_mean.set_title("mean |T_SPH − T_series|")
    ax_max.set_title("largest |T_SPH − T_series|")
    from matplotlib.ticker import FuncFormatter, LogLocator, NullLocator

    plain = FuncFormatter(lambda v, _: f"{v:.2g}")  # 0.9, 7.5: not 9 x 10^-1
    for ax, what in ((ax_mean, "mean"), (ax_max, "largest")):
        ax.set_xlabel("particles per side")
        ax.set_ylabel(f"{what} |T_SPH − T_series| (°C)")
        ax.xaxis.set_minor_locator(NullLocator())
        ax.set_xticks(all_n)
        ax.set_xticklabels([str(v) for v in all_n])
        # a range of less than a decade: a labelled tick at each 1, 2, ... 9 x 10^k in it
        ax.yaxis.set_major_locator(LogLocator(base=10, subs=tuple(range(1, 10)), numticks=30))
        ax.yaxis.set_minor_locator(LogLocator(base=10, subs=tuple(np.arange(1, 10, 0.5)),
                                              numticks=60))
        ax.yaxis.set_major_formatter(plain)
        ax.yaxis.set_minor_formatter(FuncFormatter(lambda v, _: ""))
        ax.grid(True, which="both", alpha=0.3)
    ax_mean.legend(fontsize=8)
    return save_figure(fig, path)


# ----------------------------------------------------------------- fluids


def compare_axes(results: Sequence[tuple[str, Any]]) -> tuple[Figure, Any]:
    """One panel per run and one for the two together (``pysph-edu compare``)."""
    return subplots(1, len(results) + 1, figsize=(5.2 * (len(results) + 1), 4.6))


def compare_done(fig: Figure, results: Sequence[tuple[str, Any]],
                  path: str | Path | None) -> Any:
    fig.suptitle(f"{results[0][1].case.name}: what changes", fontsize=11)
    fig.subplots_adjust(wspace=0.45)
    return save_figure(fig, path)


def plot_compare_plate(results: Sequence[tuple[str, Any]], path: str | Path | None) -> Any:
    """Two runs of a plate side by side, each with its error against the series."""
    fig, axes = compare_axes(results)
    case = results[0][1].case
    n, length = case.geometry.particles_per_side, case.geometry.plate_length
    norm, floor = _error_norm(case, max(float(np.abs(r.error).max()) for _, r in results))
    for ax, (label, r) in zip(axes, results, strict=False):
        im = ax.imshow(r.error.reshape(n, n), origin="lower", extent=(0, length, 0, length),
                       cmap="RdBu_r", norm=norm)
        ax.set_title(f"{label}\nmax {r.summary['max_abs_error']:.3f}, mean "
                     f"{r.summary['mean_abs_error']:.4f} degC", fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        # a colour bar beside each map (the same scale), so that the maps keep one size
        fig.colorbar(im, ax=ax, ticks=_error_ticks(norm), shrink=0.85,
                     label=f"T_SPH − T_series (°C); linear within ±{floor:.2g}")
    bars = [(label, r.summary["mean_abs_error"]) for label, r in results]
    axes[-1].bar([b[0] for b in bars], [b[1] for b in bars], color=["tab:blue", "tab:orange"])
    axes[-1].set_ylabel("mean |T_SPH − T_series| (°C)")
    return compare_done(fig, results, path)


