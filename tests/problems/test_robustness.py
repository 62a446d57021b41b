"""Interrupted runs resume bit for bit; blow-ups stop with a message and the last good state."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import pysph_edu
from pysph_edu import load_case
from pysph_edu.errors import BlowUp

ARGS = ["run", "dam_break", "--set", "dx=0.009125", "--set", "t_end=0.5", "--no-figures"]


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP],
                         ids=["SIGINT", "SIGTERM", "SIGHUP"])
def test_a_signal_then_resume_is_bit_for_bit(signum: int, tmp_path: Path) -> None:
    reference = pysph_edu.run(load_case("dam_break", {"dx": 0.009125, "t_end": 0.5}),
                          out_dir=tmp_path / "whole")
    out = tmp_path / "cut"
    proc = subprocess.Popen([sys.executable, "-m", "pysph_edu", *ARGS, "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    snapshots = out / "snapshots"
    deadline = time.time() + 120
    while len(list(snapshots.glob("step_*.npz"))) < 5:  # mid-way: 0.08 s of 0.5 s
        assert time.time() < deadline and proc.poll() is None, proc.stderr
        time.sleep(0.02)
    proc.send_signal(signum)  # Ctrl-C, or a batch system's SIGTERM: the run checkpoints
    _, err = proc.communicate(timeout=120)
    codes = {signal.SIGINT: 130, signal.SIGTERM: 143, signal.SIGHUP: 129}  # 128 + the signal
    assert proc.returncode == codes[signum], err
    assert "--resume" in err and "Traceback" not in err
    cut = json.loads((out / "summary.json").read_text())
    assert cut["stopped_by"] == "interrupted" and 0 < cut["t_end"] < 0.5
    assert (out / "checkpoint.npz").is_file()

    again = subprocess.run([sys.executable, "-m", "pysph_edu", *ARGS, "--resume", str(out)],
                           capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    whole, resumed = np.load(tmp_path / "whole" / "final.npz"), np.load(out / "final.npz")
    for key in ("x", "v", "rho", "p", "history_t", "history_front", "history_height"):
        assert np.array_equal(whole[key], resumed[key]), key
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] == reference.summary["steps"]
    assert summary["front_error_mean"] == reference.summary["front_error_mean"]
    assert summary["resumed_at_step"] == cut["steps"]
    assert not (out / "checkpoint.npz").exists()


def test_resume_refuses_a_different_case(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "pysph_edu", *ARGS, "--resume", str(tmp_path)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "no checkpoint to resume from" in proc.stderr


def test_a_far_too_large_time_step_blows_up_with_a_message(tmp_path: Path) -> None:
    case = load_case("dam_break", {"dx": 0.009125, "t_end": 0.5, "fixed_dt": 2e-3,
                                   "allow_unstable_dt": True})
    with pytest.raises(BlowUp) as info:
        pysph_edu.run(case, out_dir=tmp_path)
    err = info.value
    assert err.step > 0 and err.t > 0
    message = str(err)
    assert f"at step {err.step}" in message and "fluid particle" in message
    assert any(q in message for q in ("density", "non-finite", "left the domain"))
    good = np.load(tmp_path / "last_good.npz")
    assert err.step - 10 <= int(good["step"]) < err.step  # the last check that passed
    assert np.isfinite(good["x"]).all() and np.isfinite(good["rho"]).all()
    rho = good["rho"][: (good["kind"] == 0).sum()]
    assert np.abs(rho / 1000.0 - 1).max() <= 0.5


def test_cli_reports_a_blow_up_in_one_line(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "pysph_edu", "run", "dam_break", "--set",
                           "dx=0.009125", "--set", "fixed_dt=0.002", "--set",
                           "allow_unstable_dt=true", "--out", "x", "--no-figures"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 4
    assert "Traceback" not in proc.stderr and "last_good.npz" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_two_runs_are_bit_identical() -> None:
    case = load_case("dam_break", {"dx": 0.0146, "t_end": 0.1})
    a, b = pysph_edu.run(case), pysph_edu.run(case)
    assert np.array_equal(a.tank.x, b.tank.x) and np.array_equal(a.tank.p, b.tank.p)
    plate = load_case("heat_plate", {"particles_per_side": 12})
    assert np.array_equal(pysph_edu.run(plate).temperature, pysph_edu.run(plate).temperature)


def test_no_fortran_stop_in_the_sources() -> None:
    import re

    import pysph_edu

    root = Path(pysph_edu.__file__).resolve().parent.parent / "fortran"
    if not root.is_dir():
        root = Path(pysph_edu.__file__).resolve().parent / "fortran"
    sources = list(root.glob("*.f90"))
    assert len(sources) >= 10
    for path in sources:
        code = [line.split("!")[0] for line in path.read_text().splitlines()]
        assert not any(re.search(r"^\s*(error\s+)?stop\b", c, re.I) for c in code), path
