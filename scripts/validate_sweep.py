"""The paper's convergence study as a sweep, serial and on two processes, one after the other.

    python scripts/validate_sweep.py [--out DIR] [--workers 2]

Prints the table, the wall time of each and whether every summary figure is the same.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from pysph_edu.sweep import load_sweep, run_sweep

VALIDATIONS = [("validate_sweep", ["--workers", "2"])]
"""The runs `make validate` makes of this script (scripts/validate.py): a folder and its
arguments."""

TIMING = {"wall_time_s", "loop_time_s", "ns_per_pair_update", "folder",
          # how and from what a run was executed, not figures of it: a sweep's workers take
          # one OpenMP thread each, a serial sweep's run all of them
          "openmp_threads", "git_revision"}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/validate_sweep")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    sweep = load_sweep("convergence")
    times, rows = {}, {}
    for label, workers in (("serial", 1), (f"{args.workers} workers", args.workers)):
        start = time.perf_counter()
        rows[label] = run_sweep(sweep, Path(args.out) / label.replace(" ", "_"),
                                workers=workers)
        times[label] = time.perf_counter() - start
    parallel = f"{args.workers} workers"
    print(f"\n== the convergence sweep: {len(sweep.variants)} runs of heat_plate")
    print(f"{'kernel':<18} {'n':>4} {'steps':>6} {'stop (s)':>9} {'max |dT|':>9} "
          f"{'mean |dT|':>10} {'status':>7}")
    for r in rows[parallel]:
        print(f"{r['kernel']:<18} {r['particles_per_side']:>4} {r['steps']:>6} "
              f"{r['t_end']:>9.4f} {r['max_abs_error']:>9.4f} {r['mean_abs_error']:>10.4f} "
              f"{r['status']:>7}")
    same = [{k: v for k, v in r.items() if k not in TIMING} for r in rows["serial"]] == \
        [{k: v for k, v in r.items() if k not in TIMING} for r in rows[parallel]]
    print(f"\nwall time: serial {times['serial']:.1f} s, {parallel} {times[parallel]:.1f} s "
          f"(x{times['serial'] / times[parallel]:.2f})")
    print(f"  [{'PASS' if same else 'FAIL'}] every summary figure the same on {parallel} as "
          "serial")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
