"""Full-resolution validation of Section 5.1: prints every figure the issue names.

    python scripts/validate_heat.py [--out DIR] [--workers 2]

Exit status 1 if any check fails.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

import pysph_edu
from pysph_edu import load_case, plate_series
from pysph_edu.plotting import plot_convergence, plot_error_map, plot_fig9
from pysph_edu.study import (
    boundary_jobs,
    convergence_jobs,
    format_table,
    laplacian_study,
    mean_error_falls,
    plot_laplacian_study,
    run_many,
    write_csv,
)
from pysph_edu.study import format_laplacian_table as laplacian_table

VALIDATIONS = [("validate", [])]
"""The runs `make validate` makes of this script (scripts/validate.py): a folder and its
arguments."""

EXACT_STOP = math.log(8000) / (2 * math.pi**2)
checks: list[tuple[str, bool, str]] = []


def check(name: str, ok: bool, detail: str) -> None:
    checks.append((name, ok, detail))
    print(f"  [{'PASS' if ok else 'FAIL'}] {name}: {detail}")


def beyond_the_lattice(out: Path) -> None:
    """The type II plate against the transient series, and the Laplacians on disorder."""
    print("\n== type II plate against the transient series at the time it stopped")
    rows = []
    for n in (50, 70, 90):
        s = pysph_edu.run(load_case("heat_plate", {"boundary": "type2", "particles_per_side": n,
                                                   "search": "grid"})).summary
        rows.append(s)
        print(f"  {n} per side: stop {s['t_end']:.5f} s; interior (hot corners apart) mean "
              f"{s['transient_interior_mean_abs_error']:.2e}, largest "
              f"{s['transient_interior_max_abs_error']:.2e} degC; hot corners "
              f"{s['corner_max_abs_error']:.3f} degC; against the steady series: interior mean "
              f"{s['interior_mean_abs_error']:.2e}")
    errs = [r["transient_interior_mean_abs_error"] for r in rows]
    order = math.log(errs[0] / errs[-1]) / math.log(90 / 50)
    check("the type II plate's interior error against the transient series falls 50 -> 90",
          errs[0] > errs[1] > errs[2], " > ".join(f"{e:.2e}" for e in errs)
          + f" degC, observed order {order:.2f}")

    print("\n== the Laplacian on disordered particles (pysph-edu study laplacian)")
    lap = laplacian_study()
    print(laplacian_table(lap))
    plot_laplacian_study(lap, out / "laplacian.png")
    quad = [r["error"] for r in lap if r["operator"] == "consistent" and r["field"] == "quadratic"
            and r["jitter"] == 0.1]
    check("consistent Laplacian of a quadratic on a 0.1 dx jittered lattice: round-off",
          max(quad) <= 1e-10, f"largest relative interior error {max(quad):.1e} (25 to 100 "
          "per side)")
    smooth = [r for r in lap if r["operator"] == "consistent" and r["field"] == "smooth"
              and r["jitter"] == 0.1 and r["n"] == 100]
    others = {op: next(r["error"] for r in lap if (r["operator"], r["field"], r["jitter"], r["n"])
                       == (op, "smooth", 0.1, 100)) for op in ("brookshaw", "cspm")}
    check("consistent Laplacian of the smooth field, jitter 0.1 dx: order >= 1",
          smooth[0]["order"] >= 1.0, f"order {smooth[0]['order']:.2f} (50 -> 100), error "
          f"{smooth[0]['error']:.2e} at 100 per side; Brookshaw {others['brookshaw']:.2e}, "
          f"CSPM {others['cspm']:.2e}")

    print("\n== the plate on a 0.1 dx jittered lattice, 50 per side, type II walls")
    means = {}
    for op in ("brookshaw", "cspm", "consistent"):
        s = pysph_edu.run(load_case("heat_plate", {"boundary": "type2", "jitter": 0.1,
                                                   "laplacian": op, "search": "grid"})).summary
        means[op] = s["transient_mean_abs_error"]
        print(f"  {op:<11} stop {s['t_end']:.5f} s, mean error against the transient series "
              f"{s['transient_mean_abs_error']:.4f} degC (steady series {s['mean_abs_error']:.4f}"
              f"), interior largest {s['transient_interior_max_abs_error']:.4f} degC")
    check("jittered plate: the consistent Laplacian's mean error at least 5x below Brookshaw's",
          means["consistent"] * 5 <= means["brookshaw"],
          f"{means['consistent']:.4f} against {means['brookshaw']:.4f} degC "
          f"(x{means['brookshaw'] / means['consistent']:.1f})")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out/validate")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    out = Path(args.out)

    print("== the series reference (Pletcher, Tannehill & Anderson)")
    centre = float(plate_series(0.5, 0.5, terms=45))
    check("centre of the square", abs(centre - 25.0) < 1e-12, f"T(0.5, 0.5) = {centre:.15f} degC")
    x, y = np.random.default_rng(1).uniform(0.02, 0.98, size=(2, 1000))
    total = (plate_series(x, y, terms=2000) + plate_series(x, 1 - y, terms=2000)
             + plate_series(y, 1 - x, terms=2000) + plate_series(1 - y, x, terms=2000))
    check("four rotated copies sum to 100", float(np.abs(total - 100).max()) < 1e-6,
          f"largest |sum - 100| = {np.abs(total - 100).max():.2e} over 1000 random points")

    print("\n== the paper's case: 50 per side, cubic spline, type I virtual particles")
    paper = pysph_edu.run(load_case("heat_plate"), out_dir=out / "paper", overwrite=True)
    s = paper.summary
    plot_fig9(paper, out / "paper" / "fig9_heat_plate.png")
    plot_error_map(paper, out / "paper" / "error_map.png")
    rel = s["t_end"] / 0.431 - 1
    check("stops at the paper's t = 0.431 s within 1 %", abs(rel) < 0.01,
          f"t = {s['t_end']:.5f} s ({100 * rel:+.2f} %), {s['steps']} steps")
    mx, my = s["max_abs_error_at"]
    check("largest error next to a hot corner", my > 0.9 and (mx < 0.1 or mx > 0.9),
          f"{s['max_abs_error']:.4f} degC at ({mx:.3f}, {my:.3f})")
    check("mean |dT| below 1 degC", s["mean_abs_error"] < 1.0,
          f"mean {s['mean_abs_error']:.4f} degC, rms {s['rms_error']:.4f} degC, "
          f"smallest {s['min_abs_error']:.2e} at {s['min_abs_error_at']}")

    print("\n== type II mirrored virtual particles, 50 per side")
    t2 = pysph_edu.run(load_case("heat_plate", {"boundary": "type2"}), out_dir=out / "type2",
                  overwrite=True).summary
    check("largest error below 1 degC", t2["max_abs_error"] < 1.0,
          f"{t2['max_abs_error']:.4f} degC at {t2['max_abs_error_at']} "
          f"(paper's setting: {s['max_abs_error']:.2f})")
    check("mean error below 0.05 degC", t2["mean_abs_error"] < 0.05,
          f"{t2['mean_abs_error']:.5f} degC")
    rel = t2["t_end"] / EXACT_STOP - 1
    check("stops within 1 % of the exact solution's 0.455 s", abs(rel) < 0.01,
          f"t = {t2['t_end']:.5f} s against {EXACT_STOP:.5f} s ({100 * rel:+.2f} %)")

    print("\n== the boundary variants against the paper's setting")
    rows = run_many(boundary_jobs(load_case("heat_plate")), args.workers)
    print(format_table(rows))
    write_csv(rows, out / "boundaries.csv")
    cspm = rows[1]
    check("CSPM lowers the mean error of the paper's setting",
          cspm["mean_abs_error"] < rows[0]["mean_abs_error"],
          f"mean {rows[0]['mean_abs_error']:.4f} -> {cspm['mean_abs_error']:.4f} degC, largest "
          f"{rows[0]['max_abs_error']:.3f} -> {cspm['max_abs_error']:.3f} degC")

    print("\n== the paper's convergence study: 50 to 90 per side x every kernel")
    conv = run_many(convergence_jobs(load_case("heat_plate")), args.workers)
    print(format_table(conv))
    write_csv(conv, out / "convergence.csv")
    plot_convergence(conv, out / "convergence.png")
    for kernel, falls in mean_error_falls(conv).items():
        sel = [r["mean_abs_error"] for r in conv if r["kernel"] == kernel]
        check(f"mean error falls 50 -> 90 with {kernel}", falls,
              " > ".join(f"{e:.4f}" for e in sel))

    beyond_the_lattice(out)

    failed = [c for c in checks if not c[1]]
    (out / "validation.json").write_text(json.dumps(
        [{"check": n, "pass": ok, "detail": d} for n, ok, d in checks], indent=2) + "\n")
    print(f"\n{len(checks) - len(failed)} passed, {len(failed)} failed")
    print(f"figures and tables in {out}/")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
