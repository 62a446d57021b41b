"""What a run prints: its comparison with the reference, in a few lines.

Used by the command line and the figure index; it reads a run's summary only.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .case import Case
from .driver import CHECKPOINT_EVERY, run
from .problems.base import verdict_line
from .progress import say
from .results import figures as draw_figures


def print_summary(summary: dict[str, Any], case: Case) -> None:
    """The comparison of a run with its reference, in the words of the case's problem."""
    print("\n".join(case.problem.report(summary).lines))
    line = verdict_line(summary)
    if line:
        print(line)


def run_case(case: Case, out: Path, progress: bool, resume: bool = False,
             overwrite: bool = False, checkpoint_every: float = CHECKPOINT_EVERY) -> Any:
    """Run any case into ``out`` and print its comparison; the result. An interrupted run
    prints none: its figures are those of a run cut short, not a verdict."""
    result = run(case, out_dir=out, progress=progress, resume=resume, overwrite=overwrite,
                 checkpoint_every=checkpoint_every)
    if result.summary["stopped_by"] != "interrupted":
        print_summary(result.summary, case)
    return result


def draw_run_figures(result: Any, out: Path) -> list[Path]:
    """The figures of a finished run, into its folder (each in its manifest as drawn)."""
    say(f"writing the figures to {out}/ ...")
    return draw_figures(result, out)


def reference_line(summary: dict[str, Any], case: Case) -> tuple[str, str]:
    """The reference of a run and one line against it (the figure book's table)."""
    report = case.problem.report(summary)
    return report.reference, report.headline
