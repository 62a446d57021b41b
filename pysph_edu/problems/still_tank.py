"""Section 5.2: water at rest in a tank, the flowchart of Fig. 13.

The tank is full from wall to wall and nothing should move: the pressure is
compared with the hydrostatic one, P = rho0 g (H - y), particle by particle and
along the centreline, and the kinetic energy says how still the water stays.
Everything else is every tank's (:mod:`.tank`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from numpy.typing import NDArray

from ..case import Case, CaseError
from ..fluid import Tank, TankProblem, absolute_pressure, centreline_profile
from ..plotting_fluid import animate, plot_compare_hydrostatic, plot_fig11, plot_fig12
from ..reference import hydrostatic_figures
from .base import DemoRun, Report, verdict


class StillTank(TankProblem):
    """Section 5.2: a tank of water at rest, against the hydrostatic pressure."""

    name = "still_tank"
    golden = {"still_tank": {"dx": 0.05, "t_end": 0.2},
              "still_tank_eos": {"dx": 0.05, "t_end": 0.2}}
    """The bundled cases at the sizes the numbers guard runs them (scripts/golden.py)."""
    demo = (DemoRun("still_tank", "still_tank", "5.2", {"dx": 0.02}, {"dx": 0.05}),
            DemoRun("still_tank_eos", "still_tank_eos", "5.2", {"dx": 0.02}, {"dx": 0.05}))
    """The runs of the demo and the figure book (figures.make_all)."""
    examples = {
        "": ("pysph-edu check still_tank_eos --set dx=0.005  validate without running",),
        "check": ("pysph-edu check still_tank_eos --set dx=0.005",),
        "export": ("pysph-edu export still_tank_eos --set dx=0.005 --to pysph tank.py",),
    }
    """The lines of ``pysph-edu --help`` (``""``) and its commands' help that use it."""
    paper_figure = "Fig. 13"
    hydrostatic = True

    def check(self, case: Case) -> None:
        super().check(case)
        g = case.geometry
        if abs(g.column_width - g.tank_width) > 1e-12:
            raise CaseError(f"{case.source}: geometry.column_width = {g.column_width!r}: a "
                            "still tank is full from wall to wall: allowed column_width = "
                            f"tank_width = {g.tank_width!r} (a narrower column breaks: another "
                            "problem, the dam break's)")

    def reference(self, case: Case, tank: Tank, history: dict[str, NDArray]) -> dict[str, Any]:
        y_line, p_line = centreline_profile(case, tank)
        return hydrostatic_figures(case, tank.x[: tank.n_fluid, 1], absolute_pressure(case, tank),
                                   y_line, p_line, history, tank.dx)

    def verdict(self, case: Case, summary: dict[str, Any]) -> dict[str, Any]:
        """Within when the rms pressure error per particle is at most the pressure across
        half a particle, rho0 g (dx/2) in rho0 g H: the resolution to which a particle's
        pressure can be placed (the hydrostatic reference itself is exact)."""
        g = case.geometry
        if case.numerics.pressure == "modified":
            # Batchelor's modified pressure holds the hydrostatic state itself: no force
            # acts, nothing moves, and the comparison is 0 whatever the walls (seen: 0 %
            # with type I, type II and reflecting walls); a check that cannot fail is none
            return verdict("pressure_rms_error", None, 0.5 * g.dx / g.column_height,
                           "modified pressure: the hydrostatic state is imposed, so the "
                           "comparison cannot fail; still_tank_eos is the check")
        return verdict("pressure_rms_error", summary.get("pressure_rms_error"),
                       0.5 * g.dx / g.column_height, "rho0 g dx/2 in rho0 g H, the pressure "
                       "across half a particle: the resolution of a particle's pressure", "%")

    def figures(self, result: Any, out: Path | None) -> list[Any]:
        """Fig. 11 (the particles at t = 0), Fig. 12 (the still tank against hydrostatics)
        and an animation (into a folder only: what stays still, watched)."""
        drawn = [plot_fig11(result, out and out / "fig11_initial.png"),
                 plot_fig12(result, out and out / "fig12_still_tank.png")]
        if out is not None:
            gif = animate(result, out / f"{result.case.name}.gif")
            if gif is not None:
                drawn.append(gif)
        return drawn

    def compare_figure(self, results: Sequence[tuple[str, Any]], path: Path | None) -> Any:
        return plot_compare_hydrostatic(results, path)

    def report(self, summary: dict[str, Any]) -> Report:
        s = summary
        lines = [*self.report_lines(s),
                 f"  against rho0 g (H - y): rms pressure error "
                 f"{100 * s['pressure_rms_error']:.3f} %, largest "
                 f"{100 * s['pressure_max_error']:.3f} % of rho0 g H (per particle; along the "
                 f"centreline: rms {100 * s['pressure_profile_rms_error']:.3f} %, largest "
                 f"{100 * s['pressure_profile_max_error']:.3f} %)",
                 f"  largest displacement {s['max_displacement_dx']:.3g} dx; final kinetic "
                 f"energy {s['kinetic_energy_final']:.3g} J/m",
                 self.speed_line(s)]
        return Report("hydrostatic", f"rms {100 * s['pressure_rms_error']:.2f} %, max "
                      f"{100 * s['pressure_max_error']:.2f} % of rho0gH, moved "
                      f"{s['max_displacement_dx']:.2g} dx", lines)


PROBLEM = StillTank()
"""The still tank, as the registry (:mod:`pysph_edu.problems`) finds it."""
