"""The flows with exact solutions beside PySPH 1.0b2, in one run on this machine.

    python benchmarks/bench_exact_peer.py [--venv .venv-pysph] [--nx 50] [--across 60]

* Taylor-Green vortex, Re = 100, to t = 2: PySPH's own ``taylor_green`` with its schemes
  ``wcsph`` and ``edac`` (its defaults otherwise: quintic spline, h = dx) at nx per side,
  and ours (``cases/taylor_green.toml``, Wendland's kernel with h = 2 dx) at the same nx,
  as the paper's scheme and with the particle shifting. PySPH's errors, taken by its own
  post-processing (``results.npz``: l1 and linf at the last time), and ours by the same
  definitions (``l1_velocity_error``, ``max_speed_decay_error``).
* Poiseuille flow, Re = 0.0125, to one diffusion time L^2 / nu: PySPH's own ``poiseuille``
  (transport-velocity scheme, 60 particles across, its t = 100 with L = 1 and nu = 0.01) and
  ours (``cases/poiseuille.toml``, L = 1e-3 m and nu = 1e-6, t = 1 s) at the same number of
  particles across. Both errors are the largest |u - u_series| / v0 at the end, PySPH's
  computed here from its final particles with the same series
  (:func:`pysph_edu.reference.channel_velocity`).

Every run on one thread (PySPH ``--no-openmp``), one after the other, with PySPH's generated
code compiled by a first short run that is not timed. The wall time is the whole process.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_peer import ensure_pysph  # noqa: E402


def _timed(cmd: list[str], threads: int = 1) -> tuple[float, subprocess.CompletedProcess]:
    env = {**os.environ, "OMP_NUM_THREADS": str(threads), "OMP_WAIT_POLICY": "ACTIVE",
           "GOMP_SPINCOUNT": "20000"}  # as ours wait by default (pysph_edu/_fortran.py)
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        print(done.stdout[-2000:], done.stderr[-2000:])
        raise SystemExit(f"failed: {' '.join(cmd[:4])} ...")
    return wall, done


def pysph_taylor_green(exe: Path, scheme: str, nx: int, where: str) -> dict[str, Any]:
    base = [str(exe), "run", "taylor_green", "--scheme", scheme, "--nx", str(nx), "--re", "100",
            "--no-openmp", "-d", where, "--pfreq", "1000000"]
    _timed([*base, "--tf", "0.01"])                     # generates and compiles its code
    wall, _ = _timed([*base, "--tf", "2.0"])
    with np.load(Path(where) / "results.npz") as res:
        return {"wall": wall, "l1": float(res["l1"][-1]), "decay": float(res["linf"][-1]),
                "t": float(res["t"][-1])}


def ours(case: str, sets: list[str], where: str) -> dict[str, Any]:
    cmd = [sys.executable, "-m", "pysph_edu", "run", case,
           *[a for kv in [*sets, "output=false"] for a in ("--set", kv)], "--no-figures",
           "--out", where, "--overwrite"]
    wall, _ = _timed(cmd)
    return {"wall": wall, "summary": json.loads(Path(where, "summary.json").read_text())}


def pysph_poiseuille(exe: Path, where: str) -> dict[str, Any]:
    from pysph_edu.reference import channel_velocity

    base = [str(exe), "run", "poiseuille", "--no-openmp", "-d", where]
    _timed([*base, "--tf", "0.01"])
    wall, _ = _timed([*base])                           # its own t = 100
    with np.load(Path(where) / "results.npz") as res:
        y, u = res["y"], res["u"]
    width, nu, re = 1.0, 0.01, 0.0125
    vmax = nu * re / width
    force = vmax * 2 * nu / (0.5 * width) ** 2
    exact = channel_velocity(y, 100.0, width, nu, force, 0.0)
    return {"wall": wall, "error": float(np.abs(u - exact).max() / vmax),
            "mean": float(np.abs(u - exact).mean() / vmax), "particles": int(y.size)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--venv", default=".venv-pysph")
    parser.add_argument("--nx", type=int, default=50)
    parser.add_argument("--across", type=int, default=60)
    parser.add_argument("--skip-poiseuille", action="store_true")
    args = parser.parse_args(argv)
    exe = ensure_pysph(Path(args.venv))
    peer_python = Path(args.venv) / "bin" / "python"
    if subprocess.run([str(peer_python), "-c", "import matplotlib"],
                      capture_output=True).returncode != 0:
        # PySPH's examples import it in their post-processing, which writes the errors
        subprocess.run([str(peer_python), "-m", "pip", "install", "-q", "matplotlib"], check=True)
    with tempfile.TemporaryDirectory() as tmp:
        print(f"Taylor-Green vortex, Re = 100, t = 2, nx = {args.nx}, one thread each")
        print(f"  {'code, scheme':<36} {'L1':>8} {'decay err':>9} {'wall (s)':>9}")
        rows = {}
        for scheme in ("wcsph", "edac"):
            r = pysph_taylor_green(exe, scheme, args.nx, f"{tmp}/tg_{scheme}")
            rows[scheme] = r
            print(f"  {'PySPH 1.0b2, ' + scheme:<36} {r['l1']:>8.4f} {r['decay']:>9.4f} "
                  f"{r['wall']:>9.1f}", flush=True)
        for label, sets in (("pysph-edu, the paper's scheme", []),
                            ("pysph-edu, with particle shifting", ["particle_shifting=true"])):
            r = ours("taylor_green", [f"nx={args.nx}", *sets], f"{tmp}/tg_ours")
            s = r["summary"]
            rows[label] = r
            print(f"  {label:<36} {s['l1_velocity_error']:>8.4f} "
                  f"{s['max_speed_decay_error']:>9.4f} {r['wall']:>9.1f}", flush=True)
        shifted = rows["pysph-edu, with particle shifting"]["wall"]
        ratio = shifted / rows["edac"]["wall"]
        print(f"  wall time of ours with shifting / PySPH edac: {ratio:.2f}"
              " (goal of the issue: at most 0.5)")
        if not args.skip_poiseuille:
            print(f"\nPoiseuille flow, Re = 0.0125, to one diffusion time, {args.across} across")
            peer = pysph_poiseuille(exe, f"{tmp}/pois_pysph")
            mine = ours("poiseuille", [f"particles_across={args.across}"], f"{tmp}/pois_ours")
            s = mine["summary"]
            print(f"  PySPH 1.0b2 poiseuille (TVF, {peer['particles']} particles): largest "
                  f"|u - u_series| / v0 {100 * peer['error']:.3f} %, mean {100 * peer['mean']:.3f} "
                  f"%, wall {peer['wall']:.1f} s")
            print(f"  pysph-edu poiseuille ({s['particles']} particles): largest "
                  f"{100 * s['final_velocity_error_rel']:.3f} %, rms "
                  f"{100 * s['final_velocity_rms_error_rel']:.3f} %, wall {mine['wall']:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
