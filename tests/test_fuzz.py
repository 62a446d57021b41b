"""Fuzz tests: 200 random variants of the bundled cases through the CLI, and the compiled
functions called with hostile arguments. Never a signal, a traceback or a silent blow-up."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "fuzz"))
import cli_variants  # noqa: E402

pytestmark = [pytest.mark.fuzz, pytest.mark.full]


def test_200_random_case_variants_end_well() -> None:
    report = cli_variants.fuzz(200, seed=20161106)
    print(f"fuzz: {report['runs']} runs, exit 0: {report['exit 0']}, exit 2: {report['exit 2']}, "
          f"exit 4: {report['exit 4']}")
    assert not report["wrong"], report["wrong"][:5]
    assert report["exit 0"] + report["exit 2"] + report["exit 4"] == 200
    assert min(report["exit 0"], report["exit 2"]) >= 20  # both kinds of ending are exercised


def test_the_variants_reach_every_key_and_hostile_values() -> None:
    argv = [a for v in cli_variants.variants(200, 20161106) for a in v]
    drawn = {a.split("=", 1)[0] for a in argv if "=" in a}
    keys = set(cli_variants.FLUID_KEYS) | set(cli_variants.HEAT_KEYS)
    assert len(keys - drawn) <= 3, keys - drawn  # nearly every key, drawn at random
    assert sum(a.endswith(("=nan", "=inf", "=1e308")) for a in argv) >= 10


def test_compiled_functions_called_with_hostile_arguments_never_crash() -> None:
    proc = subprocess.run([sys.executable, str(HERE / "fuzz" / "call_core.py"), "3000",
                           "20161106"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, (proc.returncode, proc.stderr[-2000:])  # a signal is < 0
    counts = dict(part.rsplit(" ", 1) for part in proc.stdout.split(": ", 1)[1].split(", "))
    assert int(counts["status"]) > 500 and int(counts["ok"]) > 100  # refusals and real calls
