"""What every fluid problem shares: :class:`TankProblem`, the schema, its rules, the run,
the rebuilt result, the report's first lines and export. A problem built on it (the still
tank, the dam break, the channels, the vortex, the drops) adds its name, its reference,
its figures and its report.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from numpy.typing import NDArray

from ..case import Case, Renamed
from ..errors import RunFolderError
from ..export import pysph_application
from ..output import frames_from
from ..problems.base import Report
from ..reading import read_npz
from .result import FluidResult
from .run import TankRun
from .schema import SECTIONS, _support_from_h, acoustic_dt, check_tank
from .state import Constants, Tank, build_tank, constants


class TankProblem:
    """What every tank shares: the schema, its rules, the run and the rebuilt result. A
    tank problem adds its name, its reference (:meth:`reference`), its figures and its
    report (the tank problems of :mod:`pysph_edu.problems`)."""

    name = "tank"
    paper_figure = "Fig. 8"
    sections = SECTIONS
    renamed = (Renamed("numerics.h_factor", "numerics.support_radius", _support_from_h),)
    """Old spellings a case file may still use (README lists them)."""
    hydrostatic = False
    """Whether the histories follow the pressure's distance from rho0 g (H - y)."""
    probes = True
    """A tank's case may name pressure probes (``[[probes]]``): their pressure is recorded."""

    def check(self, case: Case) -> None:
        check_tank(case)

    def build(self, case: Case) -> Tank:
        """Steps 1 and 2: the particles (:func:`build_tank`)."""
        return build_tank(case)

    def constants(self, case: Case, dx: float) -> Constants:
        """The numbers derived once from the case (:func:`constants`)."""
        return constants(case, dx)

    def short(self, case: Case, steps: int) -> Case:
        n = case.numerics
        step = n.fixed_dt if n.fixed_dt > 0 else acoustic_dt(case)
        return case.with_(t_end=min(n.t_end, steps * step))

    def start(self, case: Case) -> TankRun:
        return TankRun(case)

    def rebuild(self, case: Case, summary: dict[str, Any], arrays: dict[str, NDArray],
                folder: Path) -> FluidResult:
        tank = self.build(case)
        for key in ("x", "v", "rho", "p"):
            getattr(tank, key)[...] = arrays[key]
        history = {k[len("history_"):]: v for k, v in arrays.items() if k.startswith("history_")}
        frames: list[dict[str, Any]] = []
        if (folder / "frames.npz").exists() or (folder / "frames.npz").is_symlink():
            data = read_npz(folder / "frames.npz")  # a regular file, within its bound
            try:
                frames = frames_from(data)
            except (KeyError, ValueError, TypeError) as err:
                raise RunFolderError(f"{folder / 'frames.npz'}: damaged ({err})") from None
        return FluidResult(case=case, tank=tank, x0=arrays["x0"], summary=summary,
                           history=history, frames=frames, out_dir=folder)

    def reference(self, case: Case, tank: Tank, history: dict[str, NDArray]) -> dict[str, Any]:
        """The figures against the problem's reference, for ``summary.json``."""
        return {}

    exports = ("pysph",)
    """The research codes a tank's case can be written for (``pysph-edu export``)."""

    def export_text(self, case: Case, to: str) -> str:
        """The case as a ``to`` application (PySPH 1.0b2's WCSPH scheme)."""
        return pysph_application(case, constants(case, case.geometry.dx))

    def report_lines(self, summary: dict[str, Any]) -> list[str]:
        """The first lines of every tank's report: the set-up and what left the tank."""
        s = summary
        return [
            f"case {s['case']}: {s['particles']} fluid + {s['virtual_particles']} virtual "
            f"particles (dx = {s['dx']:.4g} m), kernel {s['kernel']}, walls {s['boundary']}, "
            f"{s['density']} density, {s['pressure']} pressure, {s['integrator']}",
            f"  t = {s['t_end']:.4f} s after {s['steps']} steps ({s['stopped_by']}); "
            f"{s['particles_outside']} particles outside the tank, {s['wall_bounces']} wall "
            f"bounces (deepest beyond a wall plane during the run: "
            f"{s['wall_penetration_max_dx']:.3f} dx)"]

    def speed_line(self, summary: dict[str, Any]) -> str:
        s = summary
        return (f"  wall time {s['wall_time_s']:.2f} s ({s['particle_steps_per_s'] / 1e6:.2f} M "
                f"particle-steps/s, {s['ns_per_pair']:.0f} ns per pair and step)")

    def report(self, summary: dict[str, Any]) -> Report:
        return Report("", "", [*self.report_lines(summary), self.speed_line(summary)])

