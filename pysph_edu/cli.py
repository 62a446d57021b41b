"""The ``pysph-edu`` command: its parser, its help and its exit statuses; the subcommands
are :mod:`pysph_edu.commands`."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ._fortran import FortranError
from .case import CaseError
from .commands import (
    blew_up,
    cmd_check,
    cmd_compare,
    cmd_demo,
    cmd_explain,
    cmd_export,
    cmd_figures,
    cmd_flowchart,
    cmd_keys,
    cmd_list,
    cmd_run,
    cmd_study,
    cmd_sweep,
    signal_exit,
    signal_name,
)
from .driver import CHECKPOINT_EVERY
from .errors import (
    EXIT_CODES,
    SIGNAL_EXIT,
    BlowUp,
    Interrupted,
    RunsFailed,
    StoppedAtOnce,
)
from .output import package_version
from .paths import one_line, shown
from .problems import examples, user_problem_files
from .progress import set_quiet
from .sweep import bundled_sweeps

EXIT_TEXT = "exit status:\n" + "\n".join(f"  {code:<4} {text}" for code, text in EXIT_CODES)

def _lines(command: str, before: Sequence[str] = (), after: Sequence[str] = ()) -> str:
    """The example lines of a command's help: its own that name no case (``before``,
    ``after``) around those the bundled problems give (:func:`pysph_edu.problems.examples`),
    so that the help names no problem of its own."""
    return "\n".join(f"  {line}" for line in (*before, *examples(command), *after))


def epilog() -> str:
    """The examples and exit statuses under ``pysph-edu --help``."""
    return ("examples:\n" + _lines("", after=(
        "pysph-edu explain eq13                         the routine behind Eq. (13), with "
        "its source",)) + "\n\n" + EXIT_TEXT)


CASE_HELP = "a bundled case (pysph-edu list) or the path of a case file (.toml)"
SET_HELP = "override a case key, as KEY=VALUE (pysph-edu keys); repeat for several"


class _Intermixed(argparse.ArgumentParser):
    """A command's parser that takes its positionals and options in any order
    (``export CASE --to pysph FILE``): argparse's intermixed parsing."""

    _inner = False

    def parse_known_args(self, args: Any = None, namespace: Any = None) -> Any:
        if self._inner:  # parse_known_intermixed_args calls this twice itself
            return super().parse_known_args(args, namespace)
        self._inner = True
        try:
            return self.parse_known_intermixed_args(args, namespace)
        finally:
            self._inner = False


QUIET_HELP = ("no progress bars and no news lines on standard error (the results are still "
              "printed)")


def _sub(sub: Any, name: str, help_text: str, examples: str) -> argparse.ArgumentParser:
    p = sub.add_parser(name, help=help_text, description=help_text,
                       epilog="examples:\n" + examples + "\n\n" + EXIT_TEXT,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    # -q after the command too (pysph-edu run CASE -q), as before it; SUPPRESS keeps a -q
    # given before the command when this one is absent
    p.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                   help=QUIET_HELP)
    return p


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pysph-edu",
        description="Teaching SPH code after Fraga Filho (CILAMCE 2016): run the paper's cases "
                    "and compare them with their references.",
        epilog=epilog(), formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"pysph-edu {package_version()}",
                        help="print the version and exit")
    parser.add_argument("-q", "--quiet", action="store_true", help=QUIET_HELP)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND",
                                parser_class=_Intermixed)

    _add_run(sub)
    _add_cases(sub)
    _add_teaching(sub)
    _add_figures(sub)
    _add_studies(sub)
    return parser


def _add_run(sub: Any) -> None:
    """``pysph-edu run``."""
    p = _sub(sub, "run", "run a case and compare it with its reference",
             _lines("run"))
    p.add_argument("case", help=CASE_HELP)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=SET_HELP)
    p.add_argument("--out", help="output folder (default: out/<case name>, and "
                   "out/<case name>--KEY=VALUE... for a --set variant)")
    p.add_argument("--overwrite", action="store_true",
                   help="a run refuses a folder that is not empty; with --overwrite the files "
                   "of the earlier run there are removed first (nothing else is)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--progress", action="store_true", help="progress bar even when not a terminal")
    p.add_argument("--no-figures", action="store_true", help="write no PNG figures")
    p.add_argument("--resume", metavar="DIR",
                   help="continue an interrupted run from DIR/checkpoint.npz (same CASE and --set)")
    p.add_argument("--checkpoint-every", type=float, default=CHECKPOINT_EVERY, metavar="SECONDS",
                   help=f"write DIR/checkpoint.npz every SECONDS of wall time (default "
                   f"{CHECKPOINT_EVERY:g}; 0: only when interrupted), so that a run killed "
                   "or lost to a crash continues with --resume DIR")
    p.set_defaults(func=cmd_run)



def _add_cases(sub: Any) -> None:
    """``pysph-edu list`` and ``keys``: the cases and their keys."""
    p = _sub(sub, "list", "list the bundled cases", _lines("list", ("pysph-edu list",)))
    p.set_defaults(func=cmd_list)

    p = _sub(sub, "keys", "every case key with its type, unit, default and meaning",
             _lines("keys", ("pysph-edu keys",),
                    ("pysph-edu keys --markdown > docs/case_keys.md",)))
    p.add_argument("case", nargs="?", help="a case: its values beside the defaults")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="with CASE: " + SET_HELP)
    p.add_argument("--markdown", action="store_true", help="as docs/case_keys.md")
    p.set_defaults(func=cmd_keys)



def _add_teaching(sub: Any) -> None:
    """``pysph-edu explain`` and ``flowchart``: the equations, the routines, Fig. 8."""
    p = _sub(sub, "explain", "a paper equation, a routine or a stage: formula, Fortran, cases",
             _lines("explain", ("pysph-edu explain", "pysph-edu explain eq13",
                                "pysph-edu explain tait", "pysph-edu explain neighbour_search",
                                "pysph-edu explain lattice", "pysph-edu explain terms")))
    p.add_argument("name", nargs="?", help="eq13, tait, cubic_spline, grid_search, a stage of "
                   "Fig. 8 (neighbour_search, ...); lattice: the moments of every kernel on the "
                   "lattice, by h; terms: the fluid's terms (sph_terms' table)")
    p.add_argument("--markdown", action="store_true", help="the table as docs/equations.md")
    p.add_argument("--case", help="a case: the routines its run calls, stage by stage (read "
                   "from the record of a short run of it: summary.json's routines_called)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="with --case: " + SET_HELP)
    p.add_argument("--json", action="store_true", help="with --case: as JSON, "
                   '{"routines": [...]}')
    p.set_defaults(func=cmd_explain)

    p = _sub(sub, "flowchart", "Fig. 8 with the routines a case switches on",
             _lines("flowchart"))
    p.add_argument("case", help=CASE_HELP)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=SET_HELP)
    p.add_argument("--out", default="out", help="output folder (default out/); the file is "
                   "flowchart_<case>.<format>")
    p.add_argument("--format", choices=("png", "svg"), default="png",
                   help="picture format (default png)")
    p.set_defaults(func=cmd_flowchart)



def _add_figures(sub: Any) -> None:
    """``pysph-edu figures`` and ``check``."""
    p = _sub(sub, "figures", "redraw a run's figures from its folder, or every figure of the "
             "paper with an index page",
             _lines("figures", after=("pysph-edu figures",
                                      "pysph-edu figures --quick --out out/quick")))
    p.add_argument("folder", nargs="?", help="a run folder (with summary.json): its figures "
                   "are drawn again from the files there alone")
    p.add_argument("--out", default="out/figures", help="output folder (default out/figures; "
                   "with FOLDER, the folder itself)")
    p.add_argument("--quick", action="store_true", help="the cases at reduced size")
    p.add_argument("--case", metavar="CASE.toml", help="with FOLDER: the case file of a run "
                   "whose problem is a Python file (file.py:Class), named again; a run folder "
                   "alone never makes pysph-edu import code")
    p.set_defaults(func=cmd_figures)

    p = _sub(sub, "check", "validate a case and its derived numbers without running it",
             _lines("check", after=("pysph-edu check my_case.toml",)))
    p.add_argument("case", help=CASE_HELP)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=SET_HELP)
    p.set_defaults(func=cmd_check)



def _add_studies(sub: Any) -> None:
    """``pysph-edu sweep``, ``study``, ``compare`` and ``demo``."""
    p = _sub(sub, "sweep", "run every variant of a sweep file, on local processes or on Dask",
             _lines("sweep", after=("pysph-edu sweep my_sweep.toml --dask "
                                    "tcp://127.0.0.1:8786",)))
    p.add_argument("file", help="a sweep file (.toml) or a bundled sweep: "
                   + ", ".join(bundled_sweeps()))
    p.add_argument("--workers", type=int, default=None,
                   help="local processes (default: the machine's cores)")
    p.add_argument("--dask", metavar="ADDRESS", help="the address of a running Dask "
                   "scheduler (dask scheduler; dask worker ADDRESS): the runs go to its workers")
    p.add_argument("--out", help="output folder (default out/sweeps/<sweep name>)")
    p.add_argument("--resume", action="store_true",
                   help="skip the variants whose folders hold a finished run of the same "
                   "variant (same case file, values and version); continue an interrupted "
                   "one from its checkpoint")
    p.set_defaults(func=cmd_sweep)

    p = _sub(sub, "export", "write a case as a PySPH 1.0b2 application (its MPI path)",
             _lines("export", after=("pysph-edu export --list",)))
    p.add_argument("case", nargs="?", help=CASE_HELP)
    p.add_argument("file", nargs="?", help="the Python file to write")
    p.add_argument("--to", default="pysph", choices=("pysph",), help="the research code")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=SET_HELP)
    p.add_argument("--list", action="store_true", help="what can be exported")
    p.add_argument("--overwrite", action="store_true",
                   help="replace FILE if it exists (never the case file itself)")
    p.set_defaults(func=cmd_export)

    p = _sub(sub, "study", "the convergence study or the boundary variants of the plate",
             _lines("study"))
    p.add_argument("kind", choices=("convergence", "boundaries", "laplacian"),
                   help="convergence: sizes x kernels; boundaries: type I/II with/without CSPM; "
                   "laplacian: the three Laplacians on jittered lattices, 25 to 100 per side")
    p.add_argument("--case", default=None,
                   help="a case of a problem that has the study (default: that problem's "
                   "first demo case, the heat plate's)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=SET_HELP)
    p.add_argument("--sizes", default="50,60,70,80,90", help="particles per side, comma-separated")
    p.add_argument("--kernels", default="lucy_quartic,cubic_spline,new_quartic,quintic_spline,"
                   "wendland_quintic", help="kernels, comma-separated")
    p.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    p.add_argument("--out", help="output folder (default: out/studies)")
    p.set_defaults(func=cmd_study)

    p = _sub(sub, "compare", "run a case twice, with one routine or key changed",
             _lines("compare"))
    p.add_argument("case", help=CASE_HELP)
    p.add_argument("--toggle", required=True, metavar="ROUTINE|KEY=VALUE",
                   help="a switch to flip (cspm, artificial_viscosity, ...) or key=value")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=SET_HELP)
    p.add_argument("--out", help="output folder (default out/compare_<case>_<key>)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace the files of an earlier comparison in that folder")
    p.set_defaults(func=cmd_compare)

    p = _sub(sub, "demo", "every case of the paper with its figures and tables",
             _lines("demo", ("pysph-edu demo", "pysph-edu demo --out out/demo --workers 2")))
    p.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    p.add_argument("--workers", type=int, default=2, help="processes for the studies (default 2)")
    p.set_defaults(func=cmd_demo)


def _in_problem_file(err: BaseException) -> str:
    """Where a problem file that a case names raised ``err`` (its file, line and function,
    the innermost place in it), or "" when the error did not come through such a file."""
    files = {str(p) for p in user_problem_files()}
    place, tb = "", err.__traceback__
    while tb is not None:
        code = tb.tb_frame.f_code
        if code.co_filename in files:
            place = f"{shown(Path(code.co_filename).name)}, line {tb.tb_lineno} (in {code.co_name})"
        tb = tb.tb_next
    return place


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: every error comes back as one line, with the exit status of its meaning
    (:data:`pysph_edu.errors.EXIT_CODES`)."""
    args = build_parser().parse_args(argv)
    set_quiet(bool(getattr(args, "quiet", False)))
    try:
        return int(args.func(args))
    except CaseError as err:
        print(f"pysph-edu: error: {one_line(err)}", file=sys.stderr)
        return 2
    except BlowUp as err:
        return blew_up(err, None)
    except RunsFailed as err:
        print(f"pysph-edu: {one_line(err)}", file=sys.stderr)
        return 5
    except Interrupted as err:
        print("pysph-edu: interrupted", file=sys.stderr)
        return SIGNAL_EXIT.get(err.signum, 130)
    except BrokenPipeError:  # the output was piped into `head` or a pager that quit
        sys.stderr.close()
        return 0
    except OSError as err:  # a folder that is not empty, cannot be made, a full disk, ...
        text = f"{err.filename}: {err.strerror}" if err.filename and err.strerror else str(err)
        print(f"pysph-edu: error: {one_line(text)}", file=sys.stderr)
        return 2
    except FortranError as err:
        print(f"pysph-edu: error: {one_line(err)}", file=sys.stderr)
        return 3
    except StoppedAtOnce as err:
        print(f"pysph-edu: stopped at once by a third signal ({signal_name(err)}): no "
              "checkpoint was written by this stop (an earlier one, if any, is kept)",
              file=sys.stderr)
        return signal_exit(err)
    except KeyboardInterrupt as err:
        print(f"pysph-edu: interrupted ({signal_name(err)})", file=sys.stderr)
        return signal_exit(err)
    except Exception as err:  # noqa: BLE001 - a bug: one line, and how to see the traceback
        if os.environ.get("PYSPH_EDU_DEBUG"):
            raise
        where = _in_problem_file(err)
        if where:  # the student's problem file raised it: its bug, said with its file and line
            print(f"pysph-edu: error in the problem file {where}: {type(err).__name__}: "
                  f"{one_line(err)} "
                  "(an error of that file, which the case names, not of pysph-edu; "
                  "PYSPH_EDU_DEBUG=1 shows the traceback)", file=sys.stderr)
            return 2
        print(f"pysph-edu: internal error (a bug of pysph-edu, please report this line): "
              f"{type(err).__name__}: {one_line(err)}; PYSPH_EDU_DEBUG=1 shows the traceback",
              file=sys.stderr)
        return 1
