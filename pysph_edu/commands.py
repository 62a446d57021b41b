"""The ``pysph-edu`` command's subcommands, one function each (``cmd_run``, ``cmd_demo``,
...), and what they share: the overrides, the default run folder, the signals' exits.
:mod:`pysph_edu.cli` builds the parser and calls them."""

from __future__ import annotations

import argparse
import hashlib
import json
import re
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import explain
from .case import CaseError
from .case_files import bundled_cases, case_origin, parse_override, parse_overrides, schema_rows
from .driver import run_or_stop
from .errors import (
    SIGNAL_EXIT,
    BlowUp,
    Interrupted,
    LateInterrupt,
)
from .explain import plot_flowchart
from .export import export, supported
from .figures import make_all, study_case, write_index
from .kernels import kernel_name, lattice_table
from .paths import one_line, shell_command, shown
from .plotting import plot_convergence
from .problems import BUNDLED, load_case, schema_markdown
from .progress import bar_wanted
from .report import draw_run_figures, print_summary, run_case
from .results import load
from .study import (
    boundary_jobs,
    convergence_jobs,
    format_table,
    laplacian_study,
    mean_error_falls,
    plot_laplacian_study,
    require_study,
    run_many,
    write_csv,
)
from .study import format_laplacian_table as laplacian_table
from .sweep import load_sweep, plot_sweep, run_sweep


def _overrides(pairs: Sequence[str]) -> dict[str, Any]:
    return parse_overrides(pairs)


def default_folder(name: str, overrides: Sequence[str], root: str = "out") -> Path:
    """``out/<case>`` for the case as it is; each ``--set`` variant gets its own folder,
    named after its overrides (``out/my_case--kernel=lucy_quartic--particles_per_side=90``)."""
    parts = [name]
    for pair in sorted(overrides):
        key, _, value = pair.partition("=")
        safe = "".join(c if c.isascii() and (c.isalnum() or c in "._-+") else "_"
                       for c in value.strip())
        parts.append(f"{key.strip()}={safe}")
    folder = "--".join(parts)
    if len(folder) > FOLDER_MOST:  # a long value (a description): cut, and told apart by a hash
        digest = hashlib.sha256(folder.encode("utf-8")).hexdigest()[:12]
        folder = f"{folder[:FOLDER_MOST - 14]}--{digest}"
    return Path(root) / folder


FOLDER_MOST = 120
"""The longest default folder name (a file system takes 255 bytes per name)."""


def folder_option(value: str | None, option: str) -> Path | None:
    """A folder given on the command line: None when not given, refused when empty."""
    if value is None:
        return None
    if not value.strip():
        raise CaseError(f"{option} '': an empty folder name; give a folder, or leave "
                        f"{option} out for the default")
    return Path(value)


def signal_name(err: BaseException) -> str:
    """The signal behind an interrupt (SIGINT for Python's own Ctrl-C)."""
    return signal.Signals(getattr(err, "signum", int(signal.SIGINT))).name


def signal_exit(err: BaseException) -> int:
    """The exit status of an interrupt: 128 + its signal."""
    return SIGNAL_EXIT.get(getattr(err, "signum", int(signal.SIGINT)), 130)


def blew_up(err: BlowUp, out: Path | None) -> int:
    where = out / "last_good.npz" if out is not None else None
    kept = f"; the last good state is in {where}" if where is not None and where.is_file() \
        else "; no state was kept"
    print(f"pysph-edu: the run blew up: {one_line(err)}{kept}", file=sys.stderr)
    return 4


def cmd_run(args: argparse.Namespace) -> int:
    case = load_case(args.case, _overrides(args.set))
    out = folder_option(args.resume, "--resume") or folder_option(args.out, "--out") or \
        default_folder(case.name, args.set)
    progress = (not args.no_progress and bar_wanted()) or args.progress
    print(f"pysph-edu: {'resuming' if args.resume else 'running'} {case.name} "
          f"({case_origin(case)}) into {shown(out)}/", flush=True)
    written: list[Path] = []
    complete = (f"the run itself is complete in {shown(out)}/; its figures are drawn with: "
                f"{shell_command('pysph-edu', 'figures', out)}")
    try:
        result = run_case(case, out, progress, resume=bool(args.resume),
                          overwrite=args.overwrite, checkpoint_every=args.checkpoint_every)
    except BlowUp as err:
        return blew_up(err, out)
    except LateInterrupt as err:
        print(f"interrupted ({signal_name(err)}) once the run was written: {complete}",
              file=sys.stderr)
        return signal_exit(err)
    summary = result.summary
    if not args.no_figures and summary["stopped_by"] != "interrupted":
        try:
            written = draw_run_figures(result, out)
        except KeyboardInterrupt as err:  # each figure drawn is on disk and in the manifest
            print(f"interrupted ({signal_name(err)}) while the figures were drawn: "
                  f"{complete}", file=sys.stderr)
            return signal_exit(err)
    names = ["summary.json", "final.npz"] + (["snapshots/"] if case.routines.output else [])
    names += [p.name for p in written]
    if summary["stopped_by"] == "interrupted":  # said first, with no verdict of a partial run
        again = shell_command("pysph-edu", "run", args.case,
                              *(w for s in args.set for w in ("--set", s)), "--resume", out)
        print(f"interrupted ({summary['interrupted_by']}) at t = {summary['t_end']:.6g} s, step "
              f"{summary['steps']}: the state was written to {shown(out)}/ ({', '.join(names)}); "
              f"continue with: {again}", file=sys.stderr)
        return SIGNAL_EXIT[int(getattr(signal, summary["interrupted_by"]))]
    print(f"  results in {shown(out)}/ ({', '.join(names)})")
    return 0


def cmd_list(args: argparse.Namespace) -> int:
    for name, path in bundled_cases().items():
        case = load_case(path)
        print(f"{name:<16} {case.case.description}")
    return 0


def cmd_keys(args: argparse.Namespace) -> int:
    if args.markdown:
        print(schema_markdown(), end="")
        return 0
    if args.case:  # one case: its own values beside the schema's
        case = load_case(args.case, _overrides(args.set))
        values = {f"{section}.{key}": value for section, keys in case.sections().items()
                  for key, value in keys.items()}
        print(f"== {case.name} ({case.source}, problem {case.case.problem})")
        print(f"{'key':<34} {'value':<24} {'unit':<8} {'default':<20} meaning")
        for key, _, unit, default, _, doc in schema_rows(case.problem):
            value = repr(values[key])
            mark = "" if value == default else " *"
            print(f"{key:<34} {value + mark:<24} {unit:<8} {default:<20} {doc}")
        print("(* differs from the default)")
        return 0
    cases_of: dict[str, list[str]] = {}
    for name, path in bundled_cases().items():
        cases_of.setdefault(load_case(path).case.problem, []).append(name)
    for problem in BUNDLED.values():
        print(f"== {', '.join(cases_of.get(problem.name, ['no bundled case']))} (problem "
              f"{problem.name})")
        print(f"{'key':<34} {'type':<6} {'unit':<8} {'default':<20} {'allowed':<28} meaning")
        for key, ftype, unit, default, allowed, doc in schema_rows(problem):
            print(f"{key:<34} {ftype:<6} {unit:<8} {default:<20} {allowed:<28} {doc}")
        print()
    return 0


def _explain_case(args: argparse.Namespace) -> int:
    """``explain --case NAME``: the routines the case calls, stage by stage, from its record."""
    if args.name:
        raise CaseError("explain: give a NAME or --case CASE, not both")
    rows = explain.record(load_case(args.case, _overrides(args.set)))
    if args.json:
        print(json.dumps({"routines": rows}, indent=1))
        return 0
    print(f"{'stage':<22} routine")
    for row in rows:
        print(f"{row['stage']:<22} {row['routine']}")
    return 0


def cmd_explain(args: argparse.Namespace) -> int:
    if args.case:
        return _explain_case(args)
    if args.json or args.set:
        raise CaseError("explain: --json and --set go with --case CASE")
    if args.markdown:
        print(explain.markdown(), end="")
        return 0
    if not args.name:
        rows = explain.table_rows()
        print(f"{'equation':<18} {'routine':<27} {'file:line':<32} {'from Python':<32} follows")
        for eq, name, _, where, fac, ref in rows:
            print(f"{eq:<18} {name:<27} {where:<32} {fac:<32} {ref}")
        print("\nevery equation of the paper:")
        for eq, what, who in explain.equation_rows():
            print(f"  {eq:<9} {what}\n            -> {who}")
        return 0
    if args.name.strip().lower() in ("lattice", "moments", "lattice_moments"):
        print(lattice_table())
        return 0
    if args.name.strip().lower() in ("terms", "term_table"):
        print(explain.terms_text())
        return 0
    found = explain.find(args.name)
    number = re.fullmatch(r"eq\.?\s*\(?(\d{1,6})\)?", args.name.strip().lower())
    if number and not found:
        if int(number.group(1)) not in explain.PAPER_EQUATIONS:
            raise CaseError(f"explain {args.name!r}: the paper numbers its equations 1 to "
                            f"{max(explain.PAPER_EQUATIONS)}")
        print(explain.equation_text(int(number.group(1))))
        return 0
    if not found:
        raise CaseError(f"explain {args.name!r}: no routine or equation of that name; "
                        "`pysph-edu explain` lists them all")
    print("\n\n".join(explain.describe(r) for r in found))
    return 0


def cmd_flowchart(args: argparse.Namespace) -> int:
    case = load_case(args.case, _overrides(args.set))
    out = Path(args.out) / f"flowchart_{case.name}.{args.format}"
    print(f"flowchart: {plot_flowchart(case, out)}")
    return 0


def cmd_figures(args: argparse.Namespace) -> int:
    if args.folder:
        try:
            saved = load(args.folder, case=args.case)
        except FileNotFoundError as err:
            raise CaseError(str(err)) from None
        written = saved.figures()
        print(f"{shown(args.folder)}: {', '.join(shown(p.name) for p in written)}")
        return 0
    if args.case:
        raise CaseError("figures --case CASE.toml goes with a run FOLDER: pysph-edu figures "
                        "FOLDER --case CASE.toml")
    index = make_all(Path(args.out), quick=args.quick)
    print(f"every figure, its caption and the comparison tables: {index}")
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    case = load_case(args.case, _overrides(args.set))
    run = case.problem.start(case)  # steps 1 and 2; a dt above the stability limit is refused
    run.start()  # what the first step needs: the rates at t = 0
    try:
        run.check()  # 13 on the starting state, as a run does before its first step
    except BlowUp as err:
        raise CaseError(f"{case.source}: the starting state fails step 13's checks: "
                        f"{err}") from None
    print(f"{case.source}: ok: {run.about()}")
    return 0


def _study(kind: str, case_name: str, overrides: dict[str, Any], out: Path, sizes: list[int],
           kernels: list[str], workers: int) -> list[dict[str, Any]]:
    base = load_case(case_name, overrides)
    if kind == "convergence":
        jobs = convergence_jobs(base, sizes, [kernel_name(k) for k in kernels])
    else:
        jobs = boundary_jobs(base)
    print(f"== {kind} study: {len(jobs)} runs of {base.name} on {workers} processes "
          "(a line as each one finishes)", flush=True)
    rows = run_many(jobs, workers)
    print(format_table(rows))
    csv_path = write_csv(rows, out / f"{kind}.csv")
    print(f"table: {csv_path}")
    if kind == "convergence":
        print(f"plot: {plot_convergence(rows, out / 'convergence.png')}")
        for k, falls in mean_error_falls(rows).items():
            print(f"  mean error falls at every refinement with {k}: {'yes' if falls else 'NO'}")
    return rows


def cmd_study(args: argparse.Namespace) -> int:
    out = Path(args.out) if args.out else Path("out") / "studies"
    if args.kind == "laplacian":
        print("== the Laplacian on disordered particles: Eq. (13) (brookshaw), CSPM and the "
              "consistent one, largest interior error of a quadratic and a smooth field")
        rows = laplacian_study()
        print(laplacian_table(rows))
        print(f"figure: {plot_laplacian_study(rows, out / 'laplacian.png')}")
        return 0
    if args.case is None:
        args.case = study_case(args.kind)  # the first demo case of the problem that has it
    require_study(load_case(args.case, _overrides(args.set)), args.kind,
                  f"study {args.kind} --case {args.case}")
    try:
        sizes = [int(s) for s in args.sizes.split(",")]
    except ValueError:
        raise CaseError(f"--sizes {args.sizes!r}: expected whole numbers separated by commas, "
                        "e.g. 50,60,70") from None
    kernels = args.kernels.split(",")
    _study(args.kind, args.case, _overrides(args.set), out, sizes, kernels, args.workers)
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    if args.list:
        names = [n for n, problem in BUNDLED.items() if "pysph" in getattr(problem, "exports", ())]
        print(f"pysph-edu export --to pysph: {supported(names)}")
        return 0
    if not args.case or not args.file:
        raise CaseError("export: give CASE and FILE.py (or --list)")
    case = load_case(args.case, _overrides(args.set))
    path = export(case, args.to, args.file, overwrite=args.overwrite)
    print(f"{shown(path)}: {case.name} for PySPH 1.0b2; run it with: "
          f"{shell_command('python', path)}  (or {shell_command('pysph', 'run', path)}); what "
          "differs is in its docstring")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    sweep = load_sweep(args.file)
    out = folder_option(args.out, "--out") or Path("out") / "sweeps" / sweep.name
    if args.dask is not None and not args.dask.strip():
        raise CaseError("--dask '': give the address of a Dask scheduler "
                        "(tcp://HOST:PORT), or leave --dask out to run here")
    where = f"the Dask scheduler at {args.dask}" if args.dask else \
        f"{args.workers or 'every'} local process(es)"
    print(f"== sweep {sweep.name}: {len(sweep.variants)} runs of {sweep.case} on {where}, "
          f"into {shown(out)}/ (a line as each one finishes)", flush=True)
    try:
        rows = run_sweep(sweep, out, workers=args.workers, dask=args.dask, resume=args.resume)
    except Interrupted as err:
        again = ("pysph-edu", "sweep", args.file, "--resume", *(("--out", args.out) if args.out
                                                                 else ()))
        print(f"sweep interrupted: the finished runs are in {shown(out / 'results.csv')}; "
              f"continue with {shell_command(*again)}",
              file=sys.stderr)
        return SIGNAL_EXIT.get(err.signum, 130)
    column = sweep.y or "wall_time_s"
    print(f"\n{'run':<44} {'status':<10} {column:>28} {'wall (s)':>9}")
    for row in rows:
        value = row.get(column, "")
        text = f"{value:.6g}" if isinstance(value, float) else str(value)
        print(f"{row['label']:<44} {row['status']:<10} {text:>28} {row['wall_time_s']:>9.2f}")
    print(f"table: {out / 'results.csv'}")
    figure = plot_sweep(sweep, rows, out / f"{sweep.name}.png")
    if figure is not None:
        print(f"figure: {figure}")
    failed = [r for r in rows if r["status"] not in ("ok",)]
    if failed:
        print(f"pysph-edu: {len(failed)} of {len(rows)} runs did not finish: see the status "
              f"column of {out / 'results.csv'}", file=sys.stderr)
        return 5
    return 0


DEMO_INTRO = (
    "What `pysph-edu demo` ran: the three problems of Section 5 of Fraga Filho (CILAMCE "
    "2016) at the case files' settings (the heat plate at 50 particles per side against its "
    "series solution; the still tanks, with Batchelor's modified pressure and with the full "
    "Tait equation, against hydrostatics at dx = 0.02 m; the dam break at a/32 against Martin "
    "& Moyce and Koshizuka & Oka), the plate again with type II walls and with CSPM, the "
    "paper's convergence study (50 to 90 particles per side, every kernel), the Laplacian on "
    "a jittered lattice, and the plate's boundary treatments side by side. Each figure has "
    "its caption below it; the comparison table, every run's summary.json and every table "
    "follow at the end.")
"""The paragraph the demo's index page opens with."""


def cmd_demo(args: argparse.Namespace) -> int:
    out = Path(args.out)
    print("== the paper's three cases, their figures and the comparison with the references")
    make_all(out, beyond=True)
    print("\n== beyond the paper: boundary treatments of the plate against the paper's setting")
    _study("boundaries", study_case("boundaries"), {}, out / "studies", [], [], args.workers)
    md, page = write_index(out, intro=DEMO_INTRO)  # again: with the study's table too
    print(f"\nevery figure, its caption, the comparison tables and every run's numbers: {md}")
    print(f"open in a browser: {page}")
    return 0


def _same_state(a: Path, b: Path) -> bool:
    """Whether two runs' final.npz hold the same arrays (histories aside)."""
    with np.load(a / "final.npz") as fa, np.load(b / "final.npz") as fb:
        return all(np.array_equal(fa[k], fb[k]) for k in fa.files if not k.startswith("history"))


def cmd_compare(args: argparse.Namespace) -> int:
    base = load_case(args.case, _overrides(args.set))
    key, value = (parse_override(args.toggle) if "=" in args.toggle else (args.toggle, None))
    if value is None:  # a switch: a routine of [routines] first, then any true/false key
        current = base.sections()
        section = "routines" if key in current["routines"] else \
            next((s for s, d in current.items() if key in d), None)
        if section is None or not isinstance(current[section][key], bool):
            raise CaseError(f"--toggle {key!r}: not a switch of {base.name}; give key=value for "
                            "other keys")
        key = key if "." in key else f"{section}.{key}"
        value = not current[section][key.split(".")[-1]]
    other = base.with_(**{key: value})
    out = Path(args.out) if args.out else \
        default_folder(f"compare_{base.name}_{key}", args.set)
    print(f"pysph-edu: comparing into {shown(out)}/", flush=True)
    results = []
    for label, case in (("as in the case file", base), (f"{key} = {value}", other)):
        print(f"== {base.name}, {label}")
        result = run_or_stop(case, out_dir=out / ("a" if not results else "b"),
                             overwrite=args.overwrite, progress=bar_wanted())
        print_summary(result.summary, result.case)
        results.append((label, result))
    if results[0][1].summary["steps"] == results[1][1].summary["steps"] and \
            _same_state(out / "a", out / "b"):
        print("the two runs end in the same state, bit for bit: the setting "
              "changes nothing this case computes")
    print(f"side by side: {base.problem.compare_figure(results, out / 'compare.png')}")
    return 0


