"""Parameter sweeps: a base case and a grid of ``--set`` values, every variant a run of its own.

A sweep is a TOML file (``sweeps/*.toml``)::

    [sweep]
    name = "convergence"
    case = "my_case.toml"               # a bundled case or a case file
    x = "particles_per_side"            # the swept quantity of the figure
    y = "mean_abs_error"                # the summary figure drawn against it
    [set]                               # overrides of every variant (optional)
    [grid]                              # the product of these lists ...
    particles_per_side = [50, 60, 70]
    kernel = ["cubic_spline", "lucy_quartic"]
    [[variant]]                         # ... and/or an explicit list
    label = "type II"
    boundary = "type2"

Each variant runs into ``OUT/<label>/`` with :func:`pysph_edu.driver.run`, on local
processes or on a Dask distributed scheduler; ``results.csv`` has one row per variant
(its values, every scalar of its summary, the wall time and its status).
"""

from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import math
import os
import time
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .case import Case, CaseError, locate
from .case_files import names_a_file, resolve_case_path
from .engine import SWEEP_MARK, VARIANT_MARK, DaskEngine, Job, LocalEngine
from .errors import Interrupted, RunFolderError, RunsFailed
from .output import package_version, write_json, write_text
from .paths import inside, safe_name, shown
from .plotting import save_figure, subplots
from .problems import load_case
from .progress import clock, deferred_interrupt, say
from .results import load

STATUS_COLUMNS = ("label", "status", "message", "wall_time_s", "folder")
"""The columns of results.csv that come before the variant's values and its summary."""

FINISHED = ("ok", "refused", "blew up")
"""Statuses that ``--resume`` keeps: a run that ended, well or not, and would end the same."""

@dataclass(frozen=True)
class Sweep:
    """A sweep file, read and checked: every variant's label and overrides."""

    name: str
    case: str
    source: str
    variants: tuple[tuple[str, dict[str, Any]], ...]
    x: str = ""
    y: str = ""
    description: str = ""
    base: dict[str, Any] = field(default_factory=dict)


def _safe(text: str) -> str:
    return "".join(c if c.isalnum() or c in "._-+=" else "_" for c in text)


def _label(values: Mapping[str, Any]) -> str:
    """A folder name from a variant's values: ``kernel=cubic_spline--particles_per_side=50``."""
    return "--".join(_safe(f"{k.split('.')[-1]}={v}") for k, v in values.items()) or "base"


def bundled_sweeps() -> dict[str, Path]:
    """The sweeps shipped with the package, by name."""
    here = Path(__file__).resolve().parent
    for folder in (here / "sweeps", here.parent / "sweeps"):
        if folder.is_dir():
            return {p.stem: p for p in sorted(folder.glob("*.toml"))}
    return {}


def _table(value: Any, where: str) -> dict[str, Any]:
    """A TOML table of the sweep file, or a one-line error that says what it is instead."""
    if not isinstance(value, dict):
        raise CaseError(f"{where} must be a table of case keys, got {value!r}")
    return dict(value)


def _read_sweep(name_or_path: str | Path) -> tuple[Path, dict[str, Any]]:
    """A sweep file named by its path (``./mine.toml``, any name ending in ``.toml``), or a
    bundled sweep by its bare name (never a file of that name in the current folder)."""
    if names_a_file(name_or_path):
        path = Path(name_or_path)
        if not path.is_file():
            raise CaseError(f"{shown(path)}: no such sweep file")
    else:
        path = bundled_sweeps().get(str(name_or_path), Path(""))
        if not path.is_file():
            raise CaseError(f"no bundled sweep named {shown(name_or_path)} (bundled: "
                            f"{', '.join(bundled_sweeps()) or 'none'}); a sweep file is named "
                            "by its path (./mine.toml)")
    try:
        return path, tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, RecursionError) as err:
        raise CaseError(f"{path}: not a sweep file: {err}") from None
    except OSError as err:
        raise CaseError(f"{path}: cannot be read: {err.strerror}") from None


MOST_VARIANTS = 1000
"""The most variants a sweep may have (the [grid] product and the [[variant]] entries): a
larger one is refused before any folder is made."""

FIXED_KEYS = ("problem", "case.problem")
"""Keys a sweep may not set: the problem is the case file's own."""


def _variants(path: Path, data: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """The [grid] product and the [[variant]] entries, each with a folder-safe label; their
    number counted (and bounded) before any of them is made."""
    variants: list[tuple[str, dict[str, Any]]] = []
    grid = _table(data.get("grid", {}), f"{path}: [grid]")
    if not all(isinstance(v, list) and v for v in grid.values()):
        raise CaseError(f"{path}: every [grid] key takes a non-empty list of values")
    entries = data.get("variant", [])
    if not isinstance(entries, list):
        raise CaseError(f"{path}: [[variant]] must be a list of tables, got {entries!r}")
    count = (math.prod(len(v) for v in grid.values()) if grid else 0) + len(entries)
    if count > MOST_VARIANTS:
        raise CaseError(f"{path}: {count:,} variants ([grid] product and [[variant]] "
                        f"entries); a sweep runs at most {MOST_VARIANTS:,}")
    keys = list(grid)
    for combo in (itertools.product(*(grid[k] for k in keys)) if grid else ()):
        values = dict(zip(keys, combo, strict=True))
        variants.append((safe_name(_label(values), f"{path}: [grid] variant label"), values))
    for k, entry in enumerate(entries):
        entry = _table(entry, f"{path}: [[variant]] {k + 1}")
        given = entry.pop("label", None)
        label = _label(entry) if given is None else given
        variants.append((safe_name(label, f"{path}: [[variant]] {k + 1} label"), entry))
    return variants


def _check_keys(path: Path, case: str, base: Mapping[str, Any],
                variants: Sequence[tuple[str, dict[str, Any]]]) -> None:
    """Refuse, before anything runs, a sweep that sets the problem, or sets one key under two
    spellings in a variant (``t_end`` and ``numerics.t_end``, in [set] and the variant or in
    one of them). A variant that gives a key of [set] under the same spelling changes it for
    that variant, and its row says the value it ran with."""
    for where, values in (("[set]", base), *((f"variant {label!r}", v) for label, v in variants)):
        fixed = [k for k in values if k in FIXED_KEYS]
        if fixed:
            raise CaseError(f"{path}: {where} sets {fixed[0]}: the problem is the case file's "
                            "own, not a key a sweep may change")
    try:
        problem = load_case(case).problem
    except CaseError:
        return  # a case that does not load: every variant is refused, each in its row
    renamed = getattr(problem, "renamed", ())
    for label, values in variants:
        seen: dict[tuple[str, str], str] = {}
        for key in {**base, **values}:
            try:
                where = locate(key, str(path), problem.sections, renamed)
            except CaseError:
                continue  # an unknown key: the variant's run refuses it, in its row
            if where in seen:
                raise CaseError(f"{path}: variant {label!r} sets {'.'.join(where)} twice "
                                f"({seen[where]} and {key}); give each key once")
            seen[where] = key


def reserved_names(name: str) -> tuple[str, ...]:
    """The files a sweep writes into its folder beside the variants' folders: no variant
    may be labelled so."""
    return ("results.csv", SWEEP_MARK, f"{name}.png")


def load_sweep(name_or_path: str | Path) -> Sweep:
    """Read a sweep file (or a bundled sweep by name) and check its names and tables."""
    path, data = _read_sweep(name_or_path)
    head = data.get("sweep")
    if not isinstance(head, dict) or not isinstance(head.get("case"), str):
        raise CaseError(f"{path}: a sweep file needs [sweep] with case = \"...\"")
    unknown = set(data) - {"sweep", "set", "grid", "variant"}
    if unknown:
        raise CaseError(f"{path}: unknown sections {sorted(unknown)}; allowed [sweep], [set], "
                        "[grid], [[variant]]")
    base = _table(data.get("set", {}), f"{path}: [set]")
    variants = _variants(path, data)
    if not variants:
        raise CaseError(f"{path}: no variant: give a [grid] or [[variant]] entries")
    labels = [label for label, _ in variants]
    if len(set(labels)) != len(labels):
        raise CaseError(f"{path}: two variants have the same label")
    name = safe_name(head.get("name", path.stem), f"{path}: [sweep] name")
    taken = [label for label in labels if label in reserved_names(name)]
    if taken:
        raise CaseError(f"{path}: a variant is labelled {taken[0]!r}, the name of a file the "
                        f"sweep writes beside the runs ({', '.join(reserved_names(name))}); "
                        "give it another label")
    _check_keys(path, head["case"], base, variants)
    return Sweep(name=name, case=head["case"], source=str(path), variants=tuple(variants),
                 x=str(head.get("x", "")), y=str(head.get("y", "")),
                 description=str(head.get("description", "")), base=base)


def fingerprint(case: str, values: Mapping[str, Any]) -> str:
    """What decides a variant's result: the case file's text, the overrides, the version.
    ``--resume`` keeps a finished row only while this is unchanged."""
    try:
        text = resolve_case_path(case).read_text(encoding="utf-8", errors="replace")
    except (CaseError, OSError):
        text = ""  # a missing case: the variant is refused, and is again if still missing
    data = json.dumps({"case": case, "text": text, "set": dict(values),
                       "version": package_version()}, sort_keys=True, default=repr)
    return hashlib.sha256(data.encode("utf-8")).hexdigest()[:16]


def _finished(folder: Path, print_: str) -> dict[str, Any] | None:
    """The row of a variant whose folder holds a finished run of the same variant."""
    try:
        row = json.loads(inside(folder, "row.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):  # no row yet, or not one this sweep wrote: run it again
        return None
    if not isinstance(row, dict) or row.get("fingerprint") != print_:
        return None  # the sweep file, the case or the version changed: run it again
    return row if row.get("status") in FINISHED else None


def _claim(out: Path, sweep: Sweep) -> None:
    """Make ``out`` this sweep's folder, or refuse it: a sweep never overwrites what it did
    not write."""
    if out.is_symlink() or (out.exists() and not out.is_dir()):
        raise RunFolderError(f"{out}: not a folder a sweep can use; give another --out")
    if out.is_dir() and any(out.iterdir()):
        try:
            mark = json.loads(inside(out, SWEEP_MARK).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            mark = None
        if not isinstance(mark, dict) or mark.get("sweep") != sweep.name:
            raise RunFolderError(f"{out}: the folder holds files that sweep {sweep.name!r} did "
                                 "not write; give another --out (a sweep never overwrites them)")
    write_json(inside(out, SWEEP_MARK), {"sweep": sweep.name, "source": sweep.source})


def _own_folder(folder: Path, sweep: Sweep, label: str, print_: str) -> str:
    """'' when ``folder`` is the variant's (new, empty, or marked by this sweep), which is
    then marked; else why not."""
    try:
        inside(folder.parent, folder.name)
    except RunFolderError as err:
        return str(err)
    if folder.exists() and not folder.is_dir():
        return f"{folder}: exists and is not a folder"
    if folder.is_dir() and any(folder.iterdir()):
        try:
            mark = json.loads((folder / VARIANT_MARK).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            mark = None
        if not isinstance(mark, dict) or mark.get("sweep") != sweep.name:
            return (f"{folder}: holds files that this sweep did not write; the variant was not "
                    "run (move them away, or give another --out)")
    write_json(folder / VARIANT_MARK, {"sweep": sweep.name, "label": label,
                                       "fingerprint": print_})
    return ""


def run_cases(jobs: Sequence[tuple[str, Case]], out: str | Path,
              workers: int = 2) -> dict[str, dict[str, Any]]:
    """Run resolved cases, each into ``out/<label>/``, on local processes (the sweeps'
    engine): each one's whole ``summary.json`` by label (a run that failed: its row, with
    ``status`` and ``message``). The validation scripts' pool."""
    out = Path(out).absolute()
    rows: dict[str, dict[str, Any]] = {}

    def done(label: str, row: dict[str, Any]) -> None:
        folder = out / label
        if row.get("status") == "ok" and (folder / "summary.json").is_file():
            rows[label] = {**json.loads((folder / "summary.json").read_text(encoding="utf-8")),
                           "status": "ok"}
        else:
            rows[label] = row
        say(f"  {label}: {row.get('status')}, {row.get('wall_time_s', 0.0):.1f} s")

    with deferred_interrupt() as interrupted:
        LocalEngine(workers).run([(label, case, {}, out / label) for label, case in jobs],
                                 done, interrupted)
        if interrupted():
            raise Interrupted(interrupted())
    return rows


def run_measured(jobs: Sequence[tuple[str, Case]], out: str | Path, workers: int = 2,
                 measure: Callable[[dict[str, Any], Any], dict[str, Any]] | None = None
                 ) -> dict[str, dict[str, Any]]:
    """:func:`run_cases` for a validation script: by label, each run's summary, passed with
    the run rebuilt from its folder (as :func:`pysph_edu.run` returned it: its histories,
    its particles) through ``measure(summary, result)`` when given; a run that blew up is
    ``{"blew_up": message}``, its neighbours go on. A run refused or failed otherwise raises
    :class:`~pysph_edu.errors.RunsFailed` naming it (the script's settings are wrong)."""
    got: dict[str, dict[str, Any]] = {}
    failed = []
    for label, row in run_cases(jobs, out, workers).items():
        if row.get("status") == "blew up":
            got[label] = {"blew_up": str(row.get("message", ""))}
        elif row.get("status") != "ok":
            failed.append(f"{label} ({row.get('status')}: {row.get('message', '')})")
        elif measure is None:
            got[label] = row
        else:
            got[label] = measure(row, load(Path(out).absolute() / label).result)
    if failed:
        raise RunsFailed(f"{len(failed)} of {len(jobs)} runs did not finish: "
                         + "; ".join(failed))
    return got


def _jobs(sweep: Sweep, out: Path, resume: bool, rows: dict[str, dict[str, Any]],
          marks: dict[str, dict[str, str]]) -> list[Job]:
    """The variants to run, each folder marked (``marks``: what the worker checks before it
    writes); the others get their rows (kept from a resumed sweep, or refused because their
    folder is not this sweep's)."""
    todo = []
    for label, values in sweep.variants:
        values = {**sweep.base, **values}
        print_ = fingerprint(sweep.case, values)
        folder = out / label
        done = _finished(folder, print_) if resume else None
        if done is not None:
            rows[label] = done
            continue
        why = _own_folder(folder, sweep, label, print_)
        if why:
            rows[label] = {"label": label, **{f"set.{k}": v for k, v in values.items()},
                           "status": "refused", "message": why, "folder": str(folder),
                           "wall_time_s": 0.0, "fingerprint": print_}
        else:
            todo.append((label, sweep.case, values, folder))
            marks[label] = {"sweep": sweep.name, "label": label, "fingerprint": print_}
    return todo


def run_sweep(sweep: Sweep, out: str | Path, workers: int | None = None,
              dask: str | None = None, resume: bool = False) -> list[dict[str, Any]]:
    """Every variant of the sweep, into ``out/<label>/``; returns the rows in the sweep's
    order and writes ``out/results.csv``. A signal (Ctrl-C) stops the running variants at
    their next step (each writes its checkpoint), writes the finished rows and raises
    :class:`Interrupted`; ``resume`` later runs only the rest."""
    out = Path(out).absolute()  # a worker of Dask may run in any folder
    _claim(out, sweep)
    rows: dict[str, dict[str, Any]] = {}
    marks: dict[str, dict[str, str]] = {}
    todo = _jobs(sweep, out, resume, rows, marks)
    kept = sum(1 for r in rows.values() if r.get("status") in FINISHED and resume)
    start, total = time.perf_counter(), len(sweep.variants)
    if resume and kept:
        say(f"{kept} of {total} runs already finished in {out}/: skipped")
    values_of = {label: values for label, _, values, _ in todo}

    def done(label: str, result: dict[str, Any]) -> None:
        row = {"label": label, **{f"set.{k}": v for k, v in values_of[label].items()},
               **result, "fingerprint": fingerprint(sweep.case, values_of[label])}
        rows[label] = row
        if row["status"] != "interrupted":  # an interrupted run is its checkpoint, not a row
            write_json(out / label / "row.json", row)  # atomic: whole, or not there
        say(f"run {len(rows)}/{total} done: {label}, {row['status']}, "
            f"{row['wall_time_s']:.1f} s ({clock(time.perf_counter() - start)} in all)")

    with deferred_interrupt() as interrupted:
        try:
            engine = DaskEngine(dask) if dask else LocalEngine(workers or os.cpu_count() or 1)
            engine.run(todo, done, interrupted, marks)
        finally:
            write_results([rows[label] for label, _ in sweep.variants if label in rows],
                          out / "results.csv")
        if interrupted():
            say(f"interrupted: the {sum(r['status'] in FINISHED for r in rows.values())} "
                f"of {total} runs finished are kept in {out}/; --resume runs the rest")
            raise Interrupted(interrupted())
    return [rows[label] for label, _ in sweep.variants]


def write_results(rows: Sequence[Mapping[str, Any]], path: Path) -> Path:
    """results.csv (atomically): the status columns, the variant's values, then every
    summary scalar."""
    columns = list(STATUS_COLUMNS)
    for row in rows:
        columns += [k for k in row if k not in columns]
    text = io.StringIO(newline="")
    writer = csv.DictWriter(text, fieldnames=columns, restval="")
    writer.writeheader()
    for row in rows:
        writer.writerow(row)
    write_text(path, text.getvalue())
    return path


def plot_sweep(sweep: Sweep, rows: Sequence[Mapping[str, Any]], path: Path) -> Path | None:
    """The swept quantity against the error figure, one line per value of the other keys."""
    if not (sweep.x and sweep.y):
        return None
    fig, ax = subplots(figsize=(6.5, 4.6))
    groups: dict[str, list[tuple[float, float]]] = {}
    for row in rows:
        x, y = row.get(f"set.{sweep.x}"), row.get(sweep.y)
        if row.get("status") != "ok" or not isinstance(x, (int, float)) or \
                not isinstance(y, (int, float)):
            continue
        rest = ", ".join(f"{k[4:]}={v}" for k, v in row.items()
                         if k.startswith("set.") and k != f"set.{sweep.x}")
        groups.setdefault(rest or sweep.name, []).append((x, y))
    for name, points in groups.items():
        points.sort()
        ax.loglog(*zip(*points, strict=True), "o-", label=name)
    ax.set_xlabel(sweep.x)
    ax.set_ylabel(sweep.y)
    ax.set_title(f"sweep {sweep.name}: {sweep.y} against {sweep.x}", fontsize=10)
    if groups:
        ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    return save_figure(fig, path)
