"""The dam break's verification and validation, kept apart: four resolutions, one table.

    python scripts/dam_break_study.py [--resolutions 16,32,64,128] [--gate LAW] [--out DIR]
                                      [--t-end 4.4] [--lobovsky 20,40,80] [--workers 2]

Every run is `cases/dam_break.toml` as it is, with only these keys set here: the resolution
(dx = a/n), the end time (T = 4.4, past the check's window T in [0.5, 3], and tau = 3.1 for
the residual column), the gate's law (geometry.gate) and the depth front's h*
(output.front_depth): the kernel's support radius at the coarsest resolution (4 dx at a/16:
0.25 a), the same at every resolution, so that the measure is the same depth everywhere and
never thinner than what the coarsest run resolves.

Solution verification (the code solves its equations), for measures that mean the same at
every level: the depth front's mean Z = x/a over T in [0.5, 3] and its Z at T = 2; the
potential energy released by T = 2 (in the column's potential energy above the bed) and the
fluid's centroid x_c/a at T = 2 (integral measures); with --lobovsky, P1's impulse (the
integral of p* over t* in [2, 3.5]) and onset (the first p* >= 0.1) in dam_break_lobovsky.
For each, the observed order and the numerical uncertainty U_num of the finest level by the
least-squares procedure of Eca & Hoekstra (2014; pysph_edu.uncertainty): monotone,
oscillatory or divergent as the data say, the factor of safety 1.25 or 3 as it prescribes.
Also the energy budget's residual (E - E0 less the work of the dissipative terms and the
walls) at its largest, in the potential energy released.

Validation (the equations describe the experiment): per resolution, the depth front (and the
tip front beside it) against Martin & Moyce: the offset dT0 that fits their mark times best,
the mean error after it, the error with no offset against Martin & Moyce and Koshizuka & Oka,
the late slope dZ/dT over T in [1.5, 3]; and one table of E = S - D (the finest level's
figure less the experiment's) beside U_num and the experiments' own scatter (the two front
experiments' 5.5 %; the gates' lift, which neither experiment gave, is not in it), for the
front against Martin & Moyce and P1's plateau against Lobovsky et al. (2014).

Everything goes to DIR/study.json (names that scripts read: `measures.<name>.{values,
observed_order, u_num, convergence}`, `validation`, `depth_front_differences`, `levels` with
`resolution`, `energy_residual_max_rel`, `delta_T0`, `residual_after_offset_mean`,
`unshifted_mean_error`, `late_slope`; `lobovsky`), the figure DIR/dam_break_study.png (the
fronts against both experiments, with no offset and with dT0, at every resolution; the energy
residual beside them) and one folder per run. Exit status 1 if a check fails; a validation
check that fails is a finding, printed as one.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

VALIDATIONS = [
    ("dam_break_study", ["--resolutions", "16,32,64,128", "--gate", "instant",
                         "--lobovsky", "20,40,80"]),
    ("dam_break_study_froude", ["--resolutions", "16,32,64", "--gate", "froude"]),
]
"""The runs `make validate` makes of this script (scripts/validate.py): a folder and its
arguments."""

A = 0.146  # m: the column width a of cases/dam_break.toml
G = 9.81
T_OF_t = math.sqrt(2 * G / A)  # T = t sqrt(2 g / a)
WINDOW = (0.5, 3.0)
LEVEL_NAMES = (
    "energy_residual_max_rel",
    "delta_T0",
    "residual_after_offset_mean",
    "unshifted_mean_error",
    "late_slope",
)


def with_history(summary: dict[str, Any], result: Any) -> dict[str, Any]:
    """A run's summary with the histories the study reads, as lists."""
    s = dict(summary)
    hist = result.history
    s["history"] = {
        k: hist[k].tolist()
        for k in ("t", "depth_front", "front", "energy_residual", "potential_energy",
                  "centroid_x", "probe_P1")
        if k in hist
    }
    return s


def front_at(s: dict[str, Any], key: str, big_t: np.ndarray) -> np.ndarray:
    h = s["history"]
    return np.interp(big_t, np.asarray(h["t"]) * T_OF_t, np.asarray(h[key]) / A)


def differences(levels: list[dict[str, Any]], key: str) -> list[float]:
    """The mean |Z_n - Z_2n| over the window for each pair of neighbouring resolutions."""
    big_t = np.linspace(*WINDOW, 501)
    z = [front_at(s, key, big_t) for s in levels]
    return [float(np.mean(np.abs(z[k] - z[k + 1]))) for k in range(len(z) - 1)]


def figure(levels: list[dict[str, Any]], resolutions: list[int], gate: str, path: Path) -> None:
    from pysph_edu.experiments import load_points
    from pysph_edu.plotting import save_figure, subplots

    mm, ko = load_points("martin_moyce_front"), load_points("koshizuka_oka_front")
    n = len(levels)
    fig, axes = subplots(1, n + 1, figsize=(4.6 * (n + 1), 4.4), squeeze=False)
    for ax, s, res in zip(axes[0], levels, resolutions, strict=False):
        h = s["history"]
        big_t = np.asarray(h["t"]) * T_OF_t
        z = np.asarray(h["depth_front"]) / A
        ax.plot(big_t, z, "-", color="tab:green", label="depth front, no offset")
        ax.plot(
            big_t + s["delta_T0"],
            z,
            "--",
            color="tab:green",
            label=f"depth front at T - {s['delta_T0']:.3f}",
        )
        ax.plot(
            big_t,
            np.asarray(h["front"]) / A,
            "-",
            color="tab:blue",
            lw=0.8,
            label="tip front, no offset",
        )
        ax.plot(mm[:, 0], mm[:, 1], "ko", ms=4, label="Martin & Moyce (1952)")
        ax.plot(
            ko[:, 0],
            ko[:, 1],
            "s",
            mfc="none",
            color="tab:red",
            ms=4,
            label="Koshizuka & Oka (1996)",
        )
        ax.axvspan(*WINDOW, color="0.92", zorder=0)
        ax.set_xlim(0, 4.5)
        ax.set_ylim(1, 4.2)
        ax.set_xlabel("T = t sqrt(2g/a)")
        ax.set_ylabel("Z = x / a")
        ax.set_title(
            f"a/{res}: no offset {100 * s['unshifted_mean_error']:.1f} %, after "
            f"{100 * s['residual_after_offset_mean']:.1f} %",
            fontsize=9,
        )
        ax.legend(fontsize=7, loc="upper left")
        ax.grid(True, alpha=0.3)
    ax = axes[0][n]
    for s, res in zip(levels, resolutions, strict=False):
        h = s["history"]
        ax.plot(
            np.asarray(h["t"]) * T_OF_t,
            np.asarray(h["energy_residual"]) / s["energy_released"],
            label=f"a/{res}",
        )
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("T = t sqrt(2g/a)")
    ax.set_ylabel("(E - E0 - work) / released")
    ax.set_title("energy budget's residual", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.suptitle(f"dam break study, gate: {gate}", fontsize=10)
    save_figure(fig, path)


def lobovsky_rows(s: dict[str, dict[str, Any]], resolutions: list[int]) -> list[dict[str, Any]]:
    rows = []
    for n in resolutions:
        run = s[f"lobovsky_H{n}"]
        rows.append(
            {
                "resolution": n,
                "particles": run.get("particles"),
                "probes": run.get("probes", {}),
                "blew_up": run.get("blew_up"),
                "energy_residual_max_rel": run.get("energy_residual_max_rel"),
                "wall_time_s": run.get("wall_time_s"),
            }
        )
    return rows


def study_table(
    levels: list[dict[str, Any]], resolutions: list[int], gate: str, depth: float, t_end: float
) -> dict[str, Any]:
    """What DIR/study.json holds: the fronts' differences, their order and noise floor, and
    each resolution's figures."""
    d = differences(levels, "depth_front")
    d_tip = differences(levels, "front")
    orders = [math.log2(d[k] / d[k + 1]) for k in range(len(d) - 1)]
    noise = max(s["noise"] for s in levels)
    return {
        "gate": gate,
        "front_depth": depth,
        "t_end_T": t_end,
        "resolutions": resolutions,
        "depth_front_differences": d,
        "observed_order": orders[0] if orders else math.nan,
        "observed_orders": orders,
        "noise_floor": noise,
        "tip_front_differences": d_tip,
        "levels": [
            {
                "resolution": n,
                **{k: s[k] for k in LEVEL_NAMES},
                **{
                    k: s.get(k)
                    for k in (
                        "unshifted_mean_error_koshizuka_oka",
                        "residual_after_offset_max",
                        "delta_T0_tip",
                        "residual_after_offset_mean_tip",
                        "unshifted_mean_error_tip",
                        "late_slope_tip",
                        "noise",
                        "noise_tip",
                        "mark_T",
                        "mark_T_tip",
                        "mark_T_experiment",
                        "mark_Z",
                        "energy_residual_final_rel",
                        "work_artificial_viscosity_rel",
                        "work_density_diffusion_rel",
                        "work_walls_rel",
                        "height_error_mean",
                        "height_error_max",
                        "particles",
                        "wall_time_s",
                        "wall_penetration_max_dx",
                        "particles_stuck_to_walls",
                    )
                },
            }
            for n, s in zip(resolutions, levels, strict=False)
        ],
    }


def print_table(study: dict[str, Any], levels: list[dict[str, Any]], gate: str) -> None:
    """The study's table: one row per resolution, then the fronts' differences."""
    resolutions, d, d_tip = (
        study["resolutions"],
        study["depth_front_differences"],
        study["tip_front_differences"],
    )
    orders, noise, depth = study["observed_orders"], study["noise_floor"], study["front_depth"]
    t_end = study["t_end_T"]
    print(
        f"\n== dam break study: gate {gate}, h* = {depth:.4g} a, run to T = "
        f"{t_end:g}; window T in [{WINDOW[0]}, {WINDOW[1]}]"
    )
    print(
        f"{'a/n':>6} {'fluid':>7} {'E resid':>8} {'dT0':>7} {'after':>6} {'no off':>7} "
        f"{'K&O':>6} {'slope':>6} {'noise':>7} | {'tip dT0':>7} {'after':>6} {'no off':>7} "
        f"{'slope':>6} | {'height':>6} {'wall s':>7}"
    )
    for n, s in zip(resolutions, levels, strict=False):
        print(
            f"{n:>6} {s['particles']:>7} {100 * s['energy_residual_max_rel']:>7.3f}% "
            f"{s['delta_T0']:>7.3f} {100 * s['residual_after_offset_mean']:>5.1f}% "
            f"{100 * s['unshifted_mean_error']:>6.1f}% "
            f"{100 * s['unshifted_mean_error_koshizuka_oka']:>5.1f}% {s['late_slope']:>6.3f} "
            f"{s['noise']:>7.4f} | {s['delta_T0_tip']:>7.3f} "
            f"{100 * s['residual_after_offset_mean_tip']:>5.1f}% "
            f"{100 * s['unshifted_mean_error_tip']:>6.1f}% {s['late_slope_tip']:>6.3f} | "
            f"{100 * s.get('height_error_mean', math.nan):>5.1f}% {s['wall_time_s']:>7.0f}"
        )
    print(
        "  (E resid: the energy budget's largest residual in the potential energy released; "
        "dT0: the offset\n   that fits Martin & Moyce's mark times; after: mean error after "
        "it; no off: with no offset,\n   against Martin & Moyce, and K&O against Koshizuka & "
        "Oka; slope: dZ/dT over T in [1.5, 3] (M&M 1.38,\n   K&O 1.17); noise: rms about a "
        "cubic fit, in a; height: residual column, tau <= 3, mean)"
    )
    pairs = [f"a/{resolutions[k]}-a/{resolutions[k + 1]}" for k in range(len(d))]
    print(
        "  depth front, mean |Z difference| between neighbouring resolutions: "
        + ", ".join(f"{p} {v:.4f}" for p, v in zip(pairs, d, strict=False))
        + "; observed order "
        + ", ".join(f"{o:.2f}" for o in orders)
        + f"; noise floor {noise:.4f}"
    )
    print(
        "  tip front (for comparison): "
        + ", ".join(f"{p} {v:.4f}" for p, v in zip(pairs, d_tip, strict=False))
    )


MEASURE_T = 2.0
"""T = t sqrt(2g/a) at which the front, the potential energy and the centroid are compared."""

IMPULSE_WINDOW = (2.0, 3.5)
"""t* = t sqrt(g/H) over which P1's impulse is integrated: the impact and the rise after it."""

ORDER_RANGE = (0.8, 2.5)
"""The observed orders the free-surface issue asks of a converging integral measure."""

U_NUM_MOST = 0.01
"""U_num at the finest level, relative to the measure: at most this (the issue's goal)."""

EXPERIMENTS_SCATTER = 0.055
"""What the two front experiments differ by, measured as the front is (experiments.py's
experiments_disagreement: Koshizuka & Oka against Martin & Moyce, mean over the window)."""


def _series(s: dict[str, Any], key: str) -> tuple[np.ndarray, np.ndarray]:
    h = s["history"]
    return np.asarray(h["t"]), np.asarray(h[key])


def level_measures(s: dict[str, Any]) -> dict[str, float]:
    """The integral measures of one dam break run (see the module's docstring)."""
    t, z = _series(s, "depth_front")
    big_t = t * T_OF_t
    window = np.linspace(*WINDOW, 501)
    _, ep = _series(s, "potential_energy")
    _, xc = _series(s, "centroid_x")
    released = (ep[0] - np.interp(MEASURE_T, big_t, ep)) / ep[0]  # of the column's, above the bed
    return {"depth_front_mean": float(np.mean(np.interp(window, big_t, z / A))),
            "depth_front_T2": float(np.interp(MEASURE_T, big_t, z / A)),
            "potential_energy_released_T2": float(released),
            "centroid_T2": float(np.interp(MEASURE_T, big_t, xc / A))}


def impulse_measures(s: dict[str, Any], height: float = 0.3) -> dict[str, float]:
    """P1's impulse (the integral of p* over t* in IMPULSE_WINDOW) and onset of one run of
    dam_break_lobovsky."""
    t, p = _series(s, "probe_P1")
    t_star = t * math.sqrt(G / height)
    p_star = p / (1000.0 * G * height)
    sel = (t_star >= IMPULSE_WINDOW[0]) & (t_star <= IMPULSE_WINDOW[1])
    hit = np.flatnonzero(p_star >= 0.1)
    return {"P1_impulse": float(np.trapezoid(p_star[sel], t_star[sel])),
            "P1_onset": float(t_star[hit[0]]) if hit.size else math.nan}


def measures(levels: list[dict[str, Any]], resolutions: list[int],
             lob_runs: list[dict[str, Any]], lob: list[int]) -> dict[str, Any]:
    """Each measure's values over the levels and what Eca & Hoekstra's procedure says."""
    from pysph_edu.uncertainty import estimate

    out: dict[str, Any] = {}
    per = [level_measures(s) for s in levels]
    for name in per[0]:
        out[name] = estimate([1.0 / n for n in resolutions], [m[name] for m in per]).as_dict()
        out[name]["resolutions"] = resolutions
    if lob_runs:
        per = [impulse_measures(s) for s in lob_runs]
        for name in per[0]:
            out[name] = estimate([1.0 / n for n in lob], [m[name] for m in per]).as_dict()
            out[name]["resolutions"] = lob
    return out


INTEGRAL = ("potential_energy_released_T2", "centroid_T2", "P1_impulse")
"""The integral measures that the issue asks to converge (the fronts and onsets are printed
beside them)."""


def print_measures(study: dict[str, Any]) -> int:
    """The solution verification's table and its checks."""
    failed = 0
    print(f"\n-- solution verification (Eca & Hoekstra 2014), h* = {study['front_depth']:.4g} a; "
          f"T = {MEASURE_T:g}; P1 over t* in {IMPULSE_WINDOW}")
    print(f"  {'measure':<30} {'values, coarsest last':<44} {'kind':<12} {'p':>6} "
          f"{'U_num':>9} {'U_num rel':>9}")
    for name, e in study["measures"].items():
        values = ", ".join(f"{v:.5g}" for v in e["values"])
        p = e["observed_order"]
        u, rel = e["u_num"], e["u_num_rel"]
        print(f"  {name:<30} {values:<44} {e['convergence']:<12} "
              f"{p if p is not None else math.nan:>6.2f} "
              f"{u if u is not None else math.nan:>9.3g} "
              f"{100 * rel if rel is not None else math.nan:>8.2f}%")
    for name in INTEGRAL:
        if name not in study["measures"]:
            continue
        e = study["measures"][name]
        p, rel = e["observed_order"], e["u_num_rel"]
        failed += check("verification", f"{name} converges monotonically, order in "
                        f"{list(ORDER_RANGE)}", e["convergence"] == "monotone" and p is not None
                        and ORDER_RANGE[0] <= p <= ORDER_RANGE[1],
                        f"{e['convergence']}, p = {p if p is not None else math.nan:.2f}")
        failed += check("verification", f"{name}: U_num at the finest level below "
                        f"{100 * U_NUM_MOST:.0f} % of the measure",
                        rel is not None and rel < U_NUM_MOST,
                        f"{100 * rel if rel is not None else math.nan:.2f} %")
    return failed


def validation_table(study: dict[str, Any], levels: list[dict[str, Any]]) -> dict[str, Any]:
    """E = S - D at the finest level beside U_num and the experiments' scatter: the depth
    front's mean over the window against Martin & Moyce's, and P1's plateau against
    Lobovsky et al.'s."""
    from pysph_edu.experiments import load_points

    mm = load_points("martin_moyce_front")
    sel = (mm[:, 0] >= WINDOW[0]) & (mm[:, 0] <= WINDOW[1])
    finest = levels[-1]
    t, z = _series(finest, "depth_front")
    sim = np.interp(mm[sel, 0], t * T_OF_t, z / A)
    front = {"S": float(np.mean(sim)), "D": float(np.mean(mm[sel, 1])),
             "U_num": study["measures"]["depth_front_mean"]["u_num"],
             "U_D": EXPERIMENTS_SCATTER * float(np.mean(mm[sel, 1])),
             "U_D_basis": "the two front experiments' disagreement (5.5 %); the gates' lift, "
                          "which neither experiment gave, is not in it"}
    rows = {"depth_front_mean_vs_martin_moyce": front}
    if study.get("lobovsky"):
        p1 = study["lobovsky"][-1]["probes"].get("P1", {})
        if "plateau" in p1:
            u = study["measures"].get("P1_impulse", {}).get("u_num_rel")
            rows["P1_plateau_vs_lobovsky"] = {
                "S": p1["plateau"], "D": p1["plateau_experiment"],
                "U_num": (u or math.nan) * p1["plateau"],
                "U_D": math.nan,
                "U_D_basis": "their repeats' scatter of the plateau is not in the data; U_num "
                             "is P1's impulse's, relative"}
    for row in rows.values():
        row["E"] = row["S"] - row["D"]
        known = [u for u in (row["U_num"], row["U_D"]) if u is not None and u == u]
        row["U_val"] = float(math.sqrt(sum(u**2 for u in known))) if known else math.nan
    return rows


def print_validation_table(rows: dict[str, Any]) -> None:
    print("\n-- validation with the uncertainty beside it: E = S - D at the finest level")
    print(f"  {'comparison':<36} {'S':>8} {'D':>8} {'E':>8} {'U_num':>8} {'U_D':>8} "
          f"{'U_val':>8}  |E| <= U_val?")
    def shown(value: float | None, form: str = "8.4f") -> str:
        """A figure of the table, or n/a where the study has none (a measure that does not
        converge has no U_num)."""
        return format(value, form) if value is not None and value == value else f"{'n/a':>8}"

    for name, r in rows.items():
        verdict = ("yes" if abs(r["E"]) <= r["U_val"] else "no") if r["U_val"] == r["U_val"] \
            else "unknown (no U_val)"
        print(f"  {name:<36} {shown(r['S'])} {shown(r['D'])} {shown(r['E'], '+8.4f')} "
              f"{shown(r['U_num'])} {shown(r['U_D'])} {shown(r['U_val'])}  {verdict}")
        print(f"    U_D: {r['U_D_basis']}")


def check(kind: str, name: str, ok: bool, detail: str) -> int:
    """Print one check; 1 if it failed."""
    print(f"  [{'PASS' if ok else 'FAIL'}] {kind}: {name}: {detail}")
    return 0 if ok else 1


def verify(study: dict[str, Any], levels: list[dict[str, Any]]) -> int:
    """The verification's checks: the depth front converges, the energy budget closes."""
    d, orders, noise = (
        study["depth_front_differences"],
        study["observed_orders"],
        study["noise_floor"],
    )
    failed = 0
    print("\n-- verification")
    failed += check(
        "verification",
        "the depth front's differences shrink at each refinement",
        all(d[k + 1] < d[k] for k in range(len(d) - 1)),
        ", ".join(f"{v:.4f}" for v in d) + f" (order {', '.join(f'{o:.2f}' for o in orders)})",
    )
    failed += check(
        "verification",
        "the finest difference is above the noise floor (it is resolved)",
        d[-1] > noise,
        f"{d[-1]:.4f} against {noise:.4f}",
    )
    res = [s["energy_residual_max_rel"] for s in levels]
    failed += check(
        "verification",
        "energy residual <= 1 % of the released potential energy at each size",
        all(r <= 0.01 for r in res),
        ", ".join(f"{100 * r:.3f} %" for r in res),
    )
    for n, s in zip(study["resolutions"], levels, strict=True):
        failed += check(
            "run",
            f"a/{n}: none through a wall (never deeper than dx/2 beyond a plane), none stuck",
            s["wall_penetration_max_dx"] < 0.5 and s["particles_stuck_to_walls"] == 0,
            f"deepest {s['wall_penetration_max_dx']:.3f} dx, {s['particles_stuck_to_walls']} stuck",
        )
    failed += check(
        "verification",
        "the energy residual falls with refinement",
        all(res[k + 1] < res[k] for k in range(len(res) - 1)),
        ", ".join(f"{100 * r:.3f} %" for r in res),
    )

    return failed


def validate(study: dict[str, Any], levels: list[dict[str, Any]], gate: str) -> int:
    """The validation's checks against Martin & Moyce (a failure is a finding)."""
    resolutions = study["resolutions"]
    failed = 0
    print(f"\n-- validation (gate {gate})")
    un = [s["unshifted_mean_error"] for s in levels]
    failed += check(
        "validation",
        "the unshifted mean error against Martin & Moyce does not grow with refinement",
        all(un[k + 1] <= un[k] for k in range(len(un) - 1)),
        ", ".join(f"{100 * v:.1f} %" for v in un),
    )
    dt0 = [s["delta_T0"] for s in levels]
    failed += check(
        "validation",
        f"dT0 changes by <= 0.02 from a/{resolutions[-2]} to a/{resolutions[-1]}",
        abs(dt0[-1] - dt0[-2]) <= 0.02,
        ", ".join(f"{v:.3f}" for v in dt0) + f" (change {dt0[-1] - dt0[-2]:+.3f})",
    )
    after = [s["residual_after_offset_mean"] for s in levels]
    failed += check(
        "validation",
        "after dT0 the mean residual is <= 3 % at each size",
        all(v <= 0.03 for v in after),
        ", ".join(f"{100 * v:.1f} %" for v in after),
    )
    slopes = [s["late_slope"] for s in levels]
    failed += check(
        "validation",
        "the late slope lies in [1.1, 1.45] at each size",
        all(1.1 <= v <= 1.45 for v in slopes),
        ", ".join(f"{v:.3f}" for v in slopes),
    )
    heights = [s.get("height_error_mean", math.nan) for s in levels]
    failed += check(
        "validation",
        "the residual column against Martin & Moyce's Table 6, tau <= 3: mean <= 10 %",
        all(v <= 0.10 for v in heights),
        ", ".join(f"{100 * v:.1f} %" for v in heights),
    )

    return failed


def pressures(study: dict[str, Any]) -> int:
    """The wall pressures against Lobovsky et al., a table and P1's checks."""
    failed = 0
    print("\n-- wall pressure, Lobovsky et al. (2014), t* = t sqrt(g/H), p* = p/(rho g H)")
    print(
        f"{'H/n':>5} {'probe':>5} {'impact':>7} {'exp':>6} {'error':>7} {'peak':>7} "
        f"{'exp':>6} {'plateau':>8} {'exp':>6} {'error':>7}"
    )
    for row in study["lobovsky"]:
        for name, p in row["probes"].items():
            print(
                f"{row['resolution']:>5} {name:>5} {p['impact_time']:>7.3f} "
                f"{p['impact_time_experiment']:>6.3f} {p['impact_time_error']:>+7.3f} "
                f"{p['peak']:>7.3f} {p['peak_experiment']:>6.3f} {p['plateau']:>8.3f} "
                f"{p['plateau_experiment']:>6.3f} {100 * p['plateau_rel_error']:>+6.1f}%"
            )
    for row in study["lobovsky"]:
        p1 = row["probes"].get("P1", {})
        failed += check(
            "validation",
            f"Lobovsky H/{row['resolution']}: P1's impact within 0.1 t*",
            abs(p1.get("impact_time_error", math.inf)) <= 0.1,
            f"{p1.get('impact_time_error', math.nan):+.3f} t*",
        )
        failed += check(
            "validation",
            f"Lobovsky H/{row['resolution']}: P1's plateau within 10 %",
            abs(p1.get("plateau_rel_error", math.inf)) <= 0.10,
            f"{100 * p1.get('plateau_rel_error', math.nan):+.1f} %",
        )

    return failed


def run_items(
    args: argparse.Namespace,
    resolutions: list[int],
    lob: list[int],
    depth: float,
    extra: dict[str, Any],
) -> list[tuple[str, str, dict[str, Any], str]]:
    """The runs of the study: the dam break at each resolution, then the wall-pressure case."""
    items: list[tuple[str, str, dict[str, Any], str]] = []
    for n in sorted(resolutions, reverse=True):  # the finest first: it is the longest
        items.append(
            (
                f"a{n}",
                "dam_break",
                {
                    "dx": A / n,
                    "t_end": args.t_end / T_OF_t,
                    "gate": args.gate,
                    "gate_speed": args.gate_speed,
                    "front_depth": depth,
                    "output": False,
                    **extra,
                },
                args.out,
            )
        )
    for n in sorted(lob, reverse=True):
        items.append((f"lobovsky_H{n}", "dam_break_lobovsky", {"dx": 0.3 / n}, args.out))
    return items


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument(
        "--resolutions", default="16,32,64,128", help="three (or more) increasing n, dx = a/n"
    )
    parser.add_argument(
        "--gate", default="instant", choices=("instant", "measured", "froude", "constant")
    )
    parser.add_argument("--gate-speed", type=float, default=1.0, help="m/s, for --gate constant")
    parser.add_argument("--t-end", type=float, default=4.4, help="in T = t sqrt(2g/a)")
    parser.add_argument(
        "--lobovsky",
        default="",
        help="resolutions n (dx = H/n) of the wall pressure case, e.g. 40,80; empty: not run",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="another key of every dam break run (not a setting of the case "
        "file: a variant, for information)",
    )
    parser.add_argument("--out", default="out/dam_break_study")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    resolutions = [int(v) for v in args.resolutions.split(",") if v.strip()]
    lob = [int(v) for v in args.lobovsky.split(",") if v.strip()]
    if len(resolutions) < 3 or resolutions != sorted(set(resolutions)):
        parser.error("--resolutions: give three or more increasing whole numbers")
    import pysph_edu.cli  # noqa: F401  (an editable install builds here once, not in each worker)
    from pysph_edu.case_files import parse_overrides

    extra = parse_overrides(args.set)
    from pysph_edu import load_case

    # h*: the kernel's support radius at the coarsest resolution, the same at every level
    support = load_case("dam_break", extra).numerics.support_radius
    depth = support / resolutions[0]
    items = run_items(args, resolutions, lob, depth, extra)
    from pysph_edu.sweep import run_measured

    got = run_measured([(label, load_case(name, overrides)) for label, name, overrides, _ in items],
                       args.out, args.workers, with_history)  # the sweeps' engine

    blown = [k for k, v in got.items() if "blew_up" in v]
    for k in blown:
        check("run", k, False, got[k]["blew_up"])
    failed = len(blown)
    if any(f"a{n}" in blown for n in resolutions):
        return 1
    levels = [got[f"a{n}"] for n in resolutions]
    study = study_table(levels, resolutions, args.gate, depth, args.t_end)
    study["settings"] = extra
    if lob:
        study["lobovsky"] = lobovsky_rows(got, lob)
    study["measures"] = measures(levels, resolutions,
                                 [got[f"lobovsky_H{n}"] for n in lob], lob)

    print_table(study, levels, args.gate)
    failed += verify(study, levels) + validate(study, levels, args.gate)
    failed += print_measures(study)
    if lob:
        failed += pressures(study)
    study["validation"] = validation_table(study, levels)
    print_validation_table(study["validation"])
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "study.json").write_text(json.dumps(study, indent=2) + "\n", encoding="utf-8")
    figure(levels, resolutions, args.gate, out / "dam_break_study.png")
    print(
        f"\n{failed} check(s) failed; the table in {out / 'study.json'}, the figure "
        f"{out / 'dam_break_study.png'}"
    )
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
