"""Verification at a free surface: the elliptical drop and the oscillating drop, each at
R/dx = 20, 40 and 80, against their exact solutions.

    python scripts/validate_free_surface.py [--out DIR] [--workers 2] [--sizes 20,40,80]

The two drops' case files as they are (the dam break's fluid scheme with no walls), with only
the resolution set here. Printed for each run: the errors the case files' summary.json holds
(the elliptical drop's semi-major and semi-minor axes, centre pressure and kinetic energy at
t = 0.0076 s; the oscillating drop's semi-axes over three periods, its period and the drift
of its kinetic energy per period), the wall time; for each error its observed order and
U_num by Eca & Hoekstra's procedure (pysph_edu.uncertainty; three levels: Richardson's
extrapolation with Roache's factors of safety). Beside them, for information: the elliptical
drop at R/dx = 40 run on to 0.0114 s (1.5 times the compared time).

Checks (exit status 1 if one fails), the free-surface issue's goals: the elliptical drop's
semi-major error <= 0.5 % at R/dx = 40, falling over R/dx = 20, 40, 80 with an observed order
>= 1, its centre pressure within 5 % at R/dx = 40; the oscillating drop's period and
semi-axes within 1 % (of the period, of R) at R/dx = 40, falling with refinement, and its
kinetic energy's drift <= 2 % per period. Writes DIR/free_surface.json.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

VALIDATIONS = [("validate_free_surface", [])]
"""The runs `make validate` makes of this script (scripts/validate.py): a folder and its
arguments."""

ELLIPTICAL = ("semi_major_error_rel", "semi_minor_error_rel", "centre_pressure_error_rel",
              "kinetic_energy_error_rel")
OSCILLATING = ("semi_axis_error_rel", "period_error_rel", "kinetic_energy_drift_rel")


def jobs(sizes: list[int]) -> list[tuple[str, Any]]:
    import pysph_edu

    out = []
    for n in sorted(sizes, reverse=True):  # the finest first: it is the longest
        for name in ("oscillating_drop", "elliptical_drop"):
            out.append((f"{name}_{n}", pysph_edu.load_case(
                name, {"particles_per_radius": n, "output": False})))
    out.append(("elliptical_drop_40_long", pysph_edu.load_case(
        "elliptical_drop", {"particles_per_radius": 40, "t_end": 0.0114, "output": False})))
    return out


def _table(rows: dict[str, Any], problem: str, keys: tuple[str, ...],
           sizes: list[int]) -> dict[str, Any]:
    """One drop's errors at each size, and what Eca & Hoekstra's procedure says of each."""
    from pysph_edu.uncertainty import estimate

    print(f"\n== {problem}, R/dx = {', '.join(map(str, sizes))}")
    print(f"  {'R/dx':>5} " + " ".join(f"{k:>26}" for k in keys) + f" {'wall s':>7}")
    for n in sizes:
        s = rows[f"{problem}_{n}"]
        print(f"  {n:>5} " + " ".join(f"{100 * s[k]:>25.4f}%" for k in keys)
              + f" {s['wall_time_s']:>7.0f}")
    est = {k: estimate([1.0 / n for n in sizes], [rows[f"{problem}_{n}"][k] for n in sizes])
           .as_dict() for k in keys}
    for k, e in est.items():
        p, limit = e["observed_order"], e["extrapolated"]
        print(f"    {k}: {e['convergence']}, observed order "
              f"{p if p is not None else math.nan:.2f}, extrapolated to dx -> 0: "
              f"{100 * limit if limit is not None else math.nan:.4f} %, U_num "
              f"{100 * e['u_num'] if e['u_num'] is not None else math.nan:.4f} %")
    return {"runs": {n: {k: rows[f"{problem}_{n}"][k] for k in keys} for n in sizes},
            "estimates": est}


def _goals(rows: dict[str, Any], report: dict[str, Any], sizes: list[int]) -> int:
    """The free-surface issue's goals, one line each; the number of those not met."""
    bad = 0

    def check(name: str, ok: bool, detail: str) -> None:
        nonlocal bad
        bad += not ok
        print(f"  [{'PASS' if ok else 'FAIL'}] {name}: {detail}")

    def falls(values: list[float]) -> bool:
        return all(values[k + 1] < values[k] for k in range(len(values) - 1))

    def shown(values: list[float], digits: int = 3) -> str:
        return ", ".join(f"{100 * v:.{digits}f} %" for v in values)

    e = {n: rows[f"elliptical_drop_{n}"] for n in sizes}
    o = {n: rows[f"oscillating_drop_{n}"] for n in sizes}
    print("\n-- the free-surface issue's goals (at R/dx = 40; falling over "
          f"{', '.join(map(str, sizes))})")
    if 40 in e:
        check("elliptical drop: semi-major error <= 0.5 % at R/dx = 40",
              e[40]["semi_major_error_rel"] <= 0.005, shown([e[40]["semi_major_error_rel"]]))
        check("elliptical drop: centre pressure within 5 % at R/dx = 40",
              e[40]["centre_pressure_error_rel"] <= 0.05,
              shown([e[40]["centre_pressure_error_rel"]], 2))
        check("oscillating drop: period within 1 % at R/dx = 40",
              o[40]["period_error_rel"] <= 0.01, shown([o[40]["period_error_rel"]]))
        check("oscillating drop: semi-axes within 1 % of R at R/dx = 40",
              o[40]["semi_axis_error_rel"] <= 0.01, shown([o[40]["semi_axis_error_rel"]]))
        check("oscillating drop: kinetic energy drift <= 2 % per period at R/dx = 40",
              o[40]["kinetic_energy_drift_rel"] <= 0.02,
              shown([o[40]["kinetic_energy_drift_rel"]]))
    major = [e[n]["semi_major_error_rel"] for n in sizes]
    check("elliptical drop: the semi-major error falls at each refinement", falls(major),
          shown(major))
    est = report["elliptical_drop"]["estimates"]["semi_major_error_rel"]
    p = est["observed_order"]
    check("elliptical drop: the semi-major error's observed order >= 1",
          p is not None and p >= 1.0,
          f"{est['convergence']}, p = {p if p is not None else math.nan:.2f}")
    for key in ("period_error_rel", "semi_axis_error_rel", "kinetic_energy_drift_rel"):
        values = [o[n][key] for n in sizes]
        check(f"oscillating drop: {key} falls at each refinement", falls(values),
              shown(values))
    return bad


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="out/validate_free_surface")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--sizes", default="20,40,80")
    args = parser.parse_args(argv)
    sizes = sorted(int(v) for v in args.sizes.split(","))
    from pysph_edu.sweep import run_cases

    rows = run_cases(jobs(sizes), args.out, args.workers)
    failed_runs = [k for k, r in rows.items() if r.get("status") != "ok"]
    for k in failed_runs:
        print(f"  {k}: {rows[k].get('status')}: {rows[k].get('message')}")
    if failed_runs:
        return 1
    report: dict[str, Any] = {"sizes": sizes}
    for problem, keys in (("elliptical_drop", ELLIPTICAL), ("oscillating_drop", OSCILLATING)):
        report[problem] = _table(rows, problem, keys, sizes)
    long = rows["elliptical_drop_40_long"]
    print(f"\n  for information: the elliptical drop at R/dx = 40 on to t = 0.0114 s: semi-major "
          f"{100 * long['semi_major_error_rel']:.3f} %, centre pressure "
          f"{100 * long['centre_pressure_error_rel']:.2f} %, kinetic energy "
          f"{100 * long['kinetic_energy_error_rel']:.2f} %")
    report["elliptical_drop_40_long"] = {k: long[k] for k in ELLIPTICAL}
    bad = _goals(rows, report, sizes)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "free_surface.json").write_text(json.dumps(report, indent=1) + "\n")
    print(f"\nfigures: {out / 'free_surface.json'}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
