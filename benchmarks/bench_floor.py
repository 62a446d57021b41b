"""How fast the dam break's step could be: the pair sums in one loop written for this case alone.

    python benchmarks/bench_floor.py [--peer-json out/bench/peer.json] [--repeat 200]

For bench-peer's two settings of the dam break at PySPH's geometry (dx = 1/33 m, one thread):
runs ours to t = 0.9 s with output off (its steps and the time of each stage per step), takes
its state at t = 0.3 s with the pair list the loop keeps there (the support radius plus the
skin), and times, on that same state,

* ``floor``: ``benchmarks/floor_pass.f90``, compiled here with the build's ``-march``: the
  same pair terms in one loop with no switches, no kernel choice and two components (the
  fastest this project has written them), and
* ``ours``: ``sph_momentum::fluid_rates`` as the loop calls it (the wall state, the fused pass,
  the momentum balance, the energy budget; best of ``--repeat`` calls, timed inside the
  Fortran as the floor is, without the call from Python and the argument checks).

Both are also given per pair within the kernel's support (the pairs that add terms: both
count the same ones, or the script stops), beside the goal of 16 ns per pair.

It prints both beside the rest of our step (search, integration, checks, output). With
``--peer-json`` (the file ``make bench-peer`` writes) it takes bench-peer's one-thread ratio of
our stepping time to PySPH's, both from that one run, and prints the ratio we would reach if
the pass cost the floor and the wall state nothing (the rest of the step as it is),

    ratio x (floor + rest) / (ours + rest),

beside the performance issue's goals (0.30 of PySPH with the case file's settings, 0.25
matched; the pass at most 16 ns per pair within the support). Only ratios taken in one
run enter it: this machine's speed drifts by more than 1.5x from hour to hour.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

import pysph_edu
from pysph_edu import load_case
from pysph_edu._fortran import build_info, testing
from pysph_edu.case_files import parse_overrides
from pysph_edu.fluid import TankRun, packed, tables
from pysph_edu.search import pair_list

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_peer import GEOMETRY, SETTINGS  # noqa: E402

HERE = Path(__file__).resolve().parent
GOALS = {"case file": 0.30, "matched": 0.25}
NS_PER_PAIR_GOAL = 16.0
"""The performance issue's ratios to PySPH, one thread each."""


def overrides(settings: list[str]) -> dict[str, object]:
    """bench-peer's --set list as load_case overrides, read as the command line reads them."""
    return parse_overrides([*GEOMETRY, *settings])


Pairs = tuple[np.ndarray, np.ndarray, int, int]
"""A pair list as the testing facade's fluid_rates takes it: pair_i, pair_j, the SPH pairs
first (n_near of them), then the n_far pairs with the contour, last."""


def state_at(case: pysph_edu.Case, t: float, folder: Path) -> tuple[TankRun, Pairs]:
    """Our run up to t and the loop's pair list there, both written for floor_pass."""
    run = TankRun(case)
    run.start()
    while run.t < t:
        run.advance(run.clock)
    tank, cst = run.tank, run.cst
    searched = tank.n if case.routines.boundary_conditions else tank.n_fluid
    found_i, found_j = pair_list(tank.x[:searched], cst.r_cut + case.numerics.skin * tank.dx,
                                 case.numerics.search, n_active=tank.n_fluid)
    pair_i, pair_j = np.array(found_i, dtype=np.int32), np.array(found_j, dtype=np.int32)
    n_near, status = testing.split_pairs(n_first=tank.n_sph_particles, pair_i=pair_i,
                                         pair_j=pair_j)
    if status != 0:
        raise SystemExit(f"the pair split failed (status {status})")
    n_far = pair_i.size - n_near
    np.ascontiguousarray(tank.x).tofile(folder / "x")   # (n, 2) in C order: Fortran's x(2, n)
    np.ascontiguousarray(tank.v).tofile(folder / "v")
    for name in ("m", "rho", "p"):
        np.ascontiguousarray(getattr(tank, name)).tofile(folder / name)
    pair_i[:n_near].tofile(folder / "pair_i")
    pair_j[:n_near].tofile(folder / "pair_j")
    np.array([tank.n, tank.n_fluid, n_near], dtype=np.int32).tofile(folder / "sizes")
    print(f"  {n_near} SPH pairs, {n_far} contour pairs at t = {run.t:.3f} s",
          file=sys.stderr)
    num, phys = case.numerics, case.physics
    np.array([cst.h, cst.c0, phys.rho0, cst.b, phys.gamma, num.av_alpha, num.diffusion_delta,
              cst.g[1]]).tofile(folder / "par")
    return run, (pair_i, pair_j, n_near, n_far)


def time_ours(case: pysph_edu.Case, run: TankRun, pairs: Pairs, repeat: int) -> tuple[float, int]:
    """The best time of fluid_rates on the run's state and pair list, in microseconds, timed
    inside the Fortran (no call from Python, no argument checks), and the pairs within the
    support."""
    tank, cst = run.tank, run.cst
    pair_i, pair_j, n_near, n_far = pairs
    settings, constants = packed(case, cst, tank, {"n_pairs": n_near, "n_lj": n_far})
    tally = tables().tally.new()
    dvdt = np.zeros_like(tank.x)
    drhodt = np.zeros(tank.n)
    seconds, status = testing.fluid_rates(n_fluid=tank.n_fluid, settings=settings,
                                          constants=constants, x=tank.x.T, v=tank.v.T,
                                          m=tank.m, rho=tank.rho, p=tank.p, pair_i=pair_i,
                                          pair_j=pair_j, dvdt=dvdt.T, drhodt=drhodt,
                                          tally=tally.array, repeat=repeat)
    if status != 0:
        raise SystemExit(f"fluid_rates failed (status {status})")
    return seconds * 1e6, int(tally["n_pairs"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--peer-json", default=None,
                        help="bench_peer.py --json's file: the one-thread ratios from it")
    parser.add_argument("--repeat", type=int, default=200)
    args = parser.parse_args()
    peer = None
    if args.peer_json and Path(args.peer_json).exists():
        peer = json.loads(Path(args.peer_json).read_text())["1"]
    if os.environ.get("OMP_NUM_THREADS") != "1":
        os.environ["OMP_NUM_THREADS"] = "1"
        os.execv(sys.executable, [sys.executable, *sys.argv])
    gfortran = shutil.which("gfortran")
    if gfortran is None:
        raise SystemExit("gfortran is needed to compile benchmarks/floor_pass.f90")
    march = next((o.split("=", 1)[1] for o in build_info()["compiler_options"].split()
                  if o.startswith("-march=")), "x86-64-v2")
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "floor_pass"
        subprocess.run([gfortran, "-O3", f"-march={march}", "-funroll-loops", "-fno-math-errno",
                        "-J", tmp, str(HERE / "floor_pass.f90"), "-o", str(exe)], check=True)
        print(f"one thread; the floor compiled with -O3 -march={march}; state at t = 0.3 s")
        print(f"{'settings':<10} {'steps':>6} {'pairs':>7} {'within':>7} {'floor (us)':>11} "
              f"{'ours (us)':>10} {'ours/floor':>10} {'floor ns/pair':>13} {'ours ns/pair':>12} "
              f"{'rest of our step (us)':>22}")
        rows = []
        ours_within: dict[str, int] = {}
        for name, settings in SETTINGS.items():
            case = load_case("dam_break", {**overrides(settings), "t_end": 0.9,
                                           "output": False})
            with tempfile.TemporaryDirectory() as out:
                summary = pysph_edu.run(case, out_dir=out).summary
            stages = summary["stage_us_per_step"]
            rest = sum(v for k, v in stages.items() if k != "forces")
            folder = Path(tmp) / name.replace(" ", "_")
            folder.mkdir()
            run, pairs = state_at(load_case("dam_break", overrides(settings)), 0.3, folder)
            n_pairs = pairs[2]
            diffusion = "1" if case.routines.density_diffusion else "0"
            printed = subprocess.run([str(exe), str(folder), diffusion, str(args.repeat)],
                                     capture_output=True, text=True, check=True).stdout.split()
            floor, floor_within = float(printed[0]), int(printed[1])
            ours, within = time_ours(case, run, pairs, args.repeat)
            if within != floor_within:
                raise SystemExit(f"{name}: {within} pairs within the support in ours, "
                                 f"{floor_within} in the floor: not the same sums")
            rows.append((name, summary["steps"], floor, ours, rest, stages))
            ours_within[name] = within
            print(f"{name:<10} {summary['steps']:>6} {n_pairs:>7} {within:>7} {floor:>11.0f} "
                  f"{ours:>10.0f} {ours / floor:>10.2f} {1e3 * floor / within:>13.1f} "
                  f"{1e3 * ours / within:>12.1f} {rest:>22.0f}")
    print("rest of our step: search, integration, checks and output per step (summary.json's "
          "stage_us_per_step without forces)")
    for name, _steps, floor, ours, _rest, _stages in rows:
        within = ours_within[name]
        per_pair = 1e3 * ours / within
        verdict = "at or below" if per_pair <= NS_PER_PAIR_GOAL else "above"
        print(f"  {name}: ours {per_pair:.1f} ns per pair within the support, {verdict} the "
              f"goal of {NS_PER_PAIR_GOAL:.0f} (the floor {1e3 * floor / within:.1f})")
    if peer is None:
        print("(no --peer-json: run make bench-peer for the ratios to PySPH)")
        return
    print("\nbench-peer's one-thread ratios to PySPH (stepping alone, one run), and the ratio "
          "with the pass at the floor and the wall state free:")
    for name, _steps, floor, ours, rest, _stages in rows:
        now = peer["ours"][name]["stepping"] / peer["peer"]["stepping"]
        at_floor = now * (floor + rest) / (ours + rest)
        verdict = "below the goal" if at_floor <= GOALS[name] else "above the goal"
        print(f"  {name}: {now:.2f} now, {at_floor:.2f} at the floor ({verdict} "
              f"{GOALS[name]})")

if __name__ == "__main__":
    main()
