"""Speed of the dam break (Section 5.3) at two resolutions, and where a step goes.

    python benchmarks/bench_fluid.py [--t-end 0.5] [--repeat 3]

Runs the bundled dam break (Wendland quintic, type II walls, leap-frog, with
its snapshots written to a temporary folder every 0.02 s) at dx = a/16 (512
fluid particles), a/32 (2,048) and a/64 (8,192), on the OpenMP threads
OMP_NUM_THREADS gives (see the first line), and prints the median over the
repeats of the wall time, the steps, particle-steps per second and
nanoseconds per pair interaction (one pair of the list, through every pair
loop of a step). Then the time per step of each stage of the loop
(``stage_us_per_step`` in summary.json) for both resolutions.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

import pysph_edu
from pysph_edu import load_case
from pysph_edu._fortran import build_info, threads
from pysph_edu.progress import STAGES

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_heat import cpu_name  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--t-end", type=float, default=0.5)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    if not (args.t_end > 0 and args.repeat >= 1):
        parser.error("--t-end must be positive and --repeat at least 1")
    info = build_info()
    print(f"machine: {cpu_name()}, {threads()} OpenMP thread(s)")
    print(f"compiler: {info['compiler']}; options: {info['compiler_options']}")
    print(f"dam break to t = {args.t_end} s, snapshots every 0.02 s; median of "
          f"{args.repeat} runs (the finer one: of {max(1, args.repeat // 2)})")
    print(f"{'run':<16} {'particles':>9} {'walls':>6} {'steps':>6} {'wall (s)':>9} "
          f"{'loop (s)':>9} {'Mpart-steps/s':>13} {'pairs/step':>10} {'ns/pair':>8}")
    stages: dict[str, dict[str, float]] = {}
    for label, per_column, repeat in (("dx = a/16", 16, args.repeat),
                                      ("dx = a/32", 32, args.repeat),
                                      ("dx = a/64", 64, max(1, args.repeat // 2))):
        case = load_case("dam_break", {"dx": 0.146 / per_column, "t_end": args.t_end})
        runs = []
        for _ in range(repeat):
            with tempfile.TemporaryDirectory() as tmp:
                runs.append(pysph_edu.run(case, out_dir=tmp).summary)
        wall = statistics.median(r["wall_time_s"] for r in runs)
        loop = statistics.median(r["loop_time_s"] for r in runs)
        s = runs[0]
        pairs = s["pairs_per_step"]
        rate = s["particles"] * s["steps"] / loop / 1e6
        ns = 1e9 * loop / (s["steps"] * pairs)
        print(f"{label:<16} {s['particles']:>9,} {s['virtual_particles']:>6,} {s['steps']:>6} "
              f"{wall:>9.2f} {loop:>9.2f} {rate:>13.2f} {pairs:>10,.0f} {ns:>8.1f}")
        stages[label] = {k: statistics.median(r["stage_us_per_step"][k] for r in runs)
                         for k in STAGES}
    print()
    labels = list(stages)
    print(f"{'time per step (us)':<20}" + "".join(f"{lab:>18}" for lab in labels))
    totals = {lab: sum(stages[lab].values()) for lab in labels}
    for k in STAGES:
        cells = (f"{stages[lab][k]:>10.1f} ({100 * stages[lab][k] / totals[lab]:>4.1f} %)"
                 for lab in labels)
        print(f"{k:<20}" + "".join(cells))
    print(f"{'step':<20}" + "".join(f"{totals[lab]:>10.1f}        " for lab in labels))
    print("search: the grid search of the kept pair list (again when a particle has moved half "
          "the skin);\nforces: sph_momentum::fluid_rates, steps 2 and 4 to 10 (kernels, "
          "density, pressure, walls, forces) in one pass;\nintegration: the rest of "
          "sph_integration::fluid_time_steps (CFL step, leap-frog); accuracy: blow-up checks; "
          "output: snapshots, histories, progress\n"
          "ns/pair: the loop's time over steps x pairs: the same at every size if a step "
          "costs O(N)")


if __name__ == "__main__":
    main()
