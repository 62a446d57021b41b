"""Full-size validation of Sections 5.2 and 5.3: prints every figure the fluid issues name.

    python scripts/validate_fluid.py [--out DIR] [--workers 2]

Every run uses the case files as they are, with only the resolution and the end time set here.
No back-stop anywhere (the walls alone keep the water in), so `wall_bounces` and the depth
beyond the wall planes (`wall_penetration_max_dx`, every step) can fail.

* Still tank, full equation of state (`still_tank_eos`, type II walls): dx = 0.01 m run to
  20 s and checked at 5 s and 20 s; dx = 0.005 m to 5 s; the kinetic energy beside it. The
  modified-pressure tank, and the other walls for information.
* Dam break (`dam_break`): dx = a/32 to t = 2 s (survival, walls, the impact's dissipation).
  Its fronts, energy budget, gate and wall pressure at a/32, a/64 and a/128 are
  `scripts/dam_break_study.py`'s (make validate runs it).

Exit status 1 if a check fails.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

VALIDATIONS = [("validate_fluid", [])]
"""The runs `make validate` makes of this script (scripts/validate.py): a folder and its
arguments."""

G = 9.81

RUNS: dict[str, tuple[str, dict[str, Any]]] = {
    # the finest first: it is the longest, so two workers finish together
    "still_tank_eos_20s": ("still_tank_eos", {"t_end": 20.0, "output": False}),
    "still_tank_eos_dx005": ("still_tank_eos", {"dx": 0.005, "output": False}),
    "dam_break_a32": ("dam_break", {"t_end": 2.0}),
    "still_tank": ("still_tank", {}),
    # the other walls, for information, with the side walls 0.1 m above the water (the
    # water would run over a type I contour or a plane that ends at the water line)
    "still_tank_eos_type1": ("still_tank_eos", {"boundary": "type1", "tank_height": 0.4,
                                                "output": False}),
    "still_tank_eos_reflection": ("still_tank_eos", {"boundary": "reflection",
                                                     "tank_height": 0.4, "output": False}),
    # the two settings of the case that the displacement check depends on, each changed alone
    "still_tank_eos_diffusion_20s": ("still_tank_eos", {"t_end": 20.0, "density_diffusion": True,
                                                        "output": False}),
    "still_tank_eos_dry_walls": ("still_tank_eos", {"tank_height": 0.4, "output": False}),
    # the dam break's walls without their contour line, for information
    "dam_break_a32_no_contour": ("dam_break", {"t_end": 2.0, "contour": False, "output": False}),
}


FIGURES_OF = ("dam_break_a32", "still_tank_eos_20s")
"""The runs whose figures are drawn into their folders."""


def run_all(runs: dict[str, tuple[str, dict[str, Any]]], out: str,
            workers: int) -> dict[str, dict[str, Any]]:
    """Every run of ``runs`` (label: case, overrides) into ``out/<label>`` on the sweeps'
    engine: its summary by label (``{"blew_up": ...}`` for one that blew up); the runs of
    :data:`FIGURES_OF` drawn."""
    from pysph_edu import load_case
    from pysph_edu.report import draw_run_figures
    from pysph_edu.sweep import run_measured

    def drawn(summary: dict[str, Any], result: Any) -> dict[str, Any]:
        if result.out_dir is not None and result.out_dir.name in FIGURES_OF:
            draw_run_figures(result, result.out_dir)
        return summary

    return run_measured([(label, load_case(name, overrides))
                         for label, (name, overrides) in runs.items()], out, workers, drawn)


def at(raw: list, t: float, column: int) -> float:
    """The value of a history column at the recorded time nearest t."""
    rows = np.asarray(raw)
    return float(rows[np.argmin(np.abs(rows[:, 0] - t)), column])


def still_tanks(s: dict[str, Any], check: Callable[[str, bool, str], None]) -> None:
    """The still tanks: the printed table and their checks."""
    t = s["still_tank"]
    check("modified-pressure tank: nobody moved in 5 s", t["max_displacement_dx"] < 1e-10,
          f"largest displacement {t['max_displacement_dx']:.2e} dx after {t['steps']} steps")
    e, fine = s["still_tank_eos_20s"], s["still_tank_eos_dx005"]
    raw = e["pressure_error_raw"]
    print("\n== still tank, full Tait equation and gravity, type II walls (per particle: every"
          "\n   fluid particle against rho0 g (H - y); centreline: 20 heights interpolated by"
          "\n   Eq. (4), the way PySPH's hydrostatic_tank measures; in % of rho0 g H)")
    print(f"{'run':<22} {'t (s)':>6} {'rms':>7} {'largest':>8} {'moved (dx)':>10} "
          f"{'kinetic energy (J)':>18}")
    for label, run, times in (("dx = 0.01 m", e, (1.0, 5.0, 10.0, 20.0)),
                              ("dx = 0.005 m", fine, (1.0, 5.0))):
        for tt in times:
            print(f"{label:<22} {tt:>6.1f} {100 * at(run['pressure_error_raw'], tt, 1):>6.3f}% "
                  f"{100 * at(run['pressure_error_raw'], tt, 2):>7.3f}% "
                  f"{at(run['pressure_error_raw'], tt, 3):>10.3f} "
                  f"{at(run['kinetic_energy_raw'], tt, 1):>18.3e}")
    print(f"centreline profile at the end: dx = 0.01 m (20 s) rms "
          f"{100 * e['pressure_profile_rms_error']:.3f} %, largest "
          f"{100 * e['pressure_profile_max_error']:.3f} %; dx = 0.005 m (5 s) rms "
          f"{100 * fine['pressure_profile_rms_error']:.3f} %, largest "
          f"{100 * fine['pressure_profile_max_error']:.3f} %")
    for tt in (5.0, 20.0):
        rms, worst = at(raw, tt, 1), at(raw, tt, 2)
        check(f"still tank dx = 0.01 m at {tt:.0f} s: rms <= 0.5 %, largest <= 2 % of rho0 g H",
              rms <= 0.005 and worst <= 0.02, f"rms {100 * rms:.3f} %, largest {100 * worst:.3f} %")
    ke5, ke20 = at(e["kinetic_energy_raw"], 5.0, 1), at(e["kinetic_energy_raw"], 20.0, 1)
    check("still tank: kinetic energy at 20 s below its value at 5 s", ke20 < ke5,
          f"{ke5:.3e} J at 5 s, {ke20:.3e} J at 20 s")
    check("still tank: largest displacement <= 0.25 dx over 20 s, no wall bounce, none ever "
          "beyond a wall plane", e["max_displacement_dx"] <= 0.25 and e["wall_bounces"] == 0
          and e["wall_penetration_max_dx"] == 0.0,
          f"{e['max_displacement_dx']:.3f} dx, {e['wall_bounces']} bounces, deepest beyond a "
          f"plane {e['wall_penetration_max_dx']:.3f} dx")
    rms_fine, rms_coarse = at(fine["pressure_error_raw"], 5.0, 1), at(raw, 5.0, 1)
    check("still tank: refinement lowers the rms at 5 s (dx = 0.005 m against 0.01 m)",
          rms_fine < rms_coarse, f"{100 * rms_fine:.3f} % against {100 * rms_coarse:.3f} %")
    for label, what in (("still_tank_eos_diffusion_20s", "with the density diffusion on"),
                        ("still_tank_eos_dry_walls", "with the walls 0.1 m above the water")):
        x, tt = s[label], s[label]["t_end"]
        raw_x = x["pressure_error_raw"]
        moved = ", ".join(f"{at(raw_x, t_, 3):.3f} dx at {t_:.0f} s"
                          for t_ in (1.0, 5.0, 10.0, 20.0) if t_ <= tt + 1e-9)
        print(f"  [info] the tank {what}, dx = 0.01 m: largest displacement {moved}; rms "
              f"{100 * x['pressure_rms_error']:.3f} %, largest "
              f"{100 * x['pressure_max_error']:.3f} % at {tt:.0f} s; kinetic energy "
              f"{at(x['kinetic_energy_raw'], tt, 1):.2e} J")
    for label in ("still_tank_eos_type1", "still_tank_eos_reflection"):
        x = s[label]
        print(f"  [info] full-EOS tank, {x['boundary']} walls 0.1 m above the water, 5 s: rms "
              f"{100 * x['pressure_rms_error']:.2f} %, largest "
              f"{100 * x['pressure_max_error']:.2f} %; moved {x['max_displacement_dx']:.3f} dx; "
              f"{x['particles_outside']} outside; "
              f"{x['wall_bounces']} wall bounces")


def dam_breaks(s: dict[str, Any], check: Callable[[str, bool, str], None]) -> None:
    """The dam breaks: convergence of the front, the table and their checks."""
    d = s["dam_break_a32"]
    ke = np.asarray(d["kinetic_energy_raw"])
    check("dam break a/32 survives to t = 2 s: no NaN, none through a wall, no bounce, none "
          "stuck", d["t_end"] >= 2.0 - 1e-9 and d["wall_penetration_max_dx"] < 0.5
          and d["wall_bounces"] == 0 and d["particles_stuck_to_walls"] == 0
          and d["dt_min"] > 0.1 * d["dt_max"],
          f"t = {d['t_end']:.3f} s, deepest beyond a wall plane {d['wall_penetration_max_dx']:.3f}"
          f" dx, {d['wall_bounces']} bounces, {d['particles_stuck_to_walls']} stuck, dt "
          f"{d['dt_min']:.2e} to {d['dt_max']:.2e} s")
    check("dam break a/32: the kinetic energy at 2 s is below its peak (the impact dissipates)",
          ke[-1, 1] < 0.5 * ke[:, 1].max(),
          f"peak {ke[:, 1].max():.3e} J at t = {ke[np.argmax(ke[:, 1]), 0]:.2f} s, "
          f"{ke[-1, 1]:.3e} J at 2 s")
    bare = s["dam_break_a32_no_contour"]
    print(f"  [info] dam break a/32 to 2 s with type II layers alone (no contour line): deepest "
          f"beyond a wall plane {bare['wall_penetration_max_dx']:.3f} dx; after the shift "
          f"{bare['front_best_shift_T']:.3f}: mean {100 * bare['front_error_mean_after_shift']:.1f}"
          f" %, max {100 * bare['front_error_max_after_shift']:.1f} %")
    print("  [info] the dam break's fronts against the experiments, their convergence, the "
          "energy budget and the wall pressure: scripts/dam_break_study.py")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="out/validate_fluid")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    import pysph_edu.cli  # noqa: F401  (an editable install builds here once, not in each worker)

    s = run_all(RUNS, args.out, args.workers)

    checks: list[tuple[str, bool, str]] = []

    def check(name: str, ok: bool, detail: str) -> None:
        checks.append((name, ok, detail))

    blown = {label: r["blew_up"] for label, r in s.items() if "blew_up" in r}
    for label, message in blown.items():
        check(f"{label} runs to its end", False, message)
    if blown:
        for name, ok, detail in checks:
            print(f"  [{'PASS' if ok else 'FAIL'}] {name}: {detail}")
        print(f"\n0 passed, {len(checks)} failed")
        return 1

    still_tanks(s, check)
    dam_breaks(s, check)
    print()
    for name, ok, detail in checks:
        print(f"  [{'PASS' if ok else 'FAIL'}] {name}: {detail}")
    failed = [c for c in checks if not c[1]]
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "validation.json").write_text(json.dumps(
        [{"check": n, "pass": bool(ok), "detail": dd} for n, ok, dd in checks], indent=2) + "\n")
    print(f"\n{len(checks) - len(failed)} passed, {len(failed)} failed; figures in {args.out}/")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
