"""How the core's OpenMP threads wait: a short spin, then asleep (pysph_edu/_fortran.py),
unless the user set either variable."""

from __future__ import annotations

import os
import subprocess
import sys

SHOW = ("import os, pysph_edu._fortran; "
        "print(os.environ.get('OMP_WAIT_POLICY'), os.environ.get('GOMP_SPINCOUNT'))")


def _loaded(env: dict[str, str]) -> str:
    return subprocess.run([sys.executable, "-P", "-c", SHOW], capture_output=True, text=True,
                          check=True, env=env).stdout.strip()


def _without(*names: str) -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k not in names}


def test_a_short_spin_then_asleep_by_default() -> None:
    assert _loaded(_without("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")) == "ACTIVE 20000"


def test_a_users_choice_is_kept() -> None:
    assert _loaded({**_without("GOMP_SPINCOUNT"), "OMP_WAIT_POLICY": "PASSIVE"}) == "PASSIVE None"
    assert _loaded({**_without("OMP_WAIT_POLICY"), "GOMP_SPINCOUNT": "5"}) == "None 5"
