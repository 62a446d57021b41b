"""The command keeps numpy's BLAS to one thread unless told otherwise: its idle threads
spin and take a core from the Fortran's OpenMP threads (seen in a profile of a dam break on
two cores)."""

from __future__ import annotations

import os
import subprocess
import sys

SHOW = ("import os, pysph_edu._launch, numpy; "
        "print(os.environ['OPENBLAS_NUM_THREADS'])")


def _launched(env: dict[str, str]) -> str:
    return subprocess.run([sys.executable, "-P", "-c", SHOW], capture_output=True, text=True,
                          check=True, env=env).stdout.strip()


def test_one_blas_thread_by_default() -> None:
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    assert _launched(env) == "1"


def test_a_users_choice_is_kept() -> None:
    assert _launched({**os.environ, "OPENBLAS_NUM_THREADS": "3"}) == "3"
