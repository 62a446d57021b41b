"""What a run prints: its comparison with the reference, in a few lines.

Used by the command line and the figure index; it reads a run's summary only.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .case import Case
from .driver import CHECKPOINT_EVERY, run
from .progress import say
from .results import figures as draw_figures


def print_plate_summary(summary: dict[str, Any]) -> None:
    s = summary
    print(f"case {s['case']}: {s['particles']} particles ({s['particles_per_side']} per side), "
          f"kernel {s['kernel']}, boundary {s['boundary']}, cspm {s['cspm']}")
    print(f"  stopped by {s['stopped_by']} at t = {s['t_end']:.5f} s after {s['steps']} steps "
          f"(paper: {s['paper_stop_time']} s; exact solution under the same rule: "
          f"{s['exact_stop_time']:.4f} s)")
    print(f"  against the series ({s['series_terms']} odd terms):")
    mx, my = s["max_abs_error_at"]
    nx, ny = s["min_abs_error_at"]
    print(f"    largest |T_SPH - T_series|  {s['max_abs_error']:.4f} degC at ({mx:.4f}, {my:.4f})")
    print(f"    smallest                    {s['min_abs_error']:.2e} degC at ({nx:.4f}, {ny:.4f})")
    print(f"    mean {s['mean_abs_error']:.4f} degC, rms {s['rms_error']:.4f} degC, "
          f"relative (rms) {100 * s['relative_error']:.2f} %")
    print(f"  wall time {s['wall_time_s']:.2f} s (time loop {s['loop_time_s']:.2f} s, "
          f"{s['ns_per_pair_update']:.2f} ns per pair-update)")


def print_fluid_summary(summary: dict[str, Any]) -> None:
    s = summary
    print(f"case {s['case']}: {s['particles']} fluid + {s['virtual_particles']} virtual particles"
          f" (dx = {s['dx']:.4g} m), kernel {s['kernel']}, walls {s['boundary']}, "
          f"{s['density']} density, {s['pressure']} pressure, {s['integrator']}")
    print(f"  t = {s['t_end']:.4f} s after {s['steps']} steps ({s['stopped_by']}); "
          f"{s['particles_outside']} particles outside the tank, {s['wall_bounces']} wall bounces"
          f" (deepest beyond a wall plane during the run: {s['wall_penetration_max_dx']:.3f} dx)")
    if s["problem"] == "still_tank":
        print(f"  against rho0 g (H - y): rms pressure error {100 * s['pressure_rms_error']:.3f} %"
              f", largest {100 * s['pressure_max_error']:.3f} % of rho0 g H (per particle; "
              f"along the centreline: rms {100 * s['pressure_profile_rms_error']:.3f} %, largest "
              f"{100 * s['pressure_profile_max_error']:.3f} %)")
        print(f"  largest displacement {s['max_displacement_dx']:.3g} dx; final kinetic energy "
              f"{s['kinetic_energy_final']:.3g} J/m")
    else:
        if "front_error_mean" in s:
            print(f"  surge front against Martin & Moyce, T in [0.5, 3], no time shift: mean "
                  f"{100 * s['front_error_mean']:.1f} %, largest {100 * s['front_error_max']:.1f} %"
                  f" (Koshizuka & Oka: mean {100 * s['front_error_mean_koshizuka_oka']:.1f} %)")
            print(f"  best constant shift T -> T - {s['front_best_shift_T']:.3f}: mean "
                  f"{100 * s['front_error_mean_after_shift']:.1f} %, largest "
                  f"{100 * s['front_error_max_after_shift']:.1f} % (Koshizuka & Oka: mean "
                  f"{100 * s['front_error_mean_koshizuka_oka_after_shift']:.1f} %)")
        print(f"  {s['particles_stuck_to_walls']} particles alone on a wall")
        if "height_error_max" in s:
            print(f"  column height against Martin & Moyce Table 6, tau <= "
                  f"{s['height_window_tau']:g}: mean "
                  f"{100 * s['height_error_mean']:.1f} %, largest "
                  f"{100 * s['height_error_max']:.1f} %")
    print(f"  wall time {s['wall_time_s']:.2f} s ({s['particle_steps_per_s'] / 1e6:.2f} M "
          f"particle-steps/s, {s['ns_per_pair']:.0f} ns per pair and step)")


def print_summary(summary: dict[str, Any]) -> None:
    """The comparison of any run with its reference."""
    if summary["problem"] == "heat_diffusion":
        print_plate_summary(summary)
    else:
        print_fluid_summary(summary)


def run_case(case: Case, out: Path, progress: bool, resume: bool = False,
             overwrite: bool = False, checkpoint_every: float = CHECKPOINT_EVERY) -> Any:
    """Run any case into ``out`` and print its comparison; the result."""
    result = run(case, out_dir=out, progress=progress, resume=resume, overwrite=overwrite,
                 checkpoint_every=checkpoint_every)
    print_summary(result.summary)
    return result


def draw_run_figures(result: Any, out: Path) -> list[Path]:
    """The figures of a finished run, into its folder (each in its manifest as drawn)."""
    say(f"writing the figures to {out}/ ...")
    return draw_figures(result, out)


def reference_line(s: dict[str, Any]) -> tuple[str, str]:
    if s["problem"] == "heat_diffusion":
        return ("series solution", f"max {s['max_abs_error']:.3f} degC, mean "
                f"{s['mean_abs_error']:.4f} degC, stop {s['t_end']:.3f} s")
    if s["problem"] == "still_tank":
        return ("hydrostatic", f"rms {100 * s['pressure_rms_error']:.2f} %, max "
                f"{100 * s['pressure_max_error']:.2f} % of rho0gH, moved "
                f"{s['max_displacement_dx']:.2g} dx")
    text = ""
    if "front_error_mean" in s:
        text = (f"front mean {100 * s['front_error_mean']:.1f} % max "
                f"{100 * s['front_error_max']:.1f} %")
    if "height_error_max" in s:
        text += f", height max {100 * s['height_error_max']:.1f} %"
    return ("Martin & Moyce", text)
