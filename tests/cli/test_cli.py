"""The command line: a run writes its summary; mistakes give one line and no traceback."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path


def pysph(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pysph_edu", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def test_run_writes_summary_and_figures(tmp_path: Path) -> None:
    proc = pysph("run", "heat_plate", "--set", "particles_per_side=12", "--set", "kernel=lucy",
                 "--out", "res", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "res" / "summary.json").read_text())
    assert summary["kernel"] == "lucy_quartic" and summary["particles"] == 144
    assert (tmp_path / "res" / "fig9_heat_plate.png").stat().st_size > 10_000
    assert (tmp_path / "res" / "error_map.png").stat().st_size > 10_000
    assert "largest |T_SPH - T_series|" in proc.stdout


def test_list_and_keys(tmp_path: Path) -> None:
    proc = pysph("list", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    names = [line.split()[0] for line in proc.stdout.splitlines()]
    assert names == ["couette", "dam_break", "dam_break_lobovsky", "dam_break_second_code",
                     "elliptical_drop", "heat_plate", "oscillating_drop", "poiseuille",
                     "still_tank", "still_tank_eos", "taylor_green"]
    proc = pysph("keys", cwd=tmp_path)
    assert "numerics.dt" in proc.stdout and "m^2/s" in proc.stdout


def test_mistakes_give_one_line_and_no_traceback(tmp_path: Path) -> None:
    for args in (["run", "heat_plate", "--set", "particle_per_side=3"],
                 ["run", "heat_plate", "--set", "dt=1"],
                 ["run", "heat_plate", "--set", "dt=0.001"],
                 ["run", "no_such_case"],
                 ["run", "heat_plate", "--set", "kernel"]):
        proc = pysph(*args, "--out", "x", cwd=tmp_path)
        assert proc.returncode == 2, (args, proc.stderr)
        assert "Traceback" not in proc.stderr
        assert proc.stderr.startswith("pysph-edu: error: ")
        assert len(proc.stderr.strip().splitlines()) == 1


def test_ctrl_c_stops_between_steps_and_writes_the_state(tmp_path: Path) -> None:
    import signal
    import time

    proc = subprocess.Popen([sys.executable, "-m", "pysph_edu", "run", "heat_plate", "--set",
                             "particles_per_side=90", "--out", "res", "--no-figures"],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    snapshots = tmp_path / "res" / "snapshots"
    deadline = time.time() + 60
    while not (snapshots.exists() and len(list(snapshots.glob("step_*.npz"))) >= 2):
        assert time.time() < deadline and proc.poll() is None
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert "interrupted" in err and "Traceback" not in err
    # no verdict of a run cut short, and no "results in" before the word interrupted
    assert "verdict" not in out and "results in" not in out, out
    summary = json.loads((tmp_path / "res" / "summary.json").read_text())
    assert summary["stopped_by"] == "interrupted"
    assert 2000 <= summary["steps"] < 40000
    assert summary["t_end"] == summary["steps"] * summary["dt"]
    assert "--resume" in err
    again = pysph("run", "heat_plate", "--set", "particles_per_side=90", "--resume", "res",
                  "--no-figures", cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    whole = pysph("run", "heat_plate", "--set", "particles_per_side=90", "--out", "whole",
                  "--no-figures", cwd=tmp_path)
    assert whole.returncode == 0
    import numpy as np

    a = np.load(tmp_path / "res" / "final.npz")["temperature"]
    b = np.load(tmp_path / "whole" / "final.npz")["temperature"]
    assert np.array_equal(a, b)  # resumed bit for bit
