"""Speed of the heat plate (Section 5.1): wall time from t = 0 to the steady stop.

    python benchmarks/bench_heat.py [--repeat 5]

Runs 30 per side, the paper's case (50 per side) and the finest of the
convergence study (90 per side) with output switched off, and prints the median over the
repeats of the time loop and of the whole run (set-up, search, loop and
comparison), steps, particle-steps per second and nanoseconds per
pair-update (one term of the sum of Eq. 13).
"""

from __future__ import annotations

import argparse
import platform
import statistics

import pysph_edu
from pysph_edu import load_case
from pysph_edu._fortran import build_info


def cpu_name() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    info = build_info()
    print(f"machine: {cpu_name()}, {platform.system()} {platform.machine()}, one core (serial)")
    print(f"compiler: {info['compiler']}; options: {info['compiler_options']}")
    print(f"{'case':<28} {'steps':>6} {'loop (s)':>9} {'run (s)':>8} {'Mpart-steps/s':>13} "
          f"{'ns/pair-update':>14}")
    for label, overrides, repeat in (
        ("30 per side", {"particles_per_side": 30}, args.repeat),
        ("paper, 50 per side", {}, args.repeat),
        ("90 per side", {"particles_per_side": 90}, max(1, args.repeat // 2)),
        ("type II, 50 per side", {"boundary": "type2"}, args.repeat),
    ):
        case = load_case("heat_plate", {"output": False, **overrides})
        runs = [pysph_edu.run(case).summary for _ in range(repeat)]
        loop = statistics.median(r["loop_time_s"] for r in runs)
        wall = statistics.median(r["wall_time_s"] for r in runs)
        s = runs[0]
        rate = s["steps"] * s["particles"] / loop / 1e6
        ns = 1e9 * loop / (s["steps"] * s["neighbour_entries"])
        print(f"{label:<28} {s['steps']:>6} {loop:>9.3f} {wall:>8.3f} {rate:>13.1f} {ns:>14.3f}"
              f"   (median of {repeat})")
    print("target (issue): the paper's case from t = 0 to its stop in under 1.5 s")


if __name__ == "__main__":
    main()
