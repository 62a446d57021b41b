"""The free surface's references: the experiments of Section 5.3 and a second code.

The dam break's data (Martin & Moyce 1952, Koshizuka & Oka 1996, Lobovsky et al. 2014,
in ``pysph_edu/data``), TrixiParticles' published runs of the same tank (a second code,
not an experiment), Ritter's dry-bed front, and the measures a free surface is compared by:
the water depth and its front, the mark times and the offset dT0, the late slope, the
energy budget's figures, the wall pressure's impact and plateau (:func:`free_surface_figures`,
:func:`front_validation`, :func:`probe_figures`).
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .case import Case


def thin(rows: NDArray, most: int = 2000) -> list:
    """At most ``most`` rows of a history (every k-th, the last one kept), for summary.json."""
    step = max(1, math.ceil(rows.shape[0] / most))
    keep = np.unique(np.append(np.arange(0, rows.shape[0], step), rows.shape[0] - 1))
    return rows[keep].tolist()


HEIGHT_WINDOW_TAU = 3.0
"""The residual column is compared with Martin & Moyce up to this tau = t sqrt(g/a); the wave
reflected from the far wall comes back near tau = 4.9."""

FRONT_WINDOW_T = (0.5, 3.0)
"""The front is compared over T = t sqrt(2g/a) in this window."""

LATE_SLOPE_WINDOW_T = (1.5, 3.0)
"""The late slope dZ/dT of a front is fitted over this window (Martin & Moyce's: 1.38)."""

FRONT_DEPTH = 0.05
"""h* of the depth front, in column widths a (output.front_depth's default)."""

LOBOVSKY_SHAPE = (2.0, 1.61 / 0.3)
"""Lobovsky et al.'s (2014) column length and tank length in column heights H: the shape
their pressures, in t* = t sqrt(g/H) and p* = p/(rho g H), hold for."""

PLATEAU_WINDOW = (4.0, 6.0)
"""The plateau of a wall pressure after the impact: its mean over t* in this window."""


DATA_FILES = {
    "martin_moyce_front": "martin_moyce_1952_front_n2.csv",
    "martin_moyce_height": "martin_moyce_1952_height_n2.csv",
    "koshizuka_oka_front": "koshizuka_oka_1996_front.csv",
    "lobovsky_P1": "lobovsky_2014_pressure_p1_3mm.csv",
    "lobovsky_P3": "lobovsky_2014_pressure_p3_30mm.csv",
    "lobovsky_P4": "lobovsky_2014_pressure_p4_80mm.csv",
}
"""The tabulated points shipped with the package (sources in each file's header)."""


def _data_dir() -> Path:
    return Path(__file__).resolve().parent / "data"


def load_points(name: str) -> NDArray:
    """The (n, 2) points of one data set of :data:`DATA_FILES`."""
    return _read_csv(_data_dir() / DATA_FILES[name])


def _read_csv(path: Path) -> NDArray:
    rows = []
    for line in path.read_text(encoding="utf-8").splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        try:
            rows.append([float(v) for v in line.split(",")[:2]])
        except ValueError:
            continue  # the header row
    return np.array(rows)


SECOND_CODE_FILES = {int(match.group(1)): path.name
                     for path in sorted(_data_dir().glob("trixiparticles_*_H*.csv"))
                     if (match := re.search(r"_H(\d+)\.csv$", path.name))}
"""TrixiParticles.jl's published 2D reference runs of the dam break of Lobovsky et al.'s shape
(MIT licence; their settings in each file's header), by H/dx."""

SECOND_CODE_MARK = 2.5
"""The front's mark at which its time is compared: Z = x / W = 2.5 (W the column's width)."""


def second_code_run(resolution: int) -> dict[str, NDArray]:
    """The columns of TrixiParticles' run at H/dx = ``resolution``: t_star, front_Z, p1..p4."""
    path = _data_dir() / SECOND_CODE_FILES[resolution]
    lines = [line for line in path.read_text(encoding="utf-8").splitlines()
             if line.strip() and not line.startswith("#")]
    names = lines[0].split(",")
    values = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    return {name: values[:, k] for k, name in enumerate(names)}


def first_crossing(t: NDArray, values: NDArray, level: float) -> float:
    """The first t at which ``values`` reaches ``level`` (linearly between samples; NaN if
    never)."""
    hit = np.flatnonzero(np.asarray(values) >= level)
    if hit.size == 0:
        return math.nan
    k = int(hit[0])
    if k == 0:
        return float(t[0])
    v0, v1 = values[k - 1], values[k]
    return float(t[k - 1] + (level - v0) * (t[k] - t[k - 1]) / (v1 - v0))


def front_figures(t_star: NDArray, z: NDArray) -> dict[str, float]:
    """What a particle-centre front Z(t*) gives for comparing two codes: the time at which
    it reaches Z = 2.5 and its Z at t* = 1 and 2."""
    return {"front_time_at_2_5_W": first_crossing(t_star, z, SECOND_CODE_MARK),
            "front_Z_at_t_star_1": float(np.interp(1.0, t_star, z)) if t_star[-1] >= 1 else
            math.nan,
            "front_Z_at_t_star_2": float(np.interp(2.0, t_star, z)) if t_star[-1] >= 2 else
            math.nan}


def second_code_figures(case: Case, hist: dict[str, NDArray]) -> dict[str, Any]:
    """A dam break of Lobovsky et al.'s shape against TrixiParticles' run at the same H/dx
    (when one was published: 40, 80, 400): the particle-centre front's time at Z = 2.5 and
    its Z at t* = 1 and 2, and each probe's onset and plateau (a probe named P1..P4 against
    their p1..p4), beside theirs; ``front_time_at_2_5_W`` for any resolution."""
    geo, phys = case.geometry, case.physics
    height, width = geo.column_height, geo.column_width
    t_star = hist["t"] * math.sqrt(phys.gravity / height)
    out: dict[str, Any] = front_figures(t_star, hist["front_centre"] / width) \
        if "front_centre" in hist else {}
    resolution = round(height / geo.dx)
    if resolution not in SECOND_CODE_FILES or not out:
        return out
    theirs = second_code_run(resolution)
    ref = front_figures(theirs["t_star"], theirs["front_Z"])
    row: dict[str, Any] = {"code": "TrixiParticles.jl (published 2D reference run)",
                           "resolution": resolution,
                           **{f"{k}_second_code": v for k, v in ref.items()}}
    scale = phys.rho0 * phys.gravity * height
    for q in case.probes:
        key, column = f"probe_{q.name}", q.name.lower()
        if key in hist and column in theirs:
            mine = pressure_figures(t_star, hist[key] / scale)
            other = pressure_figures(theirs["t_star"], theirs[column])
            row[q.name] = {"onset": mine["impact_time"], "onset_second_code":
                           other["impact_time"], "plateau": mine["plateau"],
                           "plateau_second_code": other["plateau"]}
    out["second_code"] = row
    return out


def ritter_front(big_t: NDArray) -> NDArray:
    """Ritter's dry-bed solution for the front, Z = 1 + 2T (T = t sqrt(2g/a), Z = x/a)."""
    return 1.0 + 2.0 * np.asarray(big_t, dtype=np.float64)


def relative_errors(t_sim: NDArray, z_sim: NDArray, points: NDArray, lo: float, hi: float,
                    shift: float = 0.0) -> NDArray:
    """|Z_sim(T - shift) - Z_exp| / Z_exp at the experimental T in [lo, hi]."""
    sel = (points[:, 0] >= lo) & (points[:, 0] <= hi)
    t_exp, z_exp = points[sel, 0], points[sel, 1]
    z = np.interp(t_exp - shift, t_sim, z_sim)
    return np.abs(z - z_exp) / z_exp


def best_shift(t_sim: NDArray, z_sim: NDArray, points: NDArray, lo: float, hi: float,
               span: float = 1.0) -> tuple[float, float]:
    """The constant time shift (in T units) that minimises the mean relative error."""
    shifts = np.linspace(-span, span, 2001)
    means = [float(relative_errors(t_sim, z_sim, points, lo, hi, s).mean()) for s in shifts]
    i = int(np.argmin(means))
    return float(shifts[i]), means[i]


def free_surface_figures(case: Case, hist: dict[str, NDArray]) -> dict[str, Any]:
    """The front Z = x/a against T = t sqrt(2g/a) and the residual column against
    tau = t sqrt(g/a), compared with the experiments over the windows they are defined on."""
    geo, g = case.geometry, case.physics.gravity
    a = geo.column_width
    big_t = hist["t"] * math.sqrt(2 * g / a)
    z = hist["front"] / a
    tau = hist["t"] * math.sqrt(g / a)
    height = hist["height"] / geo.column_height
    mm_front = load_points("martin_moyce_front")
    mm_height = load_points("martin_moyce_height")
    ko_front = load_points("koshizuka_oka_front")
    figures: dict[str, Any] = {"reference": "Martin & Moyce (1952), Koshizuka & Oka (1996)",
                               "time_shift_applied": 0.0}
    lo, hi = FRONT_WINDOW_T
    if big_t[-1] >= hi:
        e = relative_errors(big_t, z, mm_front, lo, hi)
        shift, mean_after = best_shift(big_t, z, mm_front, lo, hi)
        e_shift = relative_errors(big_t, z, mm_front, lo, hi, shift)
        ko = relative_errors(big_t, z, ko_front, lo, hi)
        ko_shift = relative_errors(big_t, z, ko_front, lo, hi, shift)
        figures.update({
            "front_error_mean_koshizuka_oka_after_shift": float(ko_shift.mean()),
            "front_error_max_koshizuka_oka": float(ko.max()),
            "front_error_mean": float(e.mean()),
            "front_error_max": float(e.max()),
            "front_best_shift_T": shift,
            "front_error_mean_after_shift": mean_after,
            "front_error_max_after_shift": float(e_shift.max()),
            "front_error_mean_koshizuka_oka": float(ko.mean()),
        })
    if big_t[-1] >= hi and "depth_front" in hist:
        # the validation report: the depth front under the names, the tip beside it
        figures.update(front_validation(big_t, hist["depth_front"] / a))
        figures.update({f"{k}_tip": v for k, v in front_validation(big_t, z).items()
                        if not k.startswith("mark_T_experiment") and k != "mark_Z"})
    if tau[-1] >= HEIGHT_WINDOW_TAU:
        sel = mm_height[:, 0] <= HEIGHT_WINDOW_TAU
        hh = np.interp(mm_height[sel, 0], tau, height)
        rel = np.abs(hh - mm_height[sel, 1]) / mm_height[sel, 1]
        figures.update({"height_error_mean": float(rel.mean()),
                        "height_error_max": float(rel.max()),
                        "height_window_tau": HEIGHT_WINDOW_TAU})
    return figures | free_surface_histories(hist)


def free_surface_histories(hist: dict[str, NDArray]) -> dict[str, Any]:
    """The histories of every dam break, whatever its column's shape (thinned, as (t, value)
    rows): the tip front, the depth front, the height at the back wall, the kinetic energy."""
    out = {f"{name}_raw": thin(np.column_stack([hist["t"], hist[name]]))
           for name in ("front", "depth_front", "height", "kinetic_energy") if name in hist}
    return out


def experiments_disagreement() -> float:
    """How far the two dam-break experiments are from each other, measured as a run's front
    is (``front_error_mean``): Koshizuka & Oka's front, interpolated at Martin & Moyce's
    times T in FRONT_WINDOW_T, against Martin & Moyce's, mean relative difference (5.5 %):
    the experiments' own scatter, the tolerance a run's front can be judged by."""
    mm, ko = load_points("martin_moyce_front"), load_points("koshizuka_oka_front")
    return float(relative_errors(ko[:, 0], ko[:, 1], mm, *FRONT_WINDOW_T).mean())


# ------------------------------------------------------------ the dam break's measures


def water_depth(x: NDArray, volume: NDArray, kernel_name: str, h: float, width: float,
                dx: float) -> tuple[NDArray, NDArray]:
    """The water depth along the bed, the fluid's volume per unit length smoothed by the
    kernel in one dimension: d(x) = sum_a V_a W_1(x - x_a, h), with V_a = m_a / rho_a.

    The volumes are shared between the two nearest points of a grid dx/8 apart
    (cloud in cell), which is then convolved with W_1 sampled on it: second order in the
    grid, exact for the total volume. Returns the grid over [0, width] and d there (m).
    """
    from .kernels import kernel  # the Fortran kernel, in one dimension

    step = dx / 8.0
    n = int(math.ceil(width / step)) + 1
    grid = np.arange(n) * step
    s = np.clip(x / step, 0.0, n - 1.000001)
    i = np.floor(s).astype(np.int64)
    frac = s - i
    deposit = np.bincount(i, volume * (1.0 - frac), minlength=n) + np.bincount(
        i + 1, volume * frac, minlength=n)
    reach = int(math.ceil(support_reach(kernel_name) * h / step))
    offsets = np.arange(-reach, reach + 1) * step
    w, _ = kernel(kernel_name, np.abs(offsets), h, 1)
    return grid, np.convolve(deposit, w, mode="same")


def support_reach(kernel_name: str) -> float:
    """The kernel's support radius in smoothing lengths (k of kh)."""
    from .kernels import support_factor

    return float(support_factor(kernel_name))


def depth_front(grid: NDArray, depth: NDArray, h_star: float) -> float:
    """The largest x where the water depth reaches h_star, linearly between the grid's
    points (0 if it reaches it nowhere)."""
    above = np.flatnonzero(depth >= h_star)
    if above.size == 0:
        return 0.0
    k = int(above[-1])
    if k + 1 >= grid.size:
        return float(grid[k])
    d0, d1 = depth[k], depth[k + 1]
    return float(grid[k] + (grid[k + 1] - grid[k]) * (d0 - h_star) / (d0 - d1))


def mark_times(big_t: NDArray, z: NDArray, marks: NDArray) -> NDArray:
    """The first T at which the front z(T) reaches each mark Z_k, linearly between the
    records (NaN for a mark it never reaches)."""
    out = np.full(len(marks), math.nan)
    for k, mark in enumerate(marks):
        hit = np.flatnonzero(z >= mark)
        if hit.size == 0:
            continue
        j = int(hit[0])
        if j == 0:
            out[k] = big_t[0]
            continue
        z0, z1 = z[j - 1], z[j]
        out[k] = big_t[j - 1] + (big_t[j] - big_t[j - 1]) * (mark - z0) / (z1 - z0)
    return out


def late_slope(big_t: NDArray, z: NDArray, lo: float = LATE_SLOPE_WINDOW_T[0],
               hi: float = LATE_SLOPE_WINDOW_T[1]) -> float:
    """dZ/dT fitted by least squares over T in [lo, hi]."""
    sel = (big_t >= lo) & (big_t <= hi)
    if np.count_nonzero(sel) < 2:
        return math.nan
    return float(np.polyfit(big_t[sel], z[sel], 1)[0])


def front_noise(big_t: NDArray, z: NDArray, lo: float = FRONT_WINDOW_T[0],
                hi: float = FRONT_WINDOW_T[1]) -> float:
    """The front's own noise over T in [lo, hi]: the rms distance of z(T) from the cubic
    fitted to it by least squares (in the units of z), what no comparison can resolve."""
    sel = (big_t >= lo) & (big_t <= hi)
    if np.count_nonzero(sel) < 5:
        return math.nan
    fit = np.polyval(np.polyfit(big_t[sel], z[sel], 3), big_t[sel])
    return float(np.sqrt(np.mean((z[sel] - fit) ** 2)))


def front_validation(big_t: NDArray, z: NDArray) -> dict[str, Any]:
    """One front Z(T) against the experiments over FRONT_WINDOW_T: the T at which it reaches
    each of Martin & Moyce's marks (those measured in the window); the one offset ΔT0 that
    fits their times best (least squares: the mean of T_exp - T_run over the marks), and the
    mean relative error of Z after it; the errors with no offset, against Martin & Moyce and
    Koshizuka & Oka; the late slope dZ/dT over LATE_SLOPE_WINDOW_T and the front's noise."""
    lo, hi = FRONT_WINDOW_T
    mm, ko = load_points("martin_moyce_front"), load_points("koshizuka_oka_front")
    sel = (mm[:, 0] >= lo) & (mm[:, 0] <= hi)
    times = mark_times(big_t, z, mm[sel, 1])
    reached = np.isfinite(times)
    delta = float(np.mean(mm[sel, 0][reached] - times[reached])) if reached.any() \
        else math.nan
    after = relative_errors(big_t, z, mm, lo, hi, delta) if math.isfinite(delta) \
        else np.array([math.nan])
    unshifted = relative_errors(big_t, z, mm, lo, hi)
    return {
        "mark_Z": [float(v) for v in mm[sel, 1]],
        "mark_T_experiment": [float(v) for v in mm[sel, 0]],
        "mark_T": [float(v) for v in times],
        "delta_T0": delta,
        "residual_after_offset_mean": float(after.mean()),
        "residual_after_offset_max": float(after.max()),
        "unshifted_mean_error": float(unshifted.mean()),
        "unshifted_max_error": float(unshifted.max()),
        "unshifted_mean_error_koshizuka_oka": float(
            relative_errors(big_t, z, ko, lo, hi).mean()),
        "late_slope": late_slope(big_t, z),
        "noise": front_noise(big_t, z),
    }


def energy_figures(hist: dict[str, NDArray]) -> dict[str, Any]:
    """The energy budget of a run from its history: the potential energy released (the
    most the potential energy has fallen below its start), the residual E - E0 less the
    work of the terms that are not conservative, largest and last, relative to it, and
    each term's work at the end."""
    potential = hist["potential_energy"]
    released = float(np.max(potential[0] - potential))
    residual = hist["energy_residual"]
    scale = released if released > 0 else math.nan
    out: dict[str, Any] = {
        "energy_released": released,
        "energy_residual_max_rel": float(np.max(np.abs(residual)) / scale),
        "energy_residual_final_rel": float(residual[-1] / scale),
    }
    for key in hist:
        if key.startswith("work_"):
            out[f"{key}_rel"] = float(hist[key][-1] / scale)
    return out


def lobovsky_shape(column_width: float, column_height: float, tank_width: float) -> bool:
    """Whether a dam break has Lobovsky et al.'s shape (column 2H long, tank 5.37 H), within
    1 %: then their pressures, made dimensionless by H, are its reference."""
    return (abs(column_width / column_height / LOBOVSKY_SHAPE[0] - 1.0) < 0.01
            and abs(tank_width / column_height / LOBOVSKY_SHAPE[1] - 1.0) < 0.01)


def impact_time(t_star: NDArray, p_star: NDArray, threshold: float = 0.1) -> float:
    """The first t* at which p* rises to ``threshold`` (linearly between the samples)."""
    hit = np.flatnonzero(p_star >= threshold)
    if hit.size == 0:
        return math.nan
    j = int(hit[0])
    if j == 0:
        return float(t_star[0])
    p0, p1 = p_star[j - 1], p_star[j]
    return float(t_star[j - 1] + (t_star[j] - t_star[j - 1]) * (threshold - p0) / (p1 - p0))


def pressure_figures(t_star: NDArray, p_star: NDArray) -> dict[str, float]:
    """A wall pressure's impact time (first rise to p* = 0.1), its peak and where it is, and
    its plateau (mean over PLATEAU_WINDOW, NaN if the series ends before)."""
    lo, hi = PLATEAU_WINDOW
    sel = (t_star >= lo) & (t_star <= hi)
    k = int(np.argmax(p_star))
    return {"impact_time": impact_time(t_star, p_star), "peak": float(p_star[k]),
            "peak_time": float(t_star[k]),
            "plateau": float(np.mean(p_star[sel])) if t_star[-1] >= hi and sel.any()
            else math.nan}


def probe_figures(case: Case, hist: dict[str, NDArray]) -> dict[str, Any]:
    """Each probe's series in t* = t sqrt(g/H) and p* = p/(rho0 g H); for a probe named as a
    sensor of Lobovsky et al. (P1, P3, P4) in a tank of their shape, its impact time, peak
    and plateau beside theirs: ``impact_time_error`` (t*), ``plateau_rel_error``, ``peak``
    and ``peak_experiment``."""
    geo, phys = case.geometry, case.physics
    height = geo.column_height
    t_star = hist["t"] * math.sqrt(phys.gravity / height)
    scale = phys.rho0 * phys.gravity * height
    shaped = lobovsky_shape(geo.column_width, height, geo.tank_width)
    probes: dict[str, Any] = {}
    for q in case.probes:
        key = f"probe_{q.name}"
        if key not in hist:
            continue
        p_star = hist[key] / scale
        row: dict[str, Any] = {"x": q.x, "y": q.y, "from": q.source,
                               **pressure_figures(t_star, p_star)}
        if shaped and f"lobovsky_{q.name}" in DATA_FILES:
            exp = load_points(f"lobovsky_{q.name}")
            exp = exp[np.argsort(exp[:, 0])]
            ref = pressure_figures(exp[:, 0], exp[:, 1])
            row.update({
                "reference": "Lobovsky et al. (2014)",
                "impact_time_experiment": ref["impact_time"],
                "impact_time_error": row["impact_time"] - ref["impact_time"],
                "peak_experiment": ref["peak"],
                "plateau_experiment": ref["plateau"],
                "plateau_rel_error": (row["plateau"] - ref["plateau"]) / ref["plateau"],
            })
        probes[q.name] = row
    return {"probes": probes} if probes else {}
