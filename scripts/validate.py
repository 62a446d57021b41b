"""Every full-resolution validation, one after the other: each script of this folder that
declares ``VALIDATIONS`` (its runs: a folder name under ``--out`` and the script's arguments),
so that a new problem's script is in `make validate` with nothing else changed.

    python scripts/validate.py [--out out]

Each run prints its own figures and checks; a FAIL in any of them (its exit status) makes
this one's exit status 1, after all have run, and the last lines say which.
"""

from __future__ import annotations

import argparse
import ast
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def declared(path: Path) -> list[tuple[str, list[str]]]:
    """A script's ``VALIDATIONS = [(folder, [args...]), ...]``, read without running it."""
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == "VALIDATIONS" for t in node.targets):
            return [(str(name), [str(a) for a in args])
                    for name, args in ast.literal_eval(node.value)]
    return []


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out", help="the folder of every run's folder")
    args = parser.parse_args(argv)
    done: list[tuple[str, int, float]] = []
    # the checks first (validate_*.py), then the studies, each in its file name's order
    for script in sorted(HERE.glob("*.py"), key=lambda p: (not p.name.startswith("validate_"),
                                                           p.name)):
        for name, extra in declared(script):
            command = [sys.executable, str(script), *extra, "--out", str(Path(args.out) / name)]
            print(f"\n== {script.name} {' '.join(extra)} -> {Path(args.out) / name}", flush=True)
            start = time.perf_counter()
            status = subprocess.run(command, check=False).returncode
            done.append((f"{script.name} {' '.join(extra)}".strip(), status,
                         time.perf_counter() - start))
    print("\n== validations")
    for what, status, seconds in done:
        print(f"  [{'PASS' if status == 0 else 'FAIL'}] {what} ({seconds / 60:.1f} min)")
    return 0 if all(status == 0 for _, status, _ in done) else 1


if __name__ == "__main__":
    sys.exit(main())
