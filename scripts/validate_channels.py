"""Verification of the laminar viscosity (Eq. 14) on the flows with a series solution:
Poiseuille and Couette flow (Morris, Fox & Zhu 1997, sect. 5), at 10, 20 and 40 particles
across the channel, each against its start-up series at the case's figure times.

    python scripts/validate_channels.py [--out DIR] [--workers 2]

Every run uses the case files as they are, with only the resolution (and, for the runs
marked so, one other key) set here. Printed: the largest |v - v_series| / v0 at each compared
time, the largest over them (``max_velocity_error_rel``), the observed order between
resolutions, the density's largest deviation and the kinetic energy against the series'.
Beside them, for information: the 40-across runs with Morris et al.'s own eta^2 = 0.01 h^2
(numerics.viscosity_eta2; the case files use 1e-4), and the 20-across runs to t = 2 s, twice
the time of the check.

Checks (exit status 1 if one fails): at 40 across the largest error is at most 0.5 % of v0
(the issue's tolerance), and the largest error falls at each refinement.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

import numpy as np

VALIDATIONS = [("validate_channels", [])]
"""The runs `make validate` makes of this script (scripts/validate.py): a folder and its
arguments."""

ACROSS = (10, 20, 40)
FLOWS = ("poiseuille", "couette")
TOLERANCE = 0.005


def _runs() -> dict[str, tuple[str, dict[str, Any]]]:
    runs: dict[str, tuple[str, dict[str, Any]]] = {}
    for flow in FLOWS:
        for n in ACROSS[::-1]:  # the finest first: two workers finish together
            runs[f"{flow}_{n}"] = (flow, {"particles_across": n})
        runs[f"{flow}_40_eta2_0.01"] = (flow, {"particles_across": 40, "viscosity_eta2": 0.01,
                                               "output": False})
        runs[f"{flow}_20_t2"] = (flow, {"particles_across": 20, "t_end": 2.0, "output": False})
    return runs


def measures(summary: dict[str, Any], result: Any) -> dict[str, Any]:
    """A run's summary with the kinetic energy at the end, the run's and the series'
    profile's on the same particles."""
    from pysph_edu.reference import channel_velocity

    s = dict(summary)
    case, tank = result.case, result.tank
    nf = tank.n_fluid
    g, p = case.geometry, case.physics
    exact = channel_velocity(tank.x[:nf, 1], s["t_end"], g.width, p.viscosity, p.body_force,
                             p.wall_speed)
    s["kinetic_energy_series"] = float(0.5 * np.sum(tank.m[:nf] * exact**2))
    s["kinetic_energy_end"] = float(0.5 * np.sum(tank.m[:nf, None] * tank.v[:nf] ** 2))
    return s


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="out/validate_channels")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    from pysph_edu import load_case
    from pysph_edu.sweep import run_measured

    jobs = [(k, load_case(flow, overrides)) for k, (flow, overrides) in _runs().items()]
    got = run_measured(jobs, args.out, args.workers, measures)  # the sweeps' engine
    blown = {k: s["blew_up"] for k, s in got.items() if "blew_up" in s}
    for k, why in blown.items():
        print(f"  [FAIL] {k}: blew up: {why}")
    if blown:
        return 1
    failed = 0

    def check(name: str, ok: bool, detail: str) -> None:
        nonlocal failed
        failed += not ok
        print(f"  [{'PASS' if ok else 'FAIL'}] {name}: {detail}")

    for flow in FLOWS:
        rows = [got[f"{flow}_{n}"] for n in ACROSS]
        times = rows[0]["compared_times"]
        print(f"\n{flow}: Re = {rows[0]['reynolds_number']:.3g}, v0 = "
              f"{rows[0]['reference_speed_v0']:.4g} m/s; largest |v - v_series| / v0 (%) at t (s)")
        print(f"  {'across':>6} " + " ".join(f"{t:>8g}" for t in times)
              + f" {'largest':>8} {'order':>6} {'rho dev %':>9} {'KE/KE_series':>12} "
              f"{'steps':>6} {'wall s':>7}")
        previous = None
        for n, s in zip(ACROSS, rows, strict=True):
            order = math.log2(previous / s["max_velocity_error_rel"]) if previous else math.nan
            previous = s["max_velocity_error_rel"]
            print(f"  {n:>6} " + " ".join(f"{100 * e:>8.3f}" for e in s["velocity_errors_rel"])
                  + f" {100 * s['max_velocity_error_rel']:>8.3f} {order:>6.2f} "
                  f"{100 * s['density_deviation_max']:>9.2g} "
                  f"{s['kinetic_energy_end'] / s['kinetic_energy_series']:>12.5f} "
                  f"{s['steps']:>6} {s['wall_time_s']:>7.1f}")
        for k in range(len(times)):
            errs = [s["velocity_errors_rel"][k] for s in rows]
            orders = [math.log2(a / b) for a, b in zip(errs, errs[1:], strict=False)]
            print(f"  observed order at t = {times[k]:g} s: "
                  + ", ".join(f"{o:.2f}" for o in orders))
        eta = got[f"{flow}_40_eta2_0.01"]
        long = got[f"{flow}_20_t2"]
        print(f"  for information: 40 across with eta^2 = 0.01 h^2 (Morris et al.'s): largest "
              f"{100 * eta['max_velocity_error_rel']:.3f} %, at the end "
              f"{100 * eta['final_velocity_error_rel']:.3f} %")
        print(f"  for information: 20 across to t = 2 s: at the end "
              f"{100 * long['final_velocity_error_rel']:.3f} % (at t = 1 s: "
              f"{100 * rows[1]['final_velocity_error_rel']:.3f} %), kinetic energy / series "
              f"{long['kinetic_energy_end'] / long['kinetic_energy_series']:.5f}")
        finest = rows[-1]["max_velocity_error_rel"]
        check(f"{flow}: largest error at 40 across <= {100 * TOLERANCE:g} % of v0",
              finest <= TOLERANCE, f"{100 * finest:.3f} %")
        falls = all(b["max_velocity_error_rel"] < a["max_velocity_error_rel"]
                    for a, b in zip(rows, rows[1:], strict=False))
        check(f"{flow}: the largest error falls at each refinement", falls,
              " -> ".join(f"{100 * s['max_velocity_error_rel']:.3f}" for s in rows) + " %")
    print(f"\n{'all checks passed' if not failed else f'{failed} check(s) FAILED'}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
