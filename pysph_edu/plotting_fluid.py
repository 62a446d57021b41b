"""The fluid's figures, drawn from a result: Figs. 11, 12 and 14, the dam break's
comparison with the experiments, its wall pressures, its energy budget and animation, the
still tanks' and dam breaks' comparisons, the channels' profiles, the vortex and the drops.

A library, as :mod:`pysph_edu.plotting` (whose canvas and saving these use): each problem
says which of them are its figures.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._fortran import KIND_VIRTUAL_II
from .experiments import load_points, ritter_front
from .output import atomic_path
from .plotting import compare_axes, compare_done, save_figure, subplots
from .reading import NpzReader, read_npz, snapshot_files
from .reference import channel_steady_speed, channel_velocity

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def _tank_axes(ax: Any, case: Any) -> None:
    g = case.geometry
    ax.plot([0, 0, g.tank_width, g.tank_width], [g.tank_height, 0, 0, g.tank_height], "k-",
            lw=1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def plot_fig11(result: Any, path: str | Path | None) -> Any:
    """Fig. 11: the initial fluid particles (red) and the virtual particles (blue)."""
    tank, case = result.tank, result.case
    nf = tank.n_fluid
    fig, ax = subplots(figsize=(7, 5))
    size = max(0.5, 3000.0 / tank.n)
    ax.scatter(result.x0[:, 0], result.x0[:, 1], s=size, c="tab:red", label=f"fluid ({nf})")
    layered = tank.kind[nf:] == KIND_VIRTUAL_II
    if layered.any():
        ax.scatter(tank.x[nf:][layered, 0], tank.x[nf:][layered, 1], s=size, c="tab:blue",
                   label=f"virtual, type II ({int(layered.sum())})")
    if (~layered).any():  # type I walls, or the contour line on type II ones
        ax.scatter(tank.x[nf:][~layered, 0], tank.x[nf:][~layered, 1], s=size, c="black",
                   label=f"virtual, type I on the contour ({int((~layered).sum())})")
    _tank_axes(ax, case)
    ax.set_title(f"Fig. 11: initial particles, {case.name}, dx = {tank.dx:.4g} m")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)  # clear of the walls
    return save_figure(fig, path)


def plot_fig12(result: Any, path: str | Path | None) -> Any:
    """Fig. 12: positions and pressure at the end, and the kinetic-energy history."""
    tank, case, s = result.tank, result.case, result.summary
    nf = tank.n_fluid
    fig, (ax_a, ax_b, ax_d, ax_c) = subplots(1, 4, figsize=(22, 4.8))
    size = max(0.5, 3000.0 / nf)
    ax_a.scatter(result.x0[:, 0], result.x0[:, 1], s=size * 3, facecolors="none",
                 edgecolors="0.6", lw=0.5, label="t = 0")
    ax_a.scatter(tank.x[:nf, 0], tank.x[:nf, 1], s=size, c="tab:red",
                 label=f"t = {s['t_end']:.2f} s")
    _tank_axes(ax_a, case)
    ax_a.set_title(f"(a) positions: largest displacement {s['max_displacement_dx']:.3g} dx")
    # below the tank: the particles that move most are in its upper corners
    ax_a.legend(loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=2, fontsize=8)
    p = result.pressure
    sc = ax_b.scatter(tank.x[:nf, 0], tank.x[:nf, 1], s=size * 2, c=p, cmap="viridis")
    fig.colorbar(sc, ax=ax_b, label="P (Pa)")
    _tank_axes(ax_b, case)
    ax_b.set_title(f"(b) pressure, rms error {100 * s['pressure_rms_error']:.2f} %")
    # (c) the plot the hydrostatic test exists for: P against depth, and rho0 g (H - y)
    depth = case.geometry.column_height - tank.x[:nf, 1]
    phys = case.physics
    ax_d.plot(p / 1e3, depth, ".", ms=2, color="tab:blue", label="particles")
    line = np.array([0.0, case.geometry.column_height])
    ax_d.plot(phys.rho0 * phys.gravity * line / 1e3, line, "k-", lw=1.2,
              label="ρ0 g (H − y)")
    ax_d.invert_yaxis()
    ax_d.set_xlabel("P (kPa)")
    ax_d.set_ylabel("depth H − y (m)")
    ax_d.set_title("(c) pressure against depth")
    ax_d.legend(loc="lower left", fontsize=8)
    ax_d.grid(True, alpha=0.3)
    hist = result.history
    ke = hist["kinetic_energy"]
    if ke.max() > 0:
        shown = ke > 0
        ax_c.semilogy(hist["t"][shown], ke[shown])
        ax_c.set_ylim(bottom=max(ke[shown].min(), 1e-8 * ke.max()))
    else:
        ax_c.plot(hist["t"], ke)  # the modified-pressure tank: exactly zero
    ax_c.set_xlabel("t (s)")
    ax_c.set_ylabel("kinetic energy (J/m)")
    ax_c.set_title("(d) kinetic energy")
    ax_c.grid(True, alpha=0.3)
    fig.suptitle(f"Fig. 12: {case.name} ({case.numerics.pressure} pressure, "
                 f"{case.numerics.boundary} walls)")
    fig.subplots_adjust(wspace=0.5)
    return save_figure(fig, path)


def plot_fig14(result: Any, path: str | Path | None, colour: str = "p") -> Any:
    """Fig. 14: dam-break snapshots at the case's figure times, coloured by pressure or speed."""
    frames, case = result.frames, result.case
    nf = result.tank.n_fluid
    if not frames:  # figure_times = []: the state the run ended with
        tank = result.tank
        frames = [{"t": result.summary["t_end"], "x": tank.x,
                   "p": result.pressure,
                   "speed": np.linalg.norm(tank.v[:nf], axis=1)}]
    n = len(frames)
    fig, axes = subplots(1, n, figsize=(3.4 * n + 1.5, 3.6), squeeze=False, sharey=True)
    values = [f[colour] for f in frames]
    vmax = max((float(np.percentile(v, 99)) for v in values), default=1.0) or 1.0
    highest = max((float(f["x"][:nf, 1].max()) for f in frames), default=0.0)
    top = min(case.geometry.tank_height, max(1.1 * highest, 1.2 * case.geometry.column_height))
    first, last = getattr(result.tank, "gate", (0, 0))
    for k, (ax, fr, val) in enumerate(zip(axes[0], frames, values, strict=False)):
        sc = ax.scatter(fr["x"][:nf, 0], fr["x"][:nf, 1], s=0.6, c=val, cmap="viridis",
                        vmin=0, vmax=vmax)
        if first and fr["x"].shape[0] >= last:  # the gate, where its law has lifted it
            gate = fr["x"][first - 1:last]
            ax.scatter(gate[:, 0], gate[:, 1], s=0.6, marker="s", color="0.45")
        _tank_axes(ax, case)
        ax.set_ylim(-0.02, top)
        ax.set_title(f"t = {fr['t']:.2f} s")
        if k > 0:  # one y axis for the row: the labels of the others would overlap
            ax.set_ylabel("")
            ax.tick_params(labelleft=False)
    label = "P (Pa)" if colour == "p" else "|v| (m/s)"
    fig.colorbar(sc, ax=axes[0].tolist(), label=label, shrink=0.8)
    fig.suptitle(f"Fig. 14: dam break, {nf} fluid particles, {case.numerics.kernel}"
                 + (f"; {gate_label(case)}" if hasattr(case.geometry, "gate") else ""))
    return save_figure(fig, path)


GATE_LABELS = {
    "instant": "instant release (no gate, the paper's)",
    "measured": "gate lifted as Liao et al. (2015) measured",
    "froude": "gate lifted as Liao et al. (2015) measured, Froude-scaled",
    "constant": "gate lifted at {speed:g} m/s",
}
"""How each of a dam break's gate laws (geometry.gate) is named on its figures."""


def gate_label(case: Any) -> str:
    """How a dam break's column was let go, as its figures say it (geometry.gate)."""
    geo = case.geometry
    if not hasattr(geo, "gate"):
        return GATE_LABELS["instant"]
    return GATE_LABELS[geo.gate].format(speed=geo.gate_speed)


def plot_front_and_height(result: Any, path: str | Path | None,
                              experiments: bool = True) -> Any:
    """Surge front and residual column height against the experiments, with no time shift and
    after the one shift of T that fits Martin & Moyce best (dashed); a column of another shape
    than theirs (``experiments`` False) with Ritter's front alone."""
    case, hist, s = result.case, result.history, result.summary
    a, g = case.geometry.column_width, case.physics.gravity
    big_t = hist["t"] * np.sqrt(2 * g / a)
    tau = hist["t"] * np.sqrt(g / a)
    fig, (ax_z, ax_h) = subplots(1, 2, figsize=(12, 4.6))
    label = gate_label(case)
    ax_z.plot(big_t, hist["front"] / a, "-", label=f"pysph-edu tip front, {label}")
    if "depth_front" in hist:
        ax_z.plot(big_t, hist["depth_front"] / a, "-", color="tab:green",
                  label=f"depth front, h* = {s.get('front_depth_m', math.nan) / a:.3g} a")
    if "front_best_shift_T" in s:  # the experiments' gate took time to lift: one shift of T
        shift = s["front_best_shift_T"]
        ax_z.plot(big_t + shift, hist["front"] / a, "--", color="tab:blue", alpha=0.7,
                  label=f"pysph-edu at T - {shift:.3f} (mean "
                  f"{100 * s['front_error_mean_after_shift']:.1f} %)")
    if experiments:
        mm = load_points("martin_moyce_front")
        ko = load_points("koshizuka_oka_front")
        ax_z.plot(mm[:, 0], mm[:, 1], "ko", label="Martin & Moyce (1952)")
        ax_z.plot(ko[:, 0], ko[:, 1], "s", mfc="none", color="tab:red",
                  label="Koshizuka & Oka (1996)")
    tt = np.linspace(0, 3.5, 50)
    ax_z.plot(tt, ritter_front(tt), ":", color="0.5", label="Ritter, Z = 1 + 2T")
    ax_z.axvspan(0.5, 3.0, color="0.9", zorder=0)
    title = "surge front"
    if "front_error_mean" in s:
        title += (f": mean {100 * s['front_error_mean']:.1f} %, largest "
                  f"{100 * s['front_error_max']:.1f} % over the grey band (no shift)")
    _label(ax_z, ("T = t sqrt(2g/a)", 3.6), ("Z = x_front / a", (1, 4.2)), title)
    ax_h.plot(tau, hist["height"] / case.geometry.column_height, "-", label="pysph-edu")
    if experiments:
        mh = load_points("martin_moyce_height")
        ax_h.plot(mh[:, 0], mh[:, 1], "ko", label="Martin & Moyce (1952), Table 6")
    back = _surge_back(tau, hist["height"])
    if back is not None:  # not a glitch: the wave thrown back by the far wall arrives
        ax_h.annotate("the surge reflected by the far wall\nruns up the back wall",
                      (tau[back], hist["height"][back] / case.geometry.column_height),
                      xytext=(-150, 70), textcoords="offset points", fontsize=8,
                      arrowprops={"arrowstyle": "->", "color": "0.3"})
    title = "residual column height"
    if "height_error_max" in s:
        title += (f": mean error {100 * s['height_error_mean']:.1f} %, largest "
                  f"{100 * s['height_error_max']:.1f} % for τ ≤ {s['height_window_tau']:g}")
    _label(ax_h, ("τ = t sqrt(g/a)", min(8.0, float(tau[-1]) + 0.2)),
           ("H = height / 2a", (0, 1.05)), title)
    return save_figure(fig, path)


def _surge_back(tau: Any, height: Any) -> int | None:
    """The first record, after the column has drained (tau > 3), at which the height at the
    back wall rises to half as much again as its lowest value so far: the surge that the
    far wall threw back has arrived (None if it has not within the run)."""
    height = np.asarray(height, dtype=float)
    lowest = np.minimum.accumulate(height)  # the lowest so far, at each record
    rises = np.flatnonzero((np.asarray(tau) > 3.0) & (height > 1.5 * lowest))
    return int(rises[0]) if rises.size else None


def _label(ax: Any, x: tuple[str, float], y: tuple[str, tuple[float, float]],
           title: str) -> None:
    """Axis labels and limits (x from 0), a title with the comparison's figures, the legend
    and a light grid."""
    ax.set_xlabel(x[0])
    ax.set_xlim(0, x[1])
    ax.set_ylabel(y[0])
    ax.set_ylim(*y[1])
    ax.set_title(title, fontsize=10)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, fontsize=8)  # off the data
    ax.grid(True, alpha=0.3)


def animate(result: Any, path: str | Path, fps: int = 12) -> Path | None:
    """A GIF of the run from its snapshots, coloured by speed (Pillow writer)."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    if result.out_dir is None:
        return None
    files = snapshot_files(Path(result.out_dir) / "snapshots")
    if not files:
        return None  # no npz snapshots (output.format = "vtk", or output off)
    fig, sc, title = animation_figure(result, files)
    case, nf = result.case, result.tank.n_fluid

    def draw(i: int) -> Any:
        with NpzReader(files[i]) as snap:
            x, v, t = snap.read("x"), snap.read("v"), float(snap.read("t", shape=()))
        sc.set_offsets(x[:nf])
        sc.set_array(np.linalg.norm(v[:nf], axis=1))
        title.set_text(f"{case.name}, t = {t:.2f} s")
        return (sc, title)

    anim = FuncAnimation(fig, draw, frames=len(files), blit=False)
    path = Path(path)
    with atomic_path(path) as tmp:  # as every file: a fresh name, then a rename
        anim.save(tmp, writer=PillowWriter(fps=fps), dpi=ANIMATION_DPI)
    return path


ANIMATION_DPI = 110
"""Dots per inch of the GIFs: a frame about 800 pixels wide."""


def animation_figure(result: Any, files: Sequence[Path]) -> tuple[Figure, Any, Any]:
    """The first frame of :func:`animate`: the tank cropped to where the water goes in any
    snapshot (its walls and bed drawn over the particles), each particle drawn about dx wide."""
    case, nf = result.case, result.tank.n_fluid
    g = case.geometry
    top = max(float(read_npz(f)["x"][:nf, 1].max()) for f in files)
    x_lo, x_hi = -2.0 * g.dx, g.tank_width + 2.0 * g.dx
    y_lo, y_hi = -2.0 * g.dx, min(g.tank_height, max(top, g.column_height)) * 1.08
    width = 7.4
    height = float(np.clip(0.82 * (width - 1.4) * (y_hi - y_lo) / (x_hi - x_lo) + 0.9, 2.6, 7.0))
    fig, ax = subplots(figsize=(width, height))
    first = read_npz(files[0])
    # a particle about dx across: the axes are about (width - 1.4) inches for x_hi - x_lo
    dot = (width - 1.4) * 72.0 * g.dx / (x_hi - x_lo)
    sc = ax.scatter(first["x"][:nf, 0], first["x"][:nf, 1], s=max(dot**2, 0.5),
                    c=np.zeros(nf), cmap="viridis", linewidths=0,
                    vmin=0, vmax=np.sqrt(2 * case.physics.gravity * g.column_height))
    fig.colorbar(sc, ax=ax, label="|v| (m/s)")
    ax.plot([0, 0, g.tank_width, g.tank_width], [g.tank_height, 0, 0, g.tank_height], "k-",
            lw=2.0, zorder=3)  # the walls and the bed, over the particles that touch them
    ax.set_aspect("equal")
    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(y_lo, y_hi)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    title = ax.set_title("")
    return fig, sc, title


def plot_compare_hydrostatic(results: Sequence[tuple[str, Any]], path: str | Path | None) -> Any:
    """Two runs of a still tank side by side, each against rho0 g (H - y)."""
    fig, axes = compare_axes(results)
    for ax, (label, r) in zip(axes, results, strict=False):
        nf = r.tank.n_fluid
        y = r.tank.x[:nf, 1]
        phys = r.case.physics
        err = r.pressure - phys.rho0 * phys.gravity * (r.case.geometry.column_height - y)
        ax.plot(err / (phys.rho0 * phys.gravity * r.case.geometry.column_height), y, ".",
                ms=2)
        ax.set_xlabel("(P − ρ0 g (H − y)) / ρ0 g H")
        ax.set_ylabel("y (m)")
        ax.set_title(f"{label}\nrms {100 * r.summary['pressure_rms_error']:.2f} %", fontsize=9)
    for label, r in results:
        axes[-1].semilogy(r.history["t"], np.maximum(r.history["kinetic_energy"], 1e-12),
                          label=label)
    axes[-1].set_xlabel("t (s)")
    axes[-1].set_ylabel("kinetic energy (J/m)")
    axes[-1].legend(fontsize=8)
    return compare_done(fig, results, path)


def plot_compare_fronts(results: Sequence[tuple[str, Any]], path: str | Path | None) -> Any:
    """Two runs of a dam break side by side, their fronts against Martin & Moyce."""
    fig, axes = compare_axes(results)
    mm = load_points("martin_moyce_front")
    for ax, (label, r) in zip(axes, results, strict=False):
        nf = r.tank.n_fluid
        ax.scatter(r.tank.x[:nf, 0], r.tank.x[:nf, 1], s=0.5, c=r.tank.p[:nf], cmap="viridis")
        ax.set_aspect("equal")
        ax.set_title(f"{label}, t = {r.summary['t_end']:.2f} s", fontsize=9)
    for label, r in results:
        a, g = r.case.geometry.column_width, r.case.physics.gravity
        text = f" (mean {100 * r.summary.get('front_error_mean', float('nan')):.1f} %)"
        axes[-1].plot(r.history["t"] * np.sqrt(2 * g / a), r.history["front"] / a,
                      label=label + text)
    axes[-1].plot(mm[:, 0], mm[:, 1], "ko", label="Martin & Moyce (1952)")
    axes[-1].set_xlabel("T = t sqrt(2g/a)")
    axes[-1].set_ylabel("Z = x_front / a")
    axes[-1].set_xlim(0, 3.5)
    axes[-1].legend(fontsize=7)
    return compare_done(fig, results, path)


def plot_channel_profiles(result: Any, path: str | Path | None) -> Any:
    """A channel's velocity profiles: v_x / v0 of every fluid particle against y / L at each
    compared time (dots), over the start-up series at that time (lines); beside it, the
    error |v_x - v_series| / v0 of each particle at those times."""
    case, frames = result.case, [f for f in result.frames if "vx" in f]
    geo, phys = case.geometry, case.physics
    v0 = channel_steady_speed(geo.width, phys.viscosity, phys.body_force, phys.wall_speed)
    fig, (ax, ax_err) = subplots(1, 2, figsize=(10.5, 4.4))
    y_line = np.linspace(0.0, geo.width, 201)
    colours = [f"C{k % 10}" for k in range(len(frames))]
    for fr, colour in zip(frames, colours, strict=True):
        nf = fr["vx"].size
        y = fr["x"][:nf, 1]
        exact = channel_velocity(y_line, fr["t"], geo.width, phys.viscosity, phys.body_force,
                                 phys.wall_speed)
        ax.plot(exact / v0, y_line / geo.width, color=colour, lw=1.0,
                label=f"t = {fr['t']:g} s")
        ax.plot(fr["vx"] / v0, y / geo.width, ".", color=colour, ms=3)
        err = np.abs(fr["vx"] - channel_velocity(y, fr["t"], geo.width, phys.viscosity,
                                                 phys.body_force, phys.wall_speed)) / v0
        ax_err.semilogx(np.maximum(err, 1e-8), y / geo.width, ".", color=colour, ms=3,
                        label=f"t = {fr['t']:g} s: largest {100 * err.max():.2f} %")
    ax.set_xlabel("v_x / v0 (dots: particles; lines: series)")
    ax.set_ylabel("y / L")
    ax.set_ylim(0, 1)
    ax.set_title(f"{case.name}: {geo.particles_across} particles across, Re = "
                 f"{v0 * geo.width / phys.viscosity:.3g}", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3, fontsize=8)
    ax_err.set_xlabel("|v_x - v_series| / v0 (floored at 1e-8)")
    ax_err.set_ylabel("y / L")
    ax_err.set_ylim(0, 1)
    ax_err.set_title("error of each particle at the compared times", fontsize=10)
    ax_err.grid(True, alpha=0.3)
    ax_err.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, fontsize=7)
    return save_figure(fig, path)


def plot_vortex_decay(result: Any, exact_velocity: Any, path: str | Path | None) -> Any:
    """The Taylor-Green vortex: (a) the largest speed over time against the exact decay
    U e^(bt), with the L1 error of the speed on a second axis; (b) each particle's speed
    error |v| - |v_exact| at the end, on the positions it has then."""
    case, hist = result.case, result.history
    fig, (ax, ax_map) = subplots(1, 2, figsize=(11.5, 4.6))
    fig.subplots_adjust(wspace=0.5)  # room for the right axis of (a) beside (b)
    t = np.asarray(hist.get("t", []))
    if t.size:
        top = case.physics.velocity * np.exp(-8 * np.pi**2 * case.physics.viscosity
                                             / case.geometry.length**2 * t)
        ax.semilogy(t, hist["max_speed"], lw=1.4, label="largest speed, SPH")
        ax.semilogy(t, top, "k--", lw=1.0, label="U exp(bt), exact")
        err_ax = ax.twinx()
        err_ax.plot(t, hist["l1_velocity_error"], color="C3", lw=1.0,
                    label="L1 error of the speed (right)")
        err_ax.set_ylabel("L1 error of the speed")
        err_ax.set_ylim(0, max(0.05, 1.1 * float(np.nanmax(hist["l1_velocity_error"]))))
        lines = ax.get_lines() + err_ax.get_lines()
        ax.legend(lines, [ln.get_label() for ln in lines], loc="upper center",
                  bbox_to_anchor=(0.5, -0.14), ncol=2, fontsize=8)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("largest speed |v| (m/s)")
    ax.set_title(f"{case.name}: {case.geometry.nx} x {case.geometry.nx} particles, Re = "
                 f"{case.physics.velocity * case.geometry.length / case.physics.viscosity:g}",
                 fontsize=10)
    ax.grid(True, alpha=0.3)
    tank = result.tank
    err = np.linalg.norm(tank.v, axis=1) - np.linalg.norm(exact_velocity(case, tank.x,
                                                                         result.summary["t_end"]),
                                                        axis=1)
    largest = max(float(np.abs(err).max()), 1e-300)
    dots = ax_map.scatter(tank.x[:, 0], tank.x[:, 1], c=err, s=4, cmap="RdBu_r",
                          vmin=-largest, vmax=largest)
    fig.colorbar(dots, ax=ax_map, label="|v| - |v_exact| (m/s)")
    ax_map.set_aspect("equal")
    ax_map.set_xlim(0, case.geometry.length)
    ax_map.set_ylim(0, case.geometry.length)
    ax_map.set_xlabel("x (m)")
    ax_map.set_ylabel("y (m)")
    ax_map.set_title(f"speed error at t = {result.summary['t_end']:.3g} s", fontsize=10)
    return save_figure(fig, path)


def plot_drop(result: Any, exact: Any, path: str | Path | None) -> Any:
    """A free drop: (a) the particles at the end, coloured by pressure, inside the exact
    ellipse's outline (the circle they started as, dotted); (b) the semi-axes along x and y
    over time (the outermost particles' far edges) against the exact ones; (c) the centre
    pressure and the kinetic energy over time, each over its exact value at t = 0."""
    case, hist, tank = result.case, result.history, result.tank
    fig, (ax_d, ax_a, ax_p) = subplots(1, 3, figsize=(15.5, 4.8))
    fig.subplots_adjust(wspace=0.32)
    nf, r = tank.n_fluid, case.geometry.radius
    t = np.asarray(hist.get("t", [0.0]))
    end = exact(case, t[-1:])
    theta = np.linspace(0.0, 2.0 * math.pi, 200)
    p = tank.p[:nf]
    dots = ax_d.scatter(tank.x[:nf, 0], tank.x[:nf, 1], c=p, s=max(1.0, 8000.0 / nf),
                        cmap="viridis", linewidths=0)
    fig.colorbar(dots, ax=ax_d, label="pressure (Pa)", shrink=0.85)
    ax_d.plot(end["semi_axis_x"][0] * np.cos(theta), end["semi_axis_y"][0] * np.sin(theta),
              "k--", lw=1.2, label="exact ellipse")
    ax_d.plot(r * np.cos(theta), r * np.sin(theta), ":", color="0.55", lw=1.0,
              label="the circle at t = 0")
    ax_d.set_aspect("equal")
    ax_d.legend(loc="upper right", fontsize=7)
    ax_d.set_title(f"(a) {case.name} at t = {t[-1]:.4g} s", fontsize=10)
    ax_d.set_xlabel("x (m)")
    ax_d.set_ylabel("y (m)")
    ref = exact(case, t)
    for key, colour, label in (("semi_axis_x", "C0", "along x"), ("semi_axis_y", "C1",
                                                                    "along y")):
        ax_a.plot(t, hist[key], color=colour, lw=1.5, label=f"SPH, {label}")
        ax_a.plot(t, ref[key], "--", color="k", lw=0.9)
    ax_a.plot([], [], "k--", lw=0.9, label="exact")
    ax_a.set_xlabel("t (s)")
    ax_a.set_ylabel("semi-axis (m)")
    ax_a.set_title("(b) the semi-axes: outermost particles' far edges", fontsize=10)
    ax_a.legend(fontsize=8)
    ax_a.grid(True, alpha=0.3)
    p0, ke0 = float(ref["centre_pressure"][0]), float(ref["kinetic_energy"][0])
    ax_p.plot(t, np.asarray(hist["centre_pressure"]) / p0, color="C2", lw=1.4,
              label="centre pressure, SPH")
    ax_p.plot(t, ref["centre_pressure"] / p0, "--", color="C2", lw=0.9, label="exact")
    ax_p.plot(t, np.asarray(hist["kinetic_energy"]) / ke0, color="C3", lw=1.4,
              label="kinetic energy, SPH")
    ax_p.plot(t, ref["kinetic_energy"] / ke0, "--", color="C3", lw=0.9, label="exact")
    ax_p.set_xlabel("t (s)")
    ax_p.set_ylabel("over the exact value at t = 0")
    ax_p.set_title("(c) centre pressure and kinetic energy", fontsize=10)
    ax_p.legend(fontsize=8)
    ax_p.grid(True, alpha=0.3)
    return save_figure(fig, path)


def plot_energy_budget(result: Any, path: str | Path | None) -> Any:
    """The energy budget over time: the kinetic, potential and elastic energy (each from its
    start), the work of each term that is not conservative, and the residual E - E0 less
    that work (what the budget cannot explain: the time integration's error), all in the
    potential energy released."""
    hist, s = result.history, result.summary
    t = hist["t"]
    released = s.get("energy_released") or 1.0
    fig, (ax, ax_r) = subplots(1, 2, figsize=(12, 5.2))
    for key, label in (("kinetic_energy", "kinetic"), ("potential_energy", "potential"),
                       ("elastic_energy", "elastic (Eq. 8)")):
        ax.plot(t, (hist[key] - hist[key][0]) / released, label=label)
    for key in sorted(k for k in hist if k.startswith("work_")):
        if np.any(hist[key] != 0.0):
            ax.plot(t, hist[key] / released, "--", label=f"work of {key[5:].replace('_', ' ')}")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("energy / potential energy released")
    ax.set_title("the energy budget, each from its start", fontsize=10)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3, fontsize=8)  # off the data
    ax.grid(True, alpha=0.3)
    ax_r.plot(t, hist["energy_residual"] / released, color="tab:red")
    ax_r.axhline(0.0, color="0.5", lw=0.8)
    ax_r.set_xlabel("t (s)")
    ax_r.set_ylabel("(E - E0 - work) / released")
    ax_r.set_title(f"residual: largest {100 * s.get('energy_residual_max_rel', math.nan):.3f} "
                   "% of the released potential energy", fontsize=10)
    ax_r.grid(True, alpha=0.3)
    return save_figure(fig, path)


def plot_probes(result: Any, path: str | Path | None) -> Any:
    """Each probe's pressure p* = p/(rho0 g H) over t* = t sqrt(g/H), beside Lobovsky et al.'s
    (2014) sensor of the same name when the tank has their shape."""
    from .experiments import DATA_FILES

    case, hist, s = result.case, result.history, result.summary
    geo, phys = case.geometry, case.physics
    t_star = hist["t"] * np.sqrt(phys.gravity / geo.column_height)
    scale = phys.rho0 * phys.gravity * geo.column_height
    probes = list(case.probes)
    fig, axes = subplots(len(probes), 1, figsize=(9, 2.6 * len(probes) + 0.6), squeeze=False,
                         sharex=True)
    for ax, q in zip(axes[:, 0], probes, strict=False):
        ax.plot(t_star, hist[f"probe_{q.name}"] / scale, "-", lw=0.9,
                label=f"pysph-edu, {q.name} at y = {1000 * q.y:g} mm (from the {q.source})")
        row = s.get("probes", {}).get(q.name, {})
        if "impact_time_error" in row and f"lobovsky_{q.name}" in DATA_FILES:
            exp = load_points(f"lobovsky_{q.name}")
            exp = exp[np.argsort(exp[:, 0])]
            ax.plot(exp[:, 0], exp[:, 1], "k.", ms=3, label="Lobovsky et al. (2014)")
            ax.set_title(f"{q.name}: impact {row['impact_time']:.2f} (exp. "
                         f"{row['impact_time_experiment']:.2f}), plateau {row['plateau']:.3f} "
                         f"(exp. {row['plateau_experiment']:.3f}), peak {row['peak']:.2f} "
                         f"(exp. {row['peak_experiment']:.2f})", fontsize=9)
        ax.axvspan(4.0, 6.0, color="0.92", zorder=0)
        ax.set_ylabel("p* = p / (ρ g H)")
        ax.legend(fontsize=8, loc="upper left")
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("t* = t sqrt(g/H)")
    fig.suptitle(f"wall pressure; {gate_label(case)}", fontsize=10)
    return save_figure(fig, path)
