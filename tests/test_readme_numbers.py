"""README's numbers are what the commands print: every figure of docs/readme_numbers.toml is
recomputed by its run, formatted as README writes it, and found in README as that text."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest

import pysph_edu

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
FIGURES = tomllib.loads((ROOT / "docs" / "readme_numbers.toml").read_text(encoding="utf-8"))[
    "figure"]


def _run_key(figure: dict) -> str:
    return f"{figure['case']} {json.dumps(figure.get('set', {}), sort_keys=True)}"


RUNS = sorted({_run_key(f) for f in FIGURES})


def test_every_quoted_figure_is_in_the_readme_as_written() -> None:
    assert len(FIGURES) >= 15
    for figure in FIGURES:
        text = figure["format"].format(*figure["quoted"])
        assert text in README, text


@pytest.mark.parametrize("run", RUNS)
def test_the_run_prints_what_the_readme_quotes(run: str, tmp_path: Path) -> None:
    case_name, settings = run.split(" ", 1)
    case = pysph_edu.load_case(case_name, json.loads(settings))
    summary = pysph_edu.run(case, out_dir=tmp_path).summary
    for figure in (f for f in FIGURES if _run_key(f) == run):
        scale = figure.get("scale", [1] * len(figure["keys"]))
        values = [summary[k] * s if s != 1 else summary[k]
                  for k, s in zip(figure["keys"], scale, strict=True)]
        quoted = figure["quoted"]
        if "rtol" in figure:  # a chaotic run: its figures within rtol of README's
            for got, said in zip(values, quoted, strict=True):
                if isinstance(said, str):
                    assert got == said, (figure["keys"], values)
                else:
                    assert abs(got - said) <= figure["rtol"] * abs(said), (figure["keys"], values)
        else:  # printed as README prints them, digit for digit
            printed = figure["format"].format(*values)
            assert printed == figure["format"].format(*quoted), (figure["keys"], values)
