"""Section 5.3: a water column let go in a tank, the flowchart of Fig. 15.

The column is narrower than the tank; its surge front and its residual height
are compared with Martin & Moyce's (1952) and Koshizuka & Oka's (1996)
measurements over the windows the experiments define them on
(:func:`pysph_edu.experiments.free_surface_figures`). Beside the paper's measures:

* the front at a fixed depth h* (``output.front_depth``), a measure that
  converges, with the tip front (the outermost particle) beside it;
* the energy budget (every tank's: :meth:`.tank.TankRun.energy`);
* a gate that is lifted (``geometry.gate``): type II wall particles in front of
  the column, moved by ``sph_boundaries::gate_lift``;
* pressure probes (``[[probes]]``, every tank's), compared with Lobovsky et al.
  (2014) in a tank of their shape (``cases/dam_break_lobovsky.toml``).

Everything else is every tank's (:mod:`.tank`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._fortran import KIND_VIRTUAL_I, KIND_VIRTUAL_II
from ..case import Case, CaseError, positive, spec
from ..experiments import (
    FRONT_DEPTH,
    depth_front,
    energy_figures,
    experiments_disagreement,
    free_surface_figures,
    free_surface_histories,
    lobovsky_shape,
    probe_figures,
    second_code_figures,
    water_depth,
)
from ..fluid import (
    SECTIONS,
    FluidGeometry,
    FluidOutput,
    Tank,
    TankProblem,
    TankRun,
    build_tank,
    constants,
    stuck_to_walls,
)
from ..plotting_fluid import (
    animate,
    plot_compare_fronts,
    plot_energy_budget,
    plot_fig11,
    plot_fig14,
    plot_front_and_height,
    plot_probes,
)
from .base import DemoRun, Report, verdict

GATE_LAWS = {"instant": 0, "measured": 1, "froude": 1, "constant": 2}
"""The gate's laws (``geometry.gate``) and sph_boundaries' number for each: instant (no
gate: the paper's), the lift Liao et al. (2015) measured as Sun et al. (2019) fit it, the
same Froude-scaled to the column, and a constant speed."""

GATE_MEASURED_HEIGHT = 0.4
"""m: the height of the column whose gate's lift was measured (Liao et al. 2015)."""


@dataclass(frozen=True)
class DamBreakGeometry(FluidGeometry):
    gate: str = spec("instant", "", "how the column is let go: instant (no gate, the paper's); "
                     "measured, the lift of Liao et al.'s (2015) gate, y = -285.115 t^3 + "
                     "72.305 t^2 + 0.1463 t (Sun et al. 2019), for a column 0.4 m high; froude, "
                     "that lift Froude-scaled to this column (lengths by H/0.4 m, times by "
                     "their square root); constant, at gate_speed", choices=tuple(GATE_LAWS))
    gate_speed: float = spec(1.0, "m/s", "the lift speed of gate = constant", positive, "> 0")


@dataclass(frozen=True)
class DamBreakOutput(FluidOutput):
    front_depth: float = spec(FRONT_DEPTH, "a", "h* of the depth front (the largest x where "
                              "the water is at least h* deep), in column widths; one particle "
                              "spacing dx if that is more", lambda v: 0.0 < v <= 1.0,
                              "0 < value <= 1 (in column widths)")


DAM_BREAK_SECTIONS: dict[str, type] = {**SECTIONS, "geometry": DamBreakGeometry,
                                       "output": DamBreakOutput}
"""The sections of a dam break's case file: a tank's, with the gate and the depth front."""


def gate_scales(case: Case) -> tuple[int, float, float, float]:
    """The gate's law for sph_boundaries::gate_lift: its number, the length and time scales
    of the measured lift (1 and 1 as measured; H/0.4 m and its square root Froude-scaled),
    and the constant speed."""
    geo = case.geometry
    scale = geo.column_height / GATE_MEASURED_HEIGHT if geo.gate == "froude" else 1.0
    return GATE_LAWS[geo.gate], scale, math.sqrt(scale), geo.gate_speed


def build_with_gate(case: Case) -> Tank:
    """A tank (:func:`.tank.build_tank`) and, unless the release is instant, the gate: type
    II wall particles on the lattice in front of the column, as many layers as the walls
    have, as high as the column and the support beyond it, placed after the walls' type II
    particles (the contour's type I stay last)."""
    tank = build_tank(case)
    geo = case.geometry
    if geo.gate == "instant":
        return tank
    dx, cst = geo.dx, constants(case, geo.dx)
    layers = math.ceil(cst.r_cut / dx - 1e-9)
    gx = geo.column_width + (np.arange(layers) + 0.5) * dx
    gy = (np.arange(math.ceil((geo.column_height + cst.r_cut) / dx - 1e-9)) + 0.5) * dx
    gate = np.array([(x, y) for x in gx for y in gy])
    at = int(np.count_nonzero(tank.kind != KIND_VIRTUAL_I))  # after the fluid and the type II walls
    ng = gate.shape[0]
    x = np.ascontiguousarray(np.vstack([tank.x[:at], gate, tank.x[at:]]))
    rho0 = case.physics.rho0

    def put(a: NDArray, value: float) -> NDArray:
        return np.concatenate([a[:at], np.full(ng, value, dtype=a.dtype), a[at:]])

    tank.x, tank.v = x, np.zeros_like(x)
    tank.rho, tank.p = put(tank.rho, rho0), put(tank.p, 0.0)
    tank.m = put(tank.m, rho0 * dx * dx)
    tank.kind = put(tank.kind, KIND_VIRTUAL_II)
    tank.gate = (at + 1, at + ng)
    return tank


def martin_moyce_shape(case: Case) -> bool:
    """Whether the column is twice as high as it is wide: the shape of Martin & Moyce's and
    Koshizuka & Oka's experiments, with which its front and height are compared."""
    geo = case.geometry
    return abs(geo.column_height / geo.column_width - 2.0) < 0.01


class DamBreakRun(TankRun):
    """A dam break's run: a tank's, with the gate's law for the loop and the depth front
    recorded beside the tip front."""

    def __init__(self, case: Case) -> None:
        super().__init__(case)
        a, dx = case.geometry.column_width, self.tank.dx
        self.h_star = max(case.output.front_depth * a, dx)

    def gate_settings(self) -> dict[str, Any]:
        if self.tank.gate == (0, 0):
            return {}
        law, _, _, _ = gate_scales(self.case)
        return {"gate": self.tank.gate, "gate_law": law}

    def gate_constants(self) -> dict[str, Any]:
        if self.tank.gate == (0, 0):
            return {}
        _, length, time, speed = gate_scales(self.case)
        # lifted this high, the gate is above the tank's walls and the support beyond them
        return {"gate_scale": (length, time, speed),
                "gate_top": self.case.geometry.tank_height + self.cst.r_cut}

    def history_row(self) -> dict[str, float]:
        row = super().history_row()
        tank, nf = self.tank, self.tank.n_fluid
        volume = np.divide(tank.m[:nf], tank.rho[:nf], out=np.zeros(nf),
                           where=tank.rho[:nf] > 0.0)  # (a hostile state: no volume at rho 0)
        grid, depth = water_depth(tank.x[:nf, 0], volume,
                                  self.case.numerics.kernel, self.cst.h,
                                  self.case.geometry.tank_width, tank.dx)
        row["depth_front"] = depth_front(grid, depth, self.h_star)
        # the front as another code measures it: the largest fluid particle-centre x (no
        # half spacing, no gap rule: a drop thrown ahead counts)
        row["front_centre"] = float(tank.x[:nf, 0].max()) if nf else math.nan
        # an integral measure that converges where a front cannot: the fluid's centroid
        row["centroid_x"] = float(np.sum(tank.m[:nf] * tank.x[:nf, 0]) / np.sum(tank.m[:nf])) \
            if nf else math.nan
        return row

    def summary(self, loop_time: float, steps_run: int) -> dict[str, Any]:
        return {**super().summary(loop_time, steps_run), "front_depth_m": self.h_star,
                "gate": self.case.geometry.gate}


class DamBreak(TankProblem):
    """Section 5.3: the dam break, against the experiments' front and column height."""

    name = "dam_break"
    golden = {"dam_break": {"dx": 0.146 / 8, "t_end": 0.1},
              "dam_break_lobovsky": {"dx": 0.03, "t_end": 0.15},
              "dam_break_second_code": {"dx": 0.06, "t_end": 0.2}}
    """The bundled cases at the sizes the numbers guard runs them (scripts/golden.py)."""
    demo = (DemoRun("dam_break", "dam_break", "5.3", {}, {"dx": 0.146 / 16}),)
    """The run of the demo and the figure book (figures.make_all): the paper's Fig. 14."""
    examples = {
        "": ("pysph-edu run dam_break --set t_end=2          Sect. 5.3 to 2 s",),
        "run": ("pysph-edu run dam_break --set t_end=2 --out out/db2 --overwrite",
                "pysph-edu run dam_break --resume out/dam_break      (after Ctrl-C)"),
        "keys": ("pysph-edu keys dam_break --set dx=0.009125",),
        "explain": ("pysph-edu explain --case dam_break --json",),
        "flowchart": ("pysph-edu flowchart dam_break              -> "
                      "out/flowchart_dam_break.png",),
        "figures": ("pysph-edu figures out/dam_break             the figures of that run, "
                    "again",),
        "sweep": ("pysph-edu sweep sweeps/dam_break_resolution.toml --workers 2",),
        "export": ("pysph-edu export dam_break --to pysph dam_break_pysph.py",),
        "compare": ("pysph-edu compare dam_break --toggle av_alpha=0.1 --set t_end=0.3",),
    }
    """The lines of ``pysph-edu --help`` (``""``) and its commands' help that use it."""
    paper_figure = "Fig. 15"
    sections = DAM_BREAK_SECTIONS

    def check(self, case: Case) -> None:
        super().check(case)
        g = case.geometry
        if g.tank_width - g.column_width < 2 * g.dx:
            raise CaseError(f"{case.source}: geometry.tank_width = {g.tank_width!r}: the column "
                            "fills the tank, nothing can break; allowed tank_width > "
                            "column_width + 2 dx")
        if g.gate != "instant" and case.numerics.boundary != "type2":
            raise CaseError(f"{case.source}: geometry.gate = {g.gate!r} with numerics.boundary "
                            f"= {case.numerics.boundary!r}: the gate is made of type II wall "
                            "particles; allowed with boundary = \"type2\" (or gate = "
                            "\"instant\")")
        if g.gate != "instant" and g.tank_height < g.column_height + 2 * g.dx:
            raise CaseError(f"{case.source}: geometry.tank_height = {g.tank_height!r}: the "
                            "gate is lifted out of a tank taller than the column; allowed "
                            "tank_height >= column_height + 2 dx")

    def build(self, case: Case) -> Tank:
        """Steps 1 and 2: the tank (:func:`.tank.build_tank`) and the gate, if any."""
        return build_with_gate(case)

    def start(self, case: Case) -> DamBreakRun:
        return DamBreakRun(case)

    def reference(self, case: Case, tank: Tank, history: dict[str, NDArray]) -> dict[str, Any]:
        """Martin & Moyce's and Koshizuka & Oka's front and height for a column twice as
        high as it is wide (the tip front as the paper's figures, and the depth front's
        validation under ``depth_``... names), the energy budget, and the probes."""
        geo = case.geometry
        out: dict[str, Any] = {"particles_stuck_to_walls": stuck_to_walls(case, tank),
                               **energy_figures(history), **probe_figures(case, history)}
        if martin_moyce_shape(case):
            out.update(free_surface_figures(case, history))
        else:  # every column's histories are kept; the experiments' shape is compared
            out.update(free_surface_histories(history))
            out["reference"] = ("Lobovsky et al. (2014)" if lobovsky_shape(
                geo.column_width, geo.column_height, geo.tank_width) else "none")
        if lobovsky_shape(geo.column_width, geo.column_height, geo.tank_width):
            out.update(second_code_figures(case, history))  # beside a second code's run
        return out

    def verdict(self, case: Case, summary: dict[str, Any]) -> dict[str, Any]:
        """In Lobovsky et al.'s tank: within when P1's plateau is within 10 % of theirs (the
        bar the dam-break issue sets; their repeated runs' scatter is not in the data).
        Otherwise: within when the mean front error against Martin & Moyce, with no time
        shift, is at most what the two experiments differ by, measured the same way
        (:func:`pysph_edu.reference.experiments_disagreement`, 5.5 %). Neither experiment gave
        its gate's speed, and the shift that would absorb it is a fitted number: not used."""
        p1 = summary.get("probes", {}).get("P1", {})
        if "plateau_rel_error" in p1:
            return verdict("probes.P1.plateau_rel_error", abs(p1["plateau_rel_error"]), 0.10,
                           "the dam-break issue's bar for the plateau after the impact, mean "
                           "p* over t* in [4, 6], Lobovsky et al.'s P1 (3 mm)", "%")
        return verdict("front_error_mean", summary.get("front_error_mean"),
                       experiments_disagreement(),
                       "the two experiments' own disagreement, Koshizuka & Oka against Martin "
                       "& Moyce (mean over T in [0.5, 3]); no time shift", "%")

    def figures(self, result: Any, out: Path | None) -> list[Any]:
        """Fig. 11, Fig. 14 (the snapshots), the front and height against the experiments,
        and an animation (into a folder only)."""
        drawn = [plot_fig11(result, out and out / "fig11_initial.png"),
                 plot_fig14(result, out and out / "fig14_dam_break.png")]
        if "front" in result.history:  # every column's; the experiments for theirs
            drawn.append(plot_front_and_height(result, out and out / "front_and_height.png",
                                                   experiments=martin_moyce_shape(result.case)))
        if "energy_residual" in result.history:
            drawn.append(plot_energy_budget(result, out and out / "energy_budget.png"))
        if result.case.probes:
            drawn.append(plot_probes(result, out and out / "wall_pressure.png"))
        if out is not None:
            gif = animate(result, out / "dam_break.gif")
            if gif is not None:
                drawn.append(gif)
        return drawn

    def compare_figure(self, results: Sequence[tuple[str, Any]], path: Path | None) -> Any:
        return plot_compare_fronts(results, path)

    def report(self, summary: dict[str, Any]) -> Report:
        s = summary
        lines = self.report_lines(s)
        text = ""
        if "front_error_mean" in s:
            lines += [
                f"  surge front against Martin & Moyce, T in [0.5, 3], no time shift: mean "
                f"{100 * s['front_error_mean']:.1f} %, largest {100 * s['front_error_max']:.1f} "
                f"% (Koshizuka & Oka: mean {100 * s['front_error_mean_koshizuka_oka']:.1f} %)",
                f"  best constant shift T -> T - {s['front_best_shift_T']:.3f}: mean "
                f"{100 * s['front_error_mean_after_shift']:.1f} %, largest "
                f"{100 * s['front_error_max_after_shift']:.1f} % (Koshizuka & Oka: mean "
                f"{100 * s['front_error_mean_koshizuka_oka_after_shift']:.1f} %)"]
            text = (f"front mean {100 * s['front_error_mean']:.1f} % max "
                    f"{100 * s['front_error_max']:.1f} %")
        if "delta_T0" in s:
            lines += [
                f"  depth front (h* = {s['front_depth_m']:.4g} m): against Martin & Moyce, no "
                f"offset, mean {100 * s['unshifted_mean_error']:.1f} % (Koshizuka & Oka "
                f"{100 * s['unshifted_mean_error_koshizuka_oka']:.1f} %); offset dT0 = "
                f"{s['delta_T0']:.3f} from the marks' times, then mean "
                f"{100 * s['residual_after_offset_mean']:.1f} %; late slope dZ/dT "
                f"{s['late_slope']:.3f} (Martin & Moyce 1.38); noise {s['noise']:.4f} a",
                f"  tip front: dT0 = {s['delta_T0_tip']:.3f}, then mean "
                f"{100 * s['residual_after_offset_mean_tip']:.1f} %; late slope "
                f"{s['late_slope_tip']:.3f}"]
        lines.append(f"  release: {s.get('gate', 'instant')}")
        if "energy_residual_max_rel" in s:
            lines.append(
                f"  energy budget: residual at most {100 * s['energy_residual_max_rel']:.3f} % "
                f"of the potential energy released ({s['energy_released']:.4g} J/m); work "
                f"of the artificial viscosity {100 * s['work_artificial_viscosity_rel']:.1f} "
                f"%, Morris viscosity {100 * s['work_morris_viscosity_rel']:.1f} %, density "
                f"diffusion {100 * s['work_density_diffusion_rel']:.1f} %, walls "
                f"{100 * s['work_walls_rel']:.1f} %")
        for name, row in s.get("probes", {}).items():
            line = (f"  probe {name} ({row['from']}): impact t* = {row['impact_time']:.3f}, "
                    f"peak p* = {row['peak']:.3f}, plateau {row['plateau']:.3f}")
            if "impact_time_error" in row:
                line += (f"; Lobovsky et al.: {row['impact_time_experiment']:.3f}, "
                         f"{row['peak_experiment']:.3f}, {row['plateau_experiment']:.3f} "
                         f"(impact {row['impact_time_error']:+.3f} t*, plateau "
                         f"{100 * row['plateau_rel_error']:+.1f} %)")
            lines.append(line)
        lines.append(f"  {s['particles_stuck_to_walls']} particles alone on a wall")
        if "height_error_max" in s:
            lines.append(f"  column height against Martin & Moyce Table 6, tau <= "
                         f"{s['height_window_tau']:g}: mean {100 * s['height_error_mean']:.1f} "
                         f"%, largest {100 * s['height_error_max']:.1f} %")
            text += f", height max {100 * s['height_error_max']:.1f} %"
        lines.append(self.speed_line(s))
        return Report("Martin & Moyce" if "front_error_mean" in s or s.get("reference", "")
                      .startswith("Martin") else s.get("reference", ""), text, lines)


PROBLEM = DamBreak()
"""The dam break, as the registry (:mod:`pysph_edu.problems`) finds it."""
