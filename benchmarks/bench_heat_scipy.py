"""The heat plate's loop against the same algorithm as a scipy.sparse loop, in one process.

    python benchmarks/bench_heat_scipy.py [--repeat 3]

Both start from the same operator (the weights c_ab of Eq. 13 that pysph-edu builds once:
the plate's particles never move) and take the same steps to the same steady stop:

    lap = C_diag * T - C @ T       (Eq. 13: lap_a = sum_b c_ab (T_a - T_b))
    rate = alpha lap;  T_real += dt rate;  change = dt max|rate|;  stop when change <= eps

The scipy loop is the one a student would write with a sparse matrix (CSR, one matrix-vector
product per step, numpy for the rest); pysph-edu's is its own time loop (``pysph_edu.run``,
output off). It prints each loop's time, their ratio, and the largest difference of the final
temperatures (the two sum in different orders: round-off).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import pysph_edu
from pysph_edu import load_case
from pysph_edu.problems.heat_plate import build_operator, build_plate


def scipy_loop(case: pysph_edu.Case) -> tuple[float, int, np.ndarray]:
    """The loop time, the steps and the final temperatures of the scipy.sparse loop."""
    from scipy.sparse import csr_matrix

    plate = build_plate(case)
    op = build_operator(case, plate)
    n_real, n = plate.n_real, plate.n
    lists = op.lists
    rows = np.repeat(np.arange(n_real), np.diff(lists.start))
    matrix = csr_matrix((op.c, (rows, lists.neighbour - 1)), shape=(n_real, n))
    diagonal = np.asarray(matrix.sum(axis=1)).ravel()
    temperature = plate.temperature.copy()
    real = temperature[:n_real]
    alpha, dt = case.physics.diffusivity, case.numerics.dt
    eps, most = case.numerics.steady_tolerance, int(np.ceil(case.numerics.t_end / dt - 1e-9))
    start = time.perf_counter()
    steps = 0
    while steps < most:
        rate = alpha * (diagonal * real - matrix @ temperature)
        real += dt * rate
        steps += 1
        if dt * np.abs(rate).max() <= eps:
            break
    return time.perf_counter() - start, steps, temperature


def bare_product(case: pysph_edu.Case, repeat: int = 2000) -> tuple[float, int]:
    """The best time of the scipy loop's matrix-vector product alone, in seconds, and the
    operator's entries: what one step of the algorithm must at least load."""
    from scipy.sparse import csr_matrix

    plate = build_plate(case)
    op = build_operator(case, plate)
    rows = np.repeat(np.arange(plate.n_real), np.diff(op.lists.start))
    matrix = csr_matrix((op.c, (rows, op.lists.neighbour - 1)), shape=(plate.n_real, plate.n))
    temperature = plate.temperature.copy()
    best = float("inf")
    for _ in range(10):
        start = time.perf_counter()
        for _ in range(repeat):
            matrix @ temperature
        best = min(best, (time.perf_counter() - start) / repeat)
    return best, int(matrix.nnz)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    print("case                     steps  pysph-edu loop (s)  scipy.sparse loop (s)  ratio  "
          "max |dT| (degC)")
    for label, changes in (("paper, 50 per side", {}), ("90 per side", {"particles_per_side": 90,
                                                                         "search": "grid"})):
        case = load_case("heat_plate", {"routines.output": False, **changes})
        ours, theirs = [], []
        for _ in range(args.repeat):  # alternated: the machine's drift touches both alike
            result = pysph_edu.run(case)
            ours.append(result.summary["loop_time_s"])
            seconds, steps, temperature = scipy_loop(case)
            theirs.append(seconds)
        assert steps == result.summary["steps"], (steps, result.summary["steps"])
        a, b = statistics.median(ours), statistics.median(theirs)
        diff = float(np.abs(temperature - result.temperature).max())
        print(f"{label:<22} {steps:>7} {a:>19.3f} {b:>22.3f} {a / b:>6.2f}  {diff:.1e}")
        product, entries = bare_product(case)
        print(f"  one step of ours {1e6 * a / steps:.1f} us; scipy's matrix-vector product "
              f"alone {1e6 * product:.1f} us ({1e9 * product / entries:.2f} ns for each of "
              f"its {entries:,} entries)")
    print("goal (issue): the ratio at most 0.4 on one thread")


if __name__ == "__main__":
    main()
