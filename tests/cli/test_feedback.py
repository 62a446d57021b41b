"""Feedback on long work: a line per study run, ETA in the bar, -q silences the news."""

from __future__ import annotations

import io
import subprocess
import sys
import time

from pysph_edu import load_case
from pysph_edu.progress import Progress, clock
from pysph_edu.study import convergence_jobs, run_many


def test_the_bar_shows_elapsed_time_and_eta() -> None:
    out = io.StringIO()
    bar = Progress(1.0, stream=out, interval=0.0)
    time.sleep(0.05)
    bar.update(10, 0.25, force=True)
    line = out.getvalue()
    assert " 25.0%" in line and "elapsed, ETA" in line and "ETA -- " not in line
    assert clock(5.2) == "5 s" and clock(185) == "3:05" and clock(3723) == "1:02:03"
    assert clock(float("nan")) == "--"


def test_a_study_says_each_run_as_it_finishes(capsys) -> None:
    jobs = convergence_jobs(load_case("heat_plate", {"t_end": 0.01}), sizes=(8, 10),
                            kernels=("cubic_spline",))
    rows = run_many(jobs, workers=1)
    err = capsys.readouterr().err.splitlines()
    assert len(rows) == 2 and [r["particles_per_side"] for r in rows] == [8, 10]
    assert err[0].startswith("run 1/2 done: cubic_spline 8, 8 per side, ")
    assert err[1].startswith("run 2/2 done: cubic_spline 10, 10 per side, ")


def test_quiet_silences_the_news_but_not_the_results(tmp_path) -> None:
    def run(*flags: str, after: tuple[str, ...] = ()) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "pysph_edu", *flags, "run", "heat_plate",
                               "--set", "particles_per_side=10", "--out", str(tmp_path / "o"),
                               "--overwrite", *after], capture_output=True, text=True,
                              timeout=300)
    loud, quiet, behind = run(), run("-q"), run(after=("-q",))  # before or after the command
    assert loud.returncode == quiet.returncode == behind.returncode == 0, behind.stderr
    assert "writing the figures" in loud.stderr and quiet.stderr == "" == behind.stderr
    assert "largest |T_SPH - T_series|" in quiet.stdout and "largest |T_SPH" in behind.stdout
