"""Section 5.3: a water column let go in a tank, the flowchart of Fig. 15.

The column is narrower than the tank; its surge front and its residual height
are compared with Martin & Moyce's (1952) and Koshizuka & Oka's (1996)
measurements over the windows the experiments define them on
(:func:`pysph_edu.reference.dam_break_figures`). Everything else is every
tank's (:mod:`.tank`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from numpy.typing import NDArray

from ..case import Case, CaseError
from ..plotting import (
    animate,
    plot_compare_dam_break,
    plot_dam_break_comparison,
    plot_fig11,
    plot_fig14,
)
from ..reference import dam_break_figures, experiments_disagreement
from .base import Report, verdict
from .tank import Tank, TankProblem, stuck_to_walls


class DamBreak(TankProblem):
    """Section 5.3: the dam break, against the experiments' front and column height."""

    name = "dam_break"
    paper_figure = "Fig. 15"

    def check(self, case: Case) -> None:
        super().check(case)
        g = case.geometry
        if g.tank_width - g.column_width < 2 * g.dx:
            raise CaseError(f"{case.source}: geometry.tank_width = {g.tank_width!r}: the column "
                            "fills the tank, nothing can break; allowed tank_width > "
                            "column_width + 2 dx")

    def reference(self, case: Case, tank: Tank, history: dict[str, NDArray]) -> dict[str, Any]:
        return {**dam_break_figures(case, history),
                "particles_stuck_to_walls": stuck_to_walls(case, tank)}

    def verdict(self, case: Case, summary: dict[str, Any]) -> dict[str, Any]:
        """Within when the mean front error against Martin & Moyce, with no time shift, is at
        most what the two experiments differ by, measured the same way
        (:func:`pysph_edu.reference.experiments_disagreement`, 5.5 %). Neither experiment gave
        its gate's speed, and the shift that would absorb it is a fitted number: not used."""
        return verdict("front_error_mean", summary.get("front_error_mean"),
                       experiments_disagreement(),
                       "the two experiments' own disagreement, Koshizuka & Oka against Martin "
                       "& Moyce (mean over T in [0.5, 3]); no time shift", "%")

    def figures(self, result: Any, out: Path | None) -> list[Any]:
        """Fig. 11, Fig. 14 (the snapshots), the front and height against the experiments,
        and an animation (into a folder only)."""
        drawn = [plot_fig11(result, out and out / "fig11_initial.png"),
                 plot_fig14(result, out and out / "fig14_dam_break.png"),
                 plot_dam_break_comparison(result, out and out / "front_and_height.png")]
        if out is not None:
            gif = animate(result, out / "dam_break.gif")
            if gif is not None:
                drawn.append(gif)
        return drawn

    def compare_figure(self, results: Sequence[tuple[str, Any]], path: Path | None) -> Any:
        return plot_compare_dam_break(results, path)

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
        lines.append(f"  {s['particles_stuck_to_walls']} particles alone on a wall")
        if "height_error_max" in s:
            lines.append(f"  column height against Martin & Moyce Table 6, tau <= "
                         f"{s['height_window_tau']:g}: mean {100 * s['height_error_mean']:.1f} "
                         f"%, largest {100 * s['height_error_max']:.1f} %")
            text += f", height max {100 * s['height_error_max']:.1f} %"
        lines.append(self.speed_line(s))
        return Report("Martin & Moyce", text, lines)


PROBLEM = DamBreak()
"""The dam break, as the registry (:mod:`pysph_edu.problems`) finds it."""
