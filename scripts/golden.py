"""The numerics guard: every number a run writes, for every bundled case at its test size.

    python scripts/golden.py --write    record them in tests/data/golden.npz
    python scripts/golden.py --check    run again and say whether they are bit for bit equal
    python scripts/golden.py --against REV   the same, against a git revision built and run
                                              here (its own Fortran and Python)

The cases and their sizes come from the problems themselves (each bundled problem's
``golden``: its case files and the --set values that make them small), so a new problem is in
the record with nothing else changed. A refactoring must leave these numbers untouched;
``tests/problems/test_golden.py`` runs the same cases and compares. When the physics changes
on purpose, write the file again and say so in the commit.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from pysph_edu import load_case, run
from pysph_edu.output import read_summary
from pysph_edu.problems import BUNDLED

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = ROOT / "tests" / "data" / "golden.npz"


def golden_cases() -> dict[str, dict[str, Any]]:
    """Every bundled case and the --set values that make it small, from each bundled
    problem's ``golden`` (in the registry's order)."""
    cases: dict[str, dict[str, Any]] = {}
    for problem in BUNDLED.values():
        cases.update({name: dict(sizes) for name, sizes in getattr(problem, "golden", {}).items()})
    return cases


CASES: dict[str, dict[str, Any]] = golden_cases()
"""The bundled cases and the --set values that make them small."""

NOT_NUMERICS = ("wall_time_s", "loop_time_s", "particle_steps_per_s", "ns_per_pair",
                "stage_time_s", "stage_us_per_step", "ns_per_pair_update", "version",
                "git_revision", "compiler", "compiler_options", "resolved_case", "routines",
                "routines_called", "openmp_threads")
"""summary.json entries that are timings or provenance, not results."""


def _leaves(prefix: str, value: Any, into: dict[str, np.ndarray]) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            _leaves(f"{prefix}.{k}", v, into)
    elif isinstance(value, (bool, int, float)) or value is None:
        into[prefix] = np.array(np.nan if value is None else value, dtype=float)
    elif isinstance(value, list):
        into[prefix] = np.array(value, dtype=float)


def numbers(name: str) -> dict[str, np.ndarray]:
    """Every number of summary.json (timings and provenance left out) and every array of
    final.npz, for one bundled case at its test size, keyed ``case/summary.key`` and
    ``case/final.array``."""
    case = load_case(name, CASES[name])
    out: dict[str, np.ndarray] = {}
    with tempfile.TemporaryDirectory() as tmp:
        run(case, out_dir=tmp)
        summary = read_summary(tmp)
        for key, value in summary.items():
            if key not in NOT_NUMERICS:
                _leaves(f"{name}/summary.{key}", value, out)
        with np.load(Path(tmp) / "final.npz") as final:
            for key in final.files:
                out[f"{name}/final.{key}"] = final[key].copy()
    return out


def everything(missing_ok: bool = False) -> dict[str, np.ndarray]:
    """:func:`numbers` of every case; with ``missing_ok`` (an older revision, run by
    --against), a case that revision does not have is left out."""
    result: dict[str, np.ndarray] = {}
    for name in CASES:
        try:
            result.update(numbers(name))
        except Exception as err:  # noqa: BLE001 - only "no such case" is let through
            if not (missing_ok and "no case named" in str(err)):
                raise
    return result


def differences(now: dict[str, np.ndarray], then: dict[str, np.ndarray]) -> list[str]:
    """The recorded keys that are missing now or whose values are not bit for bit equal (NaN
    equals NaN); a number added since the record is not a difference."""
    bad = sorted(set(then) - set(now))
    for key in sorted(set(now) & set(then)):
        a, b = now[key], then[key]
        if a.shape != b.shape or a.tobytes() != b.tobytes():
            bad.append(key)
    return bad


_PROBE = """
import importlib.util, json, sys
import numpy
spec = importlib.util.spec_from_file_location("golden_now", sys.argv[1])
golden = importlib.util.module_from_spec(spec)
spec.loader.exec_module(golden)
golden.CASES = json.loads(sys.argv[2])
numpy.savez(sys.argv[3], **golden.everything(missing_ok=True))
"""
"""What --against runs with the revision's package first on the path: this script's own
:func:`everything`, for this checkout's cases and sizes, through the public API that every
revision has (load_case, run, read_summary)."""

_BUILD_INPUTS = ("fortran", "meson.build", "meson.options", ".f2py_f2cmap")


def _same_core(revision: str) -> bool:
    """Whether the revision's compiled core has the same sources as this checkout's."""
    return subprocess.run(["git", "-C", str(ROOT), "diff", "--quiet", revision, "--",
                           *_BUILD_INPUTS], check=False).returncode == 0


def _build_core(tree: Path, build: Path) -> list[Path]:
    """The revision's extension, built with the options of a default install (meson-python's
    release build); returns the built module's files."""
    bin_dir = str(Path(sys.executable).parent)
    env = {**os.environ, "PATH": bin_dir + os.pathsep + os.environ.get("PATH", "")}
    subprocess.run(["meson", "setup", str(build), str(tree), "--buildtype=release",
                    "-Db_ndebug=if-release"], check=True, env=env, stdout=subprocess.DEVNULL)
    subprocess.run(["ninja", "-C", str(build)], check=True, env=env, stdout=subprocess.DEVNULL)
    return sorted(build.glob("_core*.so"))


def numbers_at(revision: str) -> dict[str, np.ndarray]:
    """:func:`everything` as a git revision computes it, on this machine: the revision's
    Python with its own Fortran, built here with a default install's options (or this build's
    core, when the revision's Fortran and build files are this checkout's), for the cases and
    sizes of this checkout's registry. A refactoring is bit for bit equal to the revision
    before it, whatever the last bits of this CPU."""
    import pysph_edu._core as core

    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "tree"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q", str(tree),
                        revision], check=True)
        try:
            if _same_core(revision):
                built = [Path(p) for p in Path(core.__file__).parent.glob("_core*.so")]
                if Path(core.__file__).suffix == ".so":
                    built.append(Path(core.__file__))
            else:
                print(f"golden: building the core of {revision} (its Fortran differs)",
                      file=sys.stderr)
                built = _build_core(tree, Path(tmp) / "build")
            for path in built:
                shutil.copy(path, tree / "pysph_edu")
            out = Path(tmp) / "numbers.npz"
            probe = ("import sys; sys.meta_path = [f for f in sys.meta_path if 'meson' not in "
                     "type(f).__module__.lower()]; sys.path.insert(0, sys.argv.pop(1)); "
                     "exec(sys.argv.pop(1))")
            subprocess.run([sys.executable, "-c", probe, str(tree), _PROBE, __file__,
                            json.dumps(CASES), str(out)], check=True, cwd=tmp)
            with np.load(out) as data:
                return {k: data[k] for k in data.files}
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)],
                           check=False)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--write", action="store_true", help="record the numbers")
    group.add_argument("--check", action="store_true", help="compare with the record")
    group.add_argument("--against", metavar="REV", help="compare with a git revision, built "
                       "and run here")
    args = parser.parse_args(argv)
    now = everything()
    if args.write:
        GOLDEN.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(GOLDEN, **now)
        print(f"{len(now)} numbers and arrays recorded in {GOLDEN.name}")
        return 0
    if args.against:
        then, what = numbers_at(args.against), f"revision {args.against}"
    else:
        with np.load(GOLDEN) as data:
            then, what = {k: data[k] for k in data.files}, GOLDEN.name
    older = {key.split("/", 1)[0] for key in then}
    if args.against:  # the cases a revision did not have yet are said, not compared
        now = {k: v for k, v in now.items() if k.split("/", 1)[0] in older}
    bad = differences(now, then)
    for name in CASES:
        if name not in older:
            print(f"  {name}: not a case at {what}")
        else:
            mine = [key for key in bad if key.startswith(f"{name}/")]
            said = "yes" if not mine else f"no ({len(mine)} differ)"
            print(f"  {name}: bit for bit equal: {said}")
    print(f"{len(now)} numbers and arrays against {what} ({len(then)}); bit for bit equal: "
          f"{'yes' if not bad else 'no'}")
    for key in bad[:40]:
        print(f"  differs: {key}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
