"""The notebooks (``notebooks/*.py``, jupytext percent scripts) executed as notebooks, small
(``PYSPH_EDU_QUICK=1``), in a Jupyter kernel: no cell may raise or write to stderr (where a
warning goes). They need the extra ``pip install .[notebooks]``, which ``make setup`` installs;
with ``PYSPH_EDU_NOTEBOOKS=required`` (``make test-full`` sets it) a missing extra fails instead
of skipping."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.py"))


def _needed(module: str):
    """The module, or a skip; ``make test-full`` asks for it (PYSPH_EDU_NOTEBOOKS=required)."""
    if os.environ.get("PYSPH_EDU_NOTEBOOKS") == "required":
        return __import__(module)
    return pytest.importorskip(module)


def test_there_is_one_per_problem_and_one_on_the_toggles() -> None:
    names = [p.stem.split("_", 1)[1] for p in NOTEBOOKS]
    assert names == ["heat_plate", "still_tank", "dam_break", "toggles", "poiseuille",
                     "couette", "taylor_green", "free_surface"]
    for path in NOTEBOOKS:
        text = path.read_text(encoding="utf-8")
        assert "explain.routine_markdown(" in text, path.name  # a routine beside its equation
        assert 'os.environ.get("PYSPH_EDU_QUICK")' in text, path.name


@pytest.mark.full
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_the_notebook_runs_without_an_error_or_a_warning(path: Path, tmp_path: Path,
                                                         monkeypatch) -> None:
    jupytext = _needed("jupytext")
    nbclient = _needed("nbclient")
    monkeypatch.setenv("PYSPH_EDU_QUICK", "1")
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    notebook = jupytext.read(path)
    client = nbclient.NotebookClient(notebook, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    code = [c for c in notebook.cells if c.cell_type == "code"]
    assert len(code) >= 4
    for k, cell in enumerate(code):
        for output in cell.get("outputs", []):
            assert output["output_type"] != "error", (k, output)
            if output["output_type"] == "stream":
                assert output["name"] != "stderr", (k, output["text"][:500])
    shown = [o for c in code for o in c.get("outputs", [])
             if o["output_type"] == "display_data" and "image/png" in o.get("data", {})]
    assert shown, "the notebook shows no figure"
    markdown = [o for c in code for o in c.get("outputs", [])
                if "text/markdown" in o.get("data", {})]
    assert any("```fortran" in o["data"]["text/markdown"] for o in markdown)


def test_each_notebook_names_its_kernel_so_jupytext_can_execute_it() -> None:
    # without a kernelspec, `jupytext --to ipynb --execute` stops: "No kernel found that
    # matches the current python executable"
    for path in NOTEBOOKS:
        head = path.read_text(encoding="utf-8").split("# ---\n")
        assert head[0] == "" and "#     name: python3\n" in head[1], path.name
        assert "#     formats: py:percent\n" in head[1], path.name


@pytest.mark.full
def test_jupytext_executes_a_notebook_as_readme_says(tmp_path: Path) -> None:
    import shutil
    import subprocess
    import sys

    _needed("jupytext")
    _needed("nbconvert")
    shutil.copy(ROOT / "notebooks" / "05_poiseuille.py", tmp_path)
    done = subprocess.run([str(Path(sys.executable).parent / "jupytext"), "--to", "ipynb",
                           "--execute", "05_poiseuille.py"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=600,
                          env={**os.environ, "PYSPH_EDU_QUICK": "1", "OMP_NUM_THREADS": "1"})
    assert done.returncode == 0, done.stderr[-2000:]
    assert (tmp_path / "05_poiseuille.ipynb").stat().st_size > 10_000  # with its outputs
