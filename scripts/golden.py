"""The numerics guard: every number a run writes, for the four bundled cases at test sizes.

    python scripts/golden.py --write    record them in tests/data/golden.npz
    python scripts/golden.py --check    run again and say whether they are bit for bit equal
    python scripts/golden.py --against REV   the same, against the Python of a git revision
                                              run here with this build's compiled core

A refactoring of the orchestrator must leave these untouched; ``tests/problems/test_golden.py`` runs
the same four cases and compares. When the physics changes on purpose, write the file again
and say so in the commit.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from pysph_edu import load_case, run
from pysph_edu.output import read_summary

GOLDEN = Path(__file__).resolve().parent.parent / "tests" / "data" / "golden.npz"

CASES: dict[str, dict[str, Any]] = {
    "heat_plate": {"particles_per_side": 20},
    "still_tank": {"dx": 0.05, "t_end": 0.2},
    "still_tank_eos": {"dx": 0.05, "t_end": 0.2},
    "dam_break": {"dx": 0.146 / 8, "t_end": 0.1},
}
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


def everything() -> dict[str, np.ndarray]:
    result: dict[str, np.ndarray] = {}
    for name in CASES:
        result.update(numbers(name))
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


def numbers_at(revision: str) -> dict[str, np.ndarray]:
    """:func:`everything` as the Python of a git revision computes it, on this machine and
    with this build's compiled core (the Fortran is the same): a refactoring of the Python is
    bit for bit equal to the revision before it, whatever the last bits of this CPU."""
    import glob
    import subprocess

    import pysph_edu._core as core

    root = Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "tree"
        subprocess.run(["git", "-C", str(root), "worktree", "add", "--detach", "-q", str(tree),
                        revision], check=True)
        try:
            for built in glob.glob(str(Path(core.__file__).parent / "_core*.so")) + \
                    [core.__file__]:
                shutil.copy(built, tree / "pysph_edu")
            out = Path(tmp) / "numbers.npz"
            probe = ("import sys; sys.meta_path = [f for f in sys.meta_path if 'meson' not in "
                     "type(f).__module__.lower()]; sys.path[:0] = [sys.argv[1], sys.argv[1] + "
                     "'/scripts']; import numpy, golden; numpy.savez(sys.argv[2], "
                     "**golden.everything())")
            subprocess.run([sys.executable, "-c", probe, str(tree), str(out)], check=True,
                           cwd=tmp)
            with np.load(out) as data:
                return {k: data[k] for k in data.files}
        finally:
            subprocess.run(["git", "-C", str(root), "worktree", "remove", "--force", str(tree)],
                           check=False)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--write", action="store_true", help="record the numbers")
    group.add_argument("--check", action="store_true", help="compare with the record")
    group.add_argument("--against", metavar="REV", help="compare with a git revision's Python, "
                       "run here with this build's compiled core")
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
    bad = differences(now, then)
    print(f"{len(now)} numbers and arrays against {what} ({len(then)}); bit for bit equal: "
          f"{'yes' if not bad else 'no'}")
    for key in bad[:40]:
        print(f"  differs: {key}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
