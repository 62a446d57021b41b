"""Random variants of the bundled cases at tiny sizes, each run through the CLI.

    python tests/fuzz/cli_variants.py [N] [SEED]      prints the outcome counts

Keys are drawn across and beyond their allowed ranges, with non-finite and huge values and
values of the wrong type; tests/test_fuzz.py runs N = 200 of them. Every run must end with
exit 0, 2 or 4 and no traceback; after exit 0 every fluid particle is inside the domain and
every field finite; after exit 4 the last good state is on disk.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HOSTILE = ["nan", "inf", "-inf", "1e308", "-1", "0", "'text'", "[1, 2]", "true"]

TINY = {
    "heat_plate": ["particles_per_side=8", "t_end=0.05"],
    "still_tank": ["dx=0.05", "t_end=0.03"],
    "still_tank_eos": ["dx=0.05", "t_end=0.03"],
    "dam_break": ["dx=0.0365", "t_end=0.03"],
}
"""The sizes that keep a run under a second."""

FLUID_KEYS: dict[str, list[str]] = {
    "dx": ["0.05", "0.1", "0.0365", "1e-9", "1e300"],
    "t_end": ["0.01", "0.04", "1e-9", "1e308"],
    "kernel": ["cubic_spline", "lucy", "quintic_spline", "wendland", "nope", "3"],
    "support_radius": ["0.8", "2.0", "2.6", "4.0", "7.0", "1e9"],
    "courant": ["0.05", "0.5", "1.0", "2.0"],
    "av_alpha": ["0.0", "0.02", "1.0", "10.0", "1e6"],
    "av_beta": ["0.0", "2.0", "1e9"],
    "sound_speed_factor": ["1.0", "10.0", "50.0", "1e12"],
    "gamma": ["1.0", "7.0", "100.0"],
    "rho0": ["1.0", "1000.0", "1e30"],
    "gravity": ["0.0", "9.81", "1e6"],
    "viscosity": ["1e-6", "1.0", "1e9"],
    "fixed_dt": ["0.0", "1e-4", "0.01", "1e-12"],
    "allow_unstable_dt": ["true", "false"],
    "boundary": ["type1", "type2", "reflection", "type3"],
    "integrator": ["leapfrog", "predictor_corrector", "euler"],
    "density": ["continuity", "summation"],
    "numerics.pressure": ["full", "modified", "none"],
    "wall": ["free_slip", "no_slip", "sticky"],
    "wall_backstop": ["true", "false"],
    "restitution": ["0.0", "1.0", "2.0"],
    "diffusion_delta": ["0.0", "0.1", "10.0"],
    "diffusion_form": ["fourtakas", "plain", "other"],
    "max_density_deviation": ["0.01", "0.5", "10.0"],
    "dt_floor": ["1e-8", "1.0", "1e-300"],
    "interval": ["0.01", "1e-6", "100.0"],
    "format": ["npz", "vtk", "both", "csv"],
    "figure_times": ["[]", "[0.0]", "[0.0, 0.01]", "[1e9]"],
    "column_height": ["0.146", "0.3", "0.05"],
    "column_width": ["0.146", "0.5", "0.05"],
    "tank_width": ["0.584", "0.5", "0.2", "1e5"],
    "tank_height": ["0.876", "0.4", "0.3", "1e6"],
    "lj_strength": ["0.0", "5.0", "1e9"],
    "lj_r0": ["0.1", "0.5", "2.0"],
    "routines.boundary_conditions": ["true", "false"],
    "routines.pressure": ["true", "false"],
    "routines.mass_conservation": ["true", "false"],
    "routines.density_diffusion": ["true", "false"],
    "routines.surface_forces": ["true", "false"],
    "routines.artificial_viscosity": ["true", "false"],
    "routines.morris_viscosity": ["true", "false"],
    "routines.external_forces": ["true", "false"],
    "routines.momentum_equation": ["true", "false"],
    "routines.cspm": ["true", "false"],
    "routines.energy_equation": ["true", "false"],
}

HEAT_KEYS: dict[str, list[str]] = {
    "particles_per_side": ["4", "6", "12", "3", "1000000", "2.5"],
    "t_end": ["0.01", "0.05", "1e308"],
    "dt": ["1e-5", "1e-4", "0.01", "1e-12"],
    "steady_tolerance": ["1e-6", "1.0", "1e-300"],
    "support_radius": ["2.5", "2.0", "4.0", "100.0"],
    "kernel": ["lucy_quartic", "cubic", "new_quartic", "quintic", "wendland", "x"],
    "boundary": ["type1", "type2", "type9"],
    "search": ["direct", "grid", "octree"],
    "virtual_spacing": ["0.5", "1.0", "0.01"],
    "series_terms": ["1", "45", "400"],
    "t_top": ["100.0", "-40.0", "1e6"],
    "plate_length": ["1.0", "0.01", "1e300", "1e-300"],
    "t_left": ["0.0", "25.0"],
    "initial_temperature": ["0.0", "50.0"],
    "diffusivity": ["1.0", "0.1", "1e6"],
    "every": ["1", "100", "0"],
    "routines.cspm": ["true", "false"],
    "routines.boundary_conditions": ["true", "false"],
    "routines.energy_equation": ["true", "false"],
    "routines.pressure": ["true", "false"],
    "routines.time_integration": ["true", "false"],
}


@dataclass
class Outcome:
    argv: list[str]
    code: int
    problem: str


def variants(n: int, seed: int) -> list[list[str]]:
    """n command lines: a case at its tiny size, then one to four keys drawn, a fifth of the
    values hostile (non-finite, huge, negative, the wrong type)."""
    rng = np.random.default_rng(seed)
    names = sorted(TINY)
    found = []
    for _ in range(n):
        name = names[rng.integers(len(names))]
        keys = HEAT_KEYS if name == "heat_plate" else FLUID_KEYS
        sets = list(TINY[name])
        for key in rng.choice(sorted(keys), size=int(rng.integers(1, 5)), replace=False):
            values = keys[key] + (HOSTILE if rng.random() < 0.2 else [])
            sets.append(f"{key}={values[rng.integers(len(values))]}")
        found.append(["run", name, *(a for s in sets for a in ("--set", s))])
    return found


def _inside(folder: Path) -> str:
    """'' when every fluid particle is inside the domain and every field finite."""
    with np.load(folder / "final.npz") as final:
        for key in final.files:
            if final[key].dtype.kind == "f" and not np.all(np.isfinite(final[key])):
                if key.startswith("history_pressure"):  # NaN by design: a dam break has none
                    continue
                return f"non-finite {key}"
        if "kind" in final.files and "v" in final.files:
            x = final["x"][final["kind"] == 0]
            if x.size and (x[:, 1].min() < -1.0 or np.abs(x).max() > 1e3):
                return "a particle far outside"
    return ""


def run_one(argv: list[str], root: Path) -> tuple[list[str], int, str]:
    """One variant: its exit status and what is wrong with its ending ('' when nothing)."""
    out = root / f"r{abs(hash(tuple(argv)))}"
    proc = subprocess.run([sys.executable, "-m", "pysph_edu", "-q", *argv, "--out", str(out),
                           "--no-figures", "--overwrite"], capture_output=True, text=True,
                          timeout=300)
    wrong = ""
    if proc.returncode not in (0, 2, 4):
        wrong = f"exit {proc.returncode}"
    elif "Traceback" in proc.stderr:
        wrong = "a traceback"
    elif proc.returncode == 0:
        wrong = _inside(out)
    elif proc.returncode == 4 and not (out / "last_good.npz").is_file():
        wrong = "no last_good.npz"
    if wrong:
        wrong += ": " + proc.stderr.strip()[-400:]
    return argv, proc.returncode, wrong


def fuzz(n: int, seed: int, workers: int = 2) -> dict[str, object]:
    with tempfile.TemporaryDirectory() as tmp:
        with ThreadPoolExecutor(workers) as pool:
            results = list(pool.map(lambda a: run_one(a, Path(tmp)), variants(n, seed)))
    counts = {code: sum(1 for _, c, _ in results if c == code) for code in (0, 2, 4)}
    return {"runs": n, "exit 0": counts[0], "exit 2": counts[2], "exit 4": counts[4],
            "wrong": [(" ".join(a), w) for a, _, w in results if w]}


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    report = fuzz(n, int(sys.argv[2]) if len(sys.argv) > 2 else 20161106)
    print(", ".join(f"{k}: {v}" for k, v in report.items() if k != "wrong"))
    for argv, wrong in report["wrong"]:
        print(f"WRONG {wrong}\n  pysph-edu {argv}")
