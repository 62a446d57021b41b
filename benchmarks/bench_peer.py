"""Side by side with PySPH 1.0b2 on its own dam_break_2d, in one run.

    python benchmarks/bench_peer.py [--venv .venv-pysph] [--tf 0.9] [--repeat 3]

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
* kernel, equations: the same in both: Wendland quintic with h = 1.3 dx,
  continuity (Eq. 9), Tait with gamma = 7 and c0 = 10 sqrt(2 g H), Monaghan's
  artificial viscosity with alpha = 0.1, gravity.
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


def run_pysph(exe: Path, tf: float, where: str) -> dict[str, float]:
    t0 = time.perf_counter()
    peer = subprocess.run([str(exe), "run", "dam_break_2d", "--tf", str(tf), "--no-openmp",
                           "--disable-output", "-d", where], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if peer.returncode != 0:
        print(peer.stdout[-2000:], peer.stderr[-2000:])
        raise SystemExit("PySPH failed; no comparison")
    return {"wall": wall,
            "setup": float(re.search(r"Setup took: ([\d.]+)", peer.stdout).group(1)),
            "stepping": float(re.search(r"Run took: ([\d.]+)", peer.stdout).group(1)),
            "particles": int(re.search(r"fluid: (\d+)", peer.stdout).group(1))}


def run_ours(tf: float, where: str) -> dict[str, Any]:
    t0 = time.perf_counter()
    ours = subprocess.run([sys.executable, "-m", "pysph_edu", "run", "dam_break",
                           "--set", "column_width=1.0", "--set", "column_height=2.0",
                           "--set", "tank_width=4.0", "--set", "tank_height=4.0",
                           "--set", f"dx={1 / 33!r}", "--set", f"t_end={tf}",
                           # PySPH's own kernel, h and viscosity, and no density diffusion
                           # (its dam_break_2d has none), whatever the case file holds
                           "--set", "kernel=wendland_quintic", "--set", "support_radius=2.6",
                           "--set", "av_alpha=0.1", "--set", "density_diffusion=false",
                           "--set", "output=false", "--no-figures", "--out", where, "--overwrite"],
                          capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if ours.returncode != 0:
        print(ours.stderr)
        raise SystemExit("pysph-edu failed; no comparison")
    s = json.loads(Path(where, "summary.json").read_text())
    return {"wall": wall, "stepping": s["loop_time_s"], "summary": s}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--venv", default=".venv-pysph")
    parser.add_argument("--tf", type=float, default=0.9)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    if args.repeat < 1 or not args.tf > 0:
        parser.error("--repeat must be at least 1 and --tf positive")
    exe = ensure_pysph(Path(args.venv))
    peer, ours = [], []
    with tempfile.TemporaryDirectory() as tmp:
        first = run_pysph(exe, args.tf, f"{tmp}/pysph")  # generates and compiles its code
        for k in range(args.repeat):
            peer.append(first if k == 0 and first["setup"] < 1.0 else
                        run_pysph(exe, args.tf, f"{tmp}/pysph"))
            ours.append(run_ours(args.tf, f"{tmp}/ours"))
            print(f"round {k + 1}: PySPH {peer[-1]['wall']:.2f} s, "
                  f"pysph-edu {ours[-1]['wall']:.2f} s", flush=True)
    med = statistics.median
    s = ours[-1]["summary"]
    p_wall, o_wall = med(r["wall"] for r in peer), med(r["wall"] for r in ours)
    p_step, o_step = med(r["stepping"] for r in peer), med(r["stepping"] for r in ours)
    n_peer = peer[0]["particles"]
    print(f"\ndam break to t = {args.tf} s, one core; medians of {args.repeat} runs each, "
          "taken in turns")
    print(f"{'':<36} {'PySPH 1.0b2':>12} {'pysph-edu':>10} {'ratio':>7}")
    print(f"{'fluid particles':<36} {n_peer:>12} {s['particles']:>10}")
    print(f"{'whole process (s)':<36} {p_wall:>12.2f} {o_wall:>10.2f} {o_wall / p_wall:>7.2f}")
    print(f"{'stepping alone (s)':<36} {p_step:>12.2f} {o_step:>10.2f} {o_step / p_step:>7.2f}")
    print(f"{'stepping per fluid particle (ms)':<36} {1e3 * p_step / n_peer:>12.3f} "
          f"{1e3 * o_step / s['particles']:>10.3f} "
          f"{(o_step / s['particles']) / (p_step / n_peer):>7.2f}")
    print(f"{'set-up of a run (s)':<36} {med(r['setup'] for r in peer):>12.2f} "
          f"{s['wall_time_s'] - s['loop_time_s']:>10.2f}")
    print(f"{'first PySPH run, its set-up (s)':<36} {first['setup']:>12.2f}")
    print(f"pysph-edu: {s['steps']} steps, front error against Martin & Moyce "
          f"{100 * s['front_error_mean']:.1f} % (mean), {s['particles_outside']} outside")
    print(f"ratio pysph-edu / PySPH, whole process: {o_wall / p_wall:.2f} (target 0.5 or less)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
