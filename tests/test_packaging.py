"""Packaging and command-line conventions: licence, one version, help everywhere."""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pysph_edu
from pysph_edu.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]


def cli(*argv: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pysph_edu", *argv], capture_output=True,
                          text=True, cwd=cwd, timeout=300)


def test_the_licence_the_metadata_claims_is_there() -> None:
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert meta["license"] == {"file": "LICENSE"}
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
    assert "License :: OSI Approved :: MIT License" in meta["classifiers"]
    assert meta["authors"] and meta["urls"]


def test_one_source_of_the_version() -> None:
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert "version" not in meta and meta["dynamic"] == ["version"]
    meson = re.search(r"version: '([^']+)'", (ROOT / "meson.build").read_text()).group(1)
    assert pysph_edu.__version__ == meson
    assert cli("--version").stdout.strip() == f"pysph-edu {meson}"


def test_every_positional_and_option_has_help_and_every_command_examples() -> None:
    parser = build_parser()
    subs = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert len(subs.choices) >= 10
    for name, sub in subs.choices.items():
        assert sub.epilog and "examples:" in sub.epilog and "exit status" in sub.epilog, name
        for action in sub._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            assert action.help, f"{name} {action.dest}"


def test_flowchart_writes_under_out(tmp_path: Path) -> None:
    done = cli("flowchart", "heat_plate", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "out" / "flowchart_heat_plate.png").is_file()
    assert not list(tmp_path.glob("*.png"))


def test_study_of_a_fluid_case_is_refused_up_front() -> None:
    done = cli("study", "boundaries", "--case", "dam_break")
    assert done.returncode == 2 and "heat_diffusion (such as heat_plate)" in done.stderr
    assert "Traceback" not in done.stderr and done.stderr.count("\n") == 1


def test_set_errors_name_the_override_not_the_case_file() -> None:
    done = cli("check", "heat_plate", "--set", "particles_per_side=0")
    assert done.returncode == 2
    assert "--set particles_per_side" in done.stderr and "heat_plate.toml" not in done.stderr


def test_make_validate_runs_every_validation_script() -> None:
    # scripts/validate.py finds the runs in each script (VALIDATIONS): a check script without
    # them would fall out of `make validate` unseen
    import importlib.util

    scripts = Path(__file__).resolve().parent.parent / "scripts"
    spec = importlib.util.spec_from_file_location("validate_all", scripts / "validate.py")
    assert spec is not None and spec.loader is not None
    validate = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(validate)
    for path in scripts.glob("validate_*.py"):
        runs = validate.declared(path)
        assert runs and all(name and isinstance(args, list) for name, args in runs), path.name
    assert [name for name, _ in validate.declared(scripts / "dam_break_study.py")] == [
        "dam_break_study", "dam_break_study_froude"]
