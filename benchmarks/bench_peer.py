"""Side by side with PySPH 1.0b2 on its own dam_break_2d, in one run.

    python benchmarks/bench_peer.py [--venv .venv-pysph] [--tf 0.9] [--repeat 3] [--threads 2]

Two settings of ours against PySPH's one: the case file's own (cases/dam_break.toml at
PySPH's geometry: h = 2 dx, density diffusion, alpha = 0.02) and PySPH's (h = 1.3 dx,
alpha = 0.1, no diffusion: "matched"); first on one core each, then on --threads OpenMP
threads each (PySPH with --openmp; both with the OpenMP wait ours sets by default, a short
spin then asleep: OMP_WAIT_POLICY=ACTIVE, GOMP_SPINCOUNT=20000), where the machine has the
cores.

Installs PySPH 1.0b2 into its own virtual environment (the first time: it
compiles for several minutes), runs its dam_break_2d example (1 m x 2 m column
in a 4 m tank, dx = 0.03 m, one core, no OpenMP, output disabled) to t = 0.9 s,
then this project's dam break at the same geometry (dx = 1/33 m: PySPH's own
spacing, see below) to the same time with output off, and prints both wall
times and their ratios. The two codes take turns, ``--repeat`` times each, and
the medians are compared, so that a slow minute of a shared machine falls on
both. The first PySPH run also generates and compiles its code; that one-off
set-up is reported apart.

What differs, so that the ratio is read honestly:

* particles: PySPH puts 34 x 67 = 2,278 particles on the block's edges, which
  spaces them 1/33 m apart; this project puts 33 x 66 = 2,178 at the centres
  of cells of that side. Same spacing and smoothing length, 4 % fewer
  particles here; the time per particle-step is printed too.
* kernel, equations (matched): the same in both: Wendland quintic with h = 1.3 dx,
  continuity (Eq. 9), Tait with gamma = 7 and c0 = 10 sqrt(2 g H), Monaghan's
  artificial viscosity with alpha = 0.1, gravity. The case file's settings take
  h = 2 dx (about 2.4 times the pairs) and add the density diffusion.
* PySPH adds XSPH (eps = 0.5) and a variable smoothing length (Ferrari);
  this project has neither.
* walls: PySPH uses two layers of dynamic boundary particles (continuity and
  Tait with a hydrostatic correction); this project three layers of Adami
  type II particles (pressure extrapolated from the fluid, never negative)
  with the type I contour line on the wall planes (Lennard-Jones repulsion
  within dx/2), as its case file has them, and no backstop.
* time stepping: PySPH's predictor-evaluator-corrector with an adaptive step
  (CFL 0.3) and 50 damped steps at the start; this project Liu & Liu's
  leap-frog with Courant 0.2. Both evaluate the forces once a step.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any


def ensure_pysph(venv: Path) -> Path:
    exe = venv / "bin" / "pysph"
    if not exe.exists():
        print(f"installing PySPH 1.0b2 into {venv} (the first time takes several minutes) ...",
              flush=True)
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        subprocess.run([str(venv / "bin" / "pip"), "install", "-q", "pysph==1.0b2"], check=True)
    return exe


WAIT = {"OMP_WAIT_POLICY": "ACTIVE", "GOMP_SPINCOUNT": "20000"}
"""How both codes' OpenMP threads wait: ours's default (pysph_edu/_fortran.py), for both."""


def run_pysph(exe: Path, tf: float, where: str, threads: int = 1) -> dict[str, float]:
    """PySPH's own dam_break_2d, output off: on one core without OpenMP, or with
    ``--openmp`` on ``threads`` threads (waiting as ours do, ``WAIT``)."""
    openmp = ["--openmp"] if threads > 1 else ["--no-openmp"]
    env = {**os.environ, "OMP_NUM_THREADS": str(threads), **WAIT}
    t0 = time.perf_counter()
    peer = subprocess.run([str(exe), "run", "dam_break_2d", "--tf", str(tf), *openmp,
                           "--disable-output", "-d", where], capture_output=True, text=True,
                          env=env)
    wall = time.perf_counter() - t0
    if peer.returncode != 0:
        print(peer.stdout[-2000:], peer.stderr[-2000:])
        raise SystemExit("PySPH failed; no comparison")
    return {"wall": wall,
            "setup": float(re.search(r"Setup took: ([\d.]+)", peer.stdout).group(1)),
            "stepping": float(re.search(r"Run took: ([\d.]+)", peer.stdout).group(1)),
            "particles": int(re.search(r"fluid: (\d+)", peer.stdout).group(1))}


GEOMETRY = ["column_width=1.0", "column_height=2.0", "tank_width=4.0", "tank_height=4.0",
            f"dx={1 / 33!r}"]
"""PySPH's dam_break_2d: a 1 m x 2 m column in a 4 m tank, at PySPH's own spacing."""

SETTINGS = {
    "case file": [],
    # PySPH's own kernel, h = 1.3 dx and viscosity, and no density diffusion (its
    # dam_break_2d has none), whatever the case file holds
    "matched": ["kernel=wendland_quintic", "support_radius=2.6", "av_alpha=0.1",
                "density_diffusion=false"],
}
"""Our settings: the case file's own (at PySPH's geometry), and PySPH's."""


def run_ours(tf: float, where: str, settings: list[str], threads: int = 1) -> dict[str, Any]:
    sets = [f"t_end={tf}", "output=false", *GEOMETRY, *settings]
    env = {**os.environ, "OMP_NUM_THREADS": str(threads), **WAIT}
    t0 = time.perf_counter()
    ours = subprocess.run([sys.executable, "-P", "-m", "pysph_edu", "run", "dam_break",
                           *[a for kv in sets for a in ("--set", kv)], "--no-figures",
                           "--out", where, "--overwrite"], capture_output=True, text=True,
                          env=env)
    wall = time.perf_counter() - t0
    if ours.returncode != 0:
        print(ours.stderr)
        raise SystemExit("pysph-edu failed; no comparison")
    s = json.loads(Path(where, "summary.json").read_text())
    if s.get("openmp_threads", 1) != threads:
        raise SystemExit(f"pysph-edu ran on {s.get('openmp_threads')} threads, not {threads}: "
                         "a build without OpenMP (-Dopenmp=disabled)?")
    return {"wall": wall, "stepping": s["loop_time_s"], "summary": s}


def compare(exe: Path, tf: float, repeat: int, threads: int, tmp: str) -> dict[str, Any]:
    """PySPH and ours in both settings, taking turns ``repeat`` times; the medians."""
    peer: list[dict[str, float]] = []
    ours: dict[str, list[dict[str, Any]]] = {k: [] for k in SETTINGS}
    first = run_pysph(exe, tf, f"{tmp}/pysph", threads)  # generates and compiles its code
    for k in range(repeat):
        peer.append(first if k == 0 and first["setup"] < 1.0 else
                    run_pysph(exe, tf, f"{tmp}/pysph", threads))
        line = f"round {k + 1}, {threads} thread(s): PySPH {peer[-1]['wall']:.2f} s"
        for name, settings in SETTINGS.items():
            ours[name].append(run_ours(tf, f"{tmp}/ours", settings, threads))
            line += f", pysph-edu ({name}) {ours[name][-1]['wall']:.2f} s"
        print(line, flush=True)
    med = statistics.median
    return {"peer": {key: med(r[key] for r in peer) for key in ("wall", "stepping")},
            "peer_particles": peer[0]["particles"], "first_setup": first["setup"],
            "ours": {name: {"wall": med(r["wall"] for r in runs),
                            "stepping": med(r["stepping"] for r in runs),
                            "summary": runs[-1]["summary"]} for name, runs in ours.items()}}


def report(result: dict[str, Any], threads: int, tf: float, repeat: int) -> None:
    p = result["peer"]
    print(f"\ndam break to t = {tf} s, {threads} thread(s) each; medians of {repeat} runs "
          "each, taken in turns")
    print(f"{'':<34} {'PySPH 1.0b2':>12} {'ours: case file':>16} {'ours: matched':>14}")
    o = result["ours"]
    print(f"{'fluid particles':<34} {result['peer_particles']:>12} "
          f"{o['case file']['summary']['particles']:>16} "
          f"{o['matched']['summary']['particles']:>14}")
    for key, label in (("wall", "whole process (s)"), ("stepping", "stepping alone (s)")):
        print(f"{label:<34} {p[key]:>12.2f} {o['case file'][key]:>16.2f} "
              f"{o['matched'][key]:>14.2f}")
    print(f"{'steps':<34} {'':>12} {o['case file']['summary']['steps']:>16} "
          f"{o['matched']['summary']['steps']:>14}")
    print(f"{'searches of the pair list per step':<34} {'':>12} "
          f"{o['case file']['summary']['searches_per_step']:>16.3f} "
          f"{o['matched']['summary']['searches_per_step']:>14.3f}")
    for name in SETTINGS:
        s = o[name]["summary"]
        print(f"ratio pysph-edu ({name}) / PySPH, whole process, {threads} thread(s): "
              f"{o[name]['wall'] / p['wall']:.2f}, stepping alone "
              f"{o[name]['stepping'] / p['stepping']:.2f}   (front error against Martin & Moyce "
              f"{100 * s['front_error_mean']:.1f} % mean, {s['particles_outside']} outside)")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--venv", default=".venv-pysph")
    parser.add_argument("--tf", type=float, default=0.9)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--threads", type=int, default=2,
                        help="the second comparison's threads (skipped with 1 or on one core)")
    parser.add_argument("--json", default=None,
                        help="also write the medians here (benchmarks/bench_floor.py reads them)")
    args = parser.parse_args()
    if args.repeat < 1 or not args.tf > 0 or args.threads < 1:
        parser.error("--repeat and --threads must be at least 1 and --tf positive")
    exe = ensure_pysph(Path(args.venv))
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        counts = [1] + ([args.threads] if args.threads > 1 and (os.cpu_count() or 1) >= 2
                        else [])
        for threads in counts:
            results[threads] = compare(exe, args.tf, args.repeat, threads, tmp)
            report(results[threads], threads, args.tf, args.repeat)
    if len(results) == 2:
        n = counts[1]
        for name in SETTINGS:
            one, many = results[1]["ours"][name], results[n]["ours"][name]
            print(f"pysph-edu ({name}): {n} threads {one['wall'] / many['wall']:.2f}x as fast "
                  f"as one (stepping alone {one['stepping'] / many['stepping']:.2f}x)")
        peer_one, peer_many = results[1]["peer"]["wall"], results[n]["peer"]["wall"]
        print(f"PySPH: {n} threads {peer_one / peer_many:.2f}x as fast as one")
    print("goals (the performance issue): one thread, stepping alone, case file <= 0.30 of "
          "PySPH, matched <= 0.25; searches per step <= 0.12 matched; 2 threads at least 1.6x "
          "one at both settings")
    if args.json:
        plain = {str(k): {"peer": r["peer"], "ours": {name: {key: o[key] for key in
                                                             ("wall", "stepping")} |
                                                      {"steps": o["summary"]["steps"]}
                                                      for name, o in r["ours"].items()}}
                 for k, r in results.items()}
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(plain, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
