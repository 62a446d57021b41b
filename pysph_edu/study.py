"""Studies over several runs: the paper's convergence table and the boundary variants."""

from __future__ import annotations

import csv
import io
import math
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._fortran import check, core
from .case import Case
from .engine import LocalEngine, run_variant
from .errors import CaseError, Interrupted, RunsFailed
from .kernels import KERNEL_IDS, support_factor
from .output import write_text
from .plotting import save_figure, subplots
from .problems import BUNDLED
from .progress import clock, deferred_interrupt, say
from .search import neighbour_lists, pair_list

CONVERGENCE_SIZES: tuple[int, ...] = (50, 60, 70, 80, 90)
"""Particles per side of the paper's study (Section 5.1)."""

BOUNDARY_VARIANTS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("paper: type I, no correction", {"boundary": "type1", "cspm": False}),
    ("type I + CSPM", {"boundary": "type1", "cspm": True}),
    ("type II mirrored", {"boundary": "type2", "cspm": False}),
    ("type II mirrored + CSPM", {"boundary": "type2", "cspm": True}),
)

COLUMNS = ("label", "kernel", "particles_per_side", "boundary", "cspm", "steps", "t_end",
           "max_abs_error", "max_abs_error_x", "max_abs_error_y", "mean_abs_error", "rms_error",
           "wall_time_s")


def require_study(case: Case, kind: str, what: str) -> None:
    """A study is one that the case's problem has (``problem.studies``); one line if not."""
    if kind not in getattr(case.problem, "studies", ()):
        having = [f"{name} (such as {problem.demo[0].case})" if getattr(problem, "demo", ())
                  else name for name, problem in BUNDLED.items()
                  if kind in getattr(problem, "studies", ())]
        raise CaseError(f"{what}: the {kind} study is not one of the {case.case.problem} "
                        f"problem's; allowed: a case of the problem {', '.join(having)}")


def _study_row(label: str, row: dict[str, Any]) -> dict[str, Any] | None:
    """A sweep row as the study's table has it (the largest error's place split in x, y);
    None for a run that a signal interrupted (the study then stops)."""
    if row["status"] == "interrupted":
        return None
    if row["status"] == "refused":
        raise CaseError(f"study run {label}: {row['message']}")
    if row["status"] != "ok":
        raise RunsFailed(f"study run {label}: {row['status']}: {row['message']}")
    x, y = row["max_abs_error_at"]
    return {"label": label, **{k: row[k] for k in COLUMNS if k in row and k != "label"},
            "max_abs_error_x": x, "max_abs_error_y": y}


def run_many(jobs: Sequence[tuple[str, Case]], workers: int = 2,
             quiet: bool = False) -> list[dict[str, Any]]:
    """Run the cases (in ``workers`` processes, the sweep's engine) and return one row of
    figures each, in the order of ``jobs``; a line on standard error as each run finishes,
    unless ``quiet``. A run refused is a :class:`CaseError`, one that failed otherwise
    :class:`RunsFailed`; a signal stops the study (:class:`Interrupted`)."""
    start = time.perf_counter()
    rows: list[dict[str, Any] | None] = [None] * len(jobs)
    count = [0]

    def done(label: str, row: dict[str, Any]) -> None:
        k = int(label)
        count[0] += 1
        rows[k] = _study_row(jobs[k][0], row)
        if rows[k] is None:
            return
        say(f"run {count[0]}/{len(jobs)} done: {jobs[k][0]}, {rows[k]['particles_per_side']} "
            f"per side, {row['wall_time_s']:.1f} s ({clock(time.perf_counter() - start)} in "
            "all)", quiet)

    if workers <= 1 or len(jobs) <= 1:
        for k, (_, case) in enumerate(jobs):
            done(str(k), run_variant(case, {}, None))
    else:
        with deferred_interrupt() as interrupted:
            LocalEngine(workers).run([(str(k), case, {}, None) for k, (_, case)
                                      in enumerate(jobs)], done, interrupted)
            if interrupted():
                raise Interrupted(interrupted())
    return [r for r in rows if r is not None]


def convergence_jobs(base: Case, sizes: Iterable[int] = CONVERGENCE_SIZES,
                     kernels: Iterable[str] = tuple(KERNEL_IDS)) -> list[tuple[str, Case]]:
    """Every resolution with every kernel, the rest of the case unchanged."""
    return [(f"{k} {n}", base.with_(particles_per_side=n, **{"numerics.kernel": k}))
            for k in kernels for n in sizes]


def boundary_jobs(base: Case) -> list[tuple[str, Case]]:
    """The paper's setting against type II virtual particles and CSPM."""
    return [(label, base.with_(**changes)) for label, changes in BOUNDARY_VARIANTS]


def write_csv(rows: Sequence[dict[str, Any]], path: str | Path) -> Path:
    """The table as CSV, one row per run."""
    path = Path(path)
    text = io.StringIO(newline="")
    writer = csv.DictWriter(text, fieldnames=COLUMNS)
    writer.writeheader()
    for r in rows:
        writer.writerow({k: r[k] for k in COLUMNS})
    write_text(path, text.getvalue())  # as every file: a fresh name, then a rename
    return path


def format_table(rows: Sequence[dict[str, Any]]) -> str:
    """The table as aligned text, as printed."""
    head = (f"{'run':<30} {'n':>4} {'steps':>6} {'t_end (s)':>9} {'max |dT|':>9} "
            f"{'at (x, y)':>14} {'mean |dT|':>9} {'rms':>8} {'wall (s)':>8}")
    lines = [head, "-" * len(head)]
    for r in rows:
        at = f"({r['max_abs_error_x']:.3f},{r['max_abs_error_y']:.3f})"
        lines.append(f"{r['label']:<30} {r['particles_per_side']:>4} {r['steps']:>6} "
                     f"{r['t_end']:>9.4f} {r['max_abs_error']:>9.4f} {at:>14} "
                     f"{r['mean_abs_error']:>9.4f} {r['rms_error']:>8.4f} {r['wall_time_s']:>8.2f}")
    return "\n".join(lines)


def mean_error_falls(rows: Sequence[dict[str, Any]]) -> dict[str, bool]:
    """For each kernel: does the mean error fall at every refinement?"""
    verdict = {}
    for k in dict.fromkeys(r["kernel"] for r in rows):
        sel = sorted((r for r in rows if r["kernel"] == k), key=lambda r: r["particles_per_side"])
        errs = [r["mean_abs_error"] for r in sel]
        verdict[k] = all(b < a for a, b in zip(errs, errs[1:], strict=False))
    return verdict


# ---------------------------------------------------------------- the Laplacian on disorder

LAPLACIAN_SIZES: tuple[int, ...] = (25, 50, 100)
"""Particles per side of the operator study."""

LAPLACIAN_JITTERS: tuple[float, ...] = (0.0, 0.1, 0.2)
"""How far (in dx) the particles are moved off the lattice."""

LAPLACIAN_OPERATORS: tuple[str, ...] = ("brookshaw", "cspm", "consistent")
"""Eq. (13), its CSPM correction and the second-order consistent Laplacian."""


def _fields(x: NDArray) -> dict[str, tuple[NDArray, NDArray]]:
    """The fields the study differentiates, with their exact Laplacians."""
    quadratic = x[:, 0] ** 2 + 2.0 * x[:, 1] ** 2 + x[:, 0] * x[:, 1] + x[:, 0]
    smooth = np.sin(np.pi * x[:, 0]) * np.sin(np.pi * x[:, 1])
    return {"quadratic": (quadratic, np.full(x.shape[0], 6.0)),
            "smooth": (smooth, -2.0 * np.pi**2 * smooth)}


def laplacian_errors(n: int, jitter: float, seed: int = 20161106,
                     kernel: str = "cubic_spline") -> list[dict[str, Any]]:
    """Every operator on one lattice of n x n particles (the unit square, moved by up to
    ``jitter`` dx): the largest error over the interior (three spacings from the edges, where
    the support is whole), relative to the largest exact value."""
    dx = 1.0 / n
    g = (np.arange(n) + 0.5) * dx
    xx, yy = np.meshgrid(g, g, indexing="xy")
    x = np.column_stack([xx.ravel(), yy.ravel()])
    x = np.ascontiguousarray(x + np.random.default_rng(seed).uniform(-1, 1, x.shape) * jitter * dx)
    r_cut = 2.5 * dx
    h = r_cut / support_factor(kernel)
    pi, pj = pair_list(x, r_cut, "grid")
    lists = neighbour_lists(pi, pj, x.shape[0])
    v = np.full(x.shape[0], dx * dx)
    w, f, status = core.neighbour_kernels(id=KERNEL_IDS[kernel], x=x.T, h=h, start=lists.start,
                                          neighbour=lists.neighbour)
    check("neighbour_kernels", status)
    weights = {}
    weights["brookshaw"], status = core.laplacian_weights(v=v, start=lists.start,
                                                          neighbour=lists.neighbour, f=f)
    check("laplacian_weights", status)
    weights["cspm"], status = core.cspm_laplacian_weights(
        x=x.T, v=v, start=lists.start, neighbour=lists.neighbour, f=f, c=weights["brookshaw"])
    check("cspm_laplacian_weights", status)
    weights["consistent"], status = core.consistent_laplacian_weights(
        x=x.T, v=v, h=h, start=lists.start, neighbour=lists.neighbour, w=w)
    check("consistent_laplacian_weights", status)
    inside = np.all((x > 3 * dx) & (x < 1 - 3 * dx), axis=1)
    rows = []
    for name, (field, exact) in _fields(x).items():
        for op in LAPLACIAN_OPERATORS:
            lap, status = core.laplacian(a_field=field, start=lists.start,
                                         neighbour=lists.neighbour, c=weights[op])
            check("laplacian", status)
            err = np.abs(lap - exact)[inside].max() / np.abs(exact[inside]).max()
            rows.append({"operator": op, "field": name, "n": n, "jitter": jitter,
                         "error": float(err)})
    return rows


def laplacian_study(sizes: Sequence[int] = LAPLACIAN_SIZES,
                    jitters: Sequence[float] = LAPLACIAN_JITTERS) -> list[dict[str, Any]]:
    """Every operator, field, jitter and size, with the observed order from the size before."""
    rows = [r for jit in jitters for n in sizes for r in laplacian_errors(n, jit)]
    for r in rows:
        before = [q for q in rows if q["operator"] == r["operator"] and q["field"] == r["field"]
                  and q["jitter"] == r["jitter"] and q["n"] < r["n"]]
        r["order"] = float("nan")
        if before and r["error"] > 1e-10:  # below that it is round-off: no order to see
            q = max(before, key=lambda q: q["n"])
            r["order"] = math.log(q["error"] / r["error"]) / math.log(r["n"] / q["n"])
    return rows


def format_laplacian_table(rows: Sequence[dict[str, Any]]) -> str:
    """The operator study as printed: error and observed order, per field and jitter."""
    lines = [f"{'field':<10} {'jitter':>6} {'n':>4} " + "".join(
        f"{op + ' error':>18} {'order':>6}" for op in LAPLACIAN_OPERATORS),
        "-" * 90]
    keys = sorted({(r["field"], r["jitter"], r["n"]) for r in rows},
                  key=lambda k: (k[0] != "quadratic", k[1], k[2]))
    for field, jitter, n in keys:
        cells = ""
        for op in LAPLACIAN_OPERATORS:
            r = next(q for q in rows if (q["field"], q["jitter"], q["n"], q["operator"])
                     == (field, jitter, n, op))
            order = "" if math.isnan(r["order"]) else f"{r['order']:.2f}"
            cells += f"{r['error']:>18.3e} {order:>6}"
        lines.append(f"{field:<10} {jitter:>6.2f} {n:>4} " + cells)
    return "\n".join(lines)


def plot_laplacian_study(rows: Sequence[dict[str, Any]], path: str | Path) -> Path:
    """Error against particles per side, log-log, one panel per field."""
    fig, axes = subplots(1, 2, figsize=(12, 4.6))
    styles = {"brookshaw": "o-", "cspm": "s--", "consistent": "^-"}
    for ax, field in zip(axes, ("quadratic", "smooth"), strict=True):
        for op in LAPLACIAN_OPERATORS:
            for jitter in sorted({r["jitter"] for r in rows}):
                sel = sorted((r for r in rows if (r["operator"], r["field"], r["jitter"])
                              == (op, field, jitter)), key=lambda r: r["n"])
                ax.loglog([r["n"] for r in sel], [max(r["error"], 1e-16) for r in sel],
                          styles[op], alpha=0.4 + 2 * jitter,
                          label=f"{op}, jitter {jitter:g} dx")
        ax.set_xlabel("particles per side")
        ax.set_ylabel("largest interior error / largest |lap|")
        ax.set_title(f"{field} field" + (": lap = 6" if field == "quadratic" else
                                          ": sin(pi x) sin(pi y)"), fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    axes[1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    return save_figure(fig, path)
