"""How the dam break's front converges under each choice of dissipation (a study, no checks).

    python scripts/front_study.py [--out DIR] [--workers 2] [--resolutions 32,64,128]

`make validate` checks that the front converges: the mean |Z(a/64) - Z(a/128)| over
T in [0.5, 3] below half the mean |Z(a/32) - Z(a/64)|. This study runs the same three
resolutions to T = 3 with three choices of the dissipation and prints the same table for each,
with the fitted shift, the kinetic energy and the thickness of the bed's boundary layer:

* `case`: `cases/dam_break.toml` as it is (alpha = 0.02, density diffusion, free-slip walls).
  Every dissipation in it scales with h, so the limit it converges to is the inviscid one.
* `water, no slip`: water's viscosity (Morris et al. 1997) with no-slip walls and alpha = 0,
  the issue's other choice. The bed's boundary layer, sqrt(nu t), is 0.5 mm thick at T = 3,
  below dx even at a/128 (1.1 mm).
* `nu = 1e-3, no slip`: a viscosity 1,000 times water's, whose boundary layer (16 mm at T = 3)
  spans three or more dx at every resolution. It is not a model of the experiment; it asks
  whether the front converges once the flow has no scale below the resolution.

The ratio is printed with its observed order, log2(d1 / d2). `--resolutions 8,16,32` runs the
same study coarser, in under a minute. Every run writes its own
summary.json under DIR; the table is in DIR/front_study.json.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
from dam_break_study import A, T_OF_t
from validate_fluid import run_all


def front_z(summary: dict[str, Any], big_t: np.ndarray) -> np.ndarray:
    """A run's tip front Z = x/a at the times T, from its summary's history."""
    rows = np.asarray(summary["front_raw"])
    return np.interp(big_t, rows[:, 0] * T_OF_t, rows[:, 1] / A)

RESOLUTIONS = (32, 64, 128)
T_END = 3.05 / T_OF_t
NO_SLIP = {"wall": "no_slip", "av_alpha": 0.0, "morris_viscosity": True}
VARIANTS: dict[str, dict[str, Any]] = {
    "case": {},
    "water, no slip": {"viscosity": 1.0e-6, **NO_SLIP},
    "nu = 1e-3, no slip": {"viscosity": 1.0e-3, **NO_SLIP},
}


def resolutions(text: str) -> tuple[int, int, int]:
    """Three increasing particle counts across the column, "32,64,128"."""
    try:
        values = tuple(int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: three whole numbers, e.g. 32,64,128") from None
    if len(values) != 3 or not 0 < values[0] < values[1] < values[2]:
        raise argparse.ArgumentTypeError(f"{text!r}: three increasing positive numbers")
    return values  # type: ignore[return-value]


def label(variant: str, n: int) -> str:
    return f"{variant.replace(' ', '').replace(',', '_').replace('=', '')}_a{n}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="out/front_study")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--resolutions", type=resolutions, default=RESOLUTIONS,
                        help="three column widths a/n, coarse to fine (default 32,64,128)")
    args = parser.parse_args()
    import pysph_edu.cli  # noqa: F401  (build once here, not in every worker at the same time)

    runs = run_all({label(v, n): ("dam_break", {**o, "dx": A / n, "t_end": T_END,
                                                "output": False})
                    for n in sorted(args.resolutions, reverse=True)
                    for v, o in VARIANTS.items()}, args.out, args.workers)

    big_t = np.linspace(0.5, 3.0, 251)
    table: list[dict[str, Any]] = []
    print("\n== dam break: the front Z = x/a over T in [0.5, 3] at a/"
          + ", a/".join(map(str, args.resolutions)) + " (the front as `make validate` measures it)")
    for variant, overrides in VARIANTS.items():
        s = {n: runs[label(variant, n)] for n in args.resolutions}
        if any("blew_up" in r for r in s.values()):
            print(f"{variant}: a run blew up; no table")
            continue
        z = {n: front_z(s[n], big_t) for n in args.resolutions}
        coarse, middle, fine = args.resolutions
        d1 = float(np.mean(np.abs(z[coarse] - z[middle])))
        d2 = float(np.mean(np.abs(z[middle] - z[fine])))
        print(f"\n{variant} {overrides or '(cases/dam_break.toml)'}")
        print(f"  mean |Z(a/{coarse}) - Z(a/{middle})| = {d1:.4f}, "
              f"mean |Z(a/{middle}) - Z(a/{fine})| = {d2:.4f}, "
              f"ratio {d2 / d1:.2f} (observed order {math.log2(d1 / d2):.2f})")
        print(f"  {'run':<6} {'Z(T=3)':>7} {'M&M mean':>8} {'shift T':>8} {'after':>6} "
              f"{'KE T=1 (J)':>10} {'T=2':>7} {'T=3':>7} {'layer (dx)':>10}")
        nu = float(overrides.get("viscosity", 1.0e-6))
        for n in args.resolutions:
            r = s[n]
            ke = [np.interp(tt / T_OF_t, *np.asarray(r["kinetic_energy_raw"])[:, :2].T)
                  for tt in (1.0, 2.0, 3.0)]
            # free-slip walls have no boundary layer
            layer = (f"{math.sqrt(nu * T_END) / (A / n):.2f}" if "wall" in overrides else "-")
            print(f"  a/{n:<4} {z[n][-1]:>7.3f} {100 * r['front_error_mean']:>7.1f}% "
                  f"{r['front_best_shift_T']:>8.3f} "
                  f"{100 * r['front_error_mean_after_shift']:>5.1f}% "
                  f"{ke[0]:>10.2f} {ke[1]:>7.2f} {ke[2]:>7.2f} {layer:>10}")
        table.append({"variant": variant, "overrides": overrides, "d1": d1, "d2": d2,
                      "ratio": d2 / d1,
                      "resolutions": list(args.resolutions),
                      "shift_T": [s[n]["front_best_shift_T"] for n in args.resolutions],
                      "front_error_mean": [s[n]["front_error_mean"] for n in args.resolutions]})
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "front_study.json").write_text(json.dumps(table, indent=2) + "\n")
    print(f"\nruns and front_study.json in {args.out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
