"""Verification on the Taylor-Green vortex (Re = 100, to t = 2 s, PySPH's setting and errors):
the paper's scheme as it is and with the particle shifting (Lind et al. 2012), at nx = 25, 50
and 100 particles per side.

    python scripts/validate_taylor_green.py [--out DIR] [--workers 2]

Printed for each run: the L1 error of the speed (``l1_velocity_error``), the largest speed
against the exact decay (``max_speed_decay_error``), the kinetic energy against the exact
one, the steps and the wall time; the observed order of the L1 error between resolutions.
Beside them, for information: nx = 50 with shifting run on to t = 3 s, 1.5 times the time of
the check, and the error's history (its largest value and when).

Checks (exit status 1 if one fails), with shifting: L1 <= 0.02 at nx = 50 (PySPH's EDAC
scheme's, the issue's bar) and L1 falling from nx = 25 to 50 to 100. The paper's scheme
without shifting is reported, not checked.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

import numpy as np

VALIDATIONS = [("validate_taylor_green", [])]
"""The runs `make validate` makes of this script (scripts/validate.py): a folder and its
arguments."""

NX = (25, 50, 100)
BAR = 0.02


def _runs() -> dict[str, dict[str, Any]]:
    runs: dict[str, dict[str, Any]] = {}
    for shifting in (True, False):
        for nx in NX[::-1]:  # the finest first: two workers finish together
            runs[f"{'shifted' if shifting else 'paper'}_{nx}"] = {
                "nx": nx, "particle_shifting": shifting, "output": False}
    runs["shifted_50_t3"] = {"nx": 50, "particle_shifting": True, "t_end": 3.0,
                             "output": False}
    return runs


def measures(summary: dict[str, Any], result: Any) -> dict[str, Any]:
    """A run's summary with the error history's largest value and its time."""
    s = dict(summary)
    hist = result.history
    k = int(np.nanargmax(hist["l1_velocity_error"]))
    s["l1_largest"], s["l1_largest_t"] = float(hist["l1_velocity_error"][k]), float(hist["t"][k])
    return s


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="out/validate_taylor_green")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    from pysph_edu import load_case
    from pysph_edu.sweep import run_measured

    got = run_measured([(k, load_case("taylor_green", v)) for k, v in _runs().items()],
                       args.out, args.workers, measures)  # the sweeps' engine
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

    print("Taylor-Green vortex, Re = 100, t = 2 s (PySPH's errors)")
    print(f"  {'scheme':<22} {'nx':>4} {'L1':>8} {'order':>6} {'decay err':>9} "
          f"{'KE/exact':>9} {'L1 largest (t)':>17} {'steps':>6} {'wall s':>7}")
    for label, key in (("paper's (no shifting)", "paper"), ("with shifting", "shifted")):
        previous = None
        for nx in NX:
            s = got[f"{key}_{nx}"]
            order = math.log2(previous / s["l1_velocity_error"]) if previous else math.nan
            previous = s["l1_velocity_error"]
            print(f"  {label:<22} {nx:>4} {s['l1_velocity_error']:>8.4f} {order:>6.2f} "
                  f"{s['max_speed_decay_error']:>9.4f} {s['kinetic_energy_ratio_to_exact']:>9.4f} "
                  f"{s['l1_largest']:>9.4f} ({s['l1_largest_t']:.2f}) {s['steps']:>6} "
                  f"{s['wall_time_s']:>7.1f}")
    long = got["shifted_50_t3"]
    print(f"  for information: with shifting, nx = 50 to t = 3 s: L1 "
          f"{long['l1_velocity_error']:.4f}, "
          f"decay error {long['max_speed_decay_error']:.4f}, kinetic energy / exact "
          f"{long['kinetic_energy_ratio_to_exact']:.4f}")
    mid = got["shifted_50"]["l1_velocity_error"]
    check(f"with shifting, L1 at nx = 50 <= {BAR:g}", mid <= BAR, f"{mid:.4f}")
    l1 = [got[f"shifted_{nx}"]["l1_velocity_error"] for nx in NX]
    check("with shifting, L1 falls from nx = 25 to 50 to 100",
          all(b < a for a, b in zip(l1, l1[1:], strict=False)),
          " -> ".join(f"{e:.4f}" for e in l1))
    print(f"\n{'all checks passed' if not failed else f'{failed} check(s) FAILED'}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
