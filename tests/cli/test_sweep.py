"""Sweeps: the same rows on local processes and on a Dask cluster, failures as rows, and an
interrupted sweep resumed."""

from __future__ import annotations

import csv
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pysph_edu.sweep import bundled_sweeps, load_sweep, run_sweep

FOUR = """[sweep]
name = "four"
case = "heat_plate"
x = "particles_per_side"
y = "mean_abs_error"
[set]
t_end = 0.05
[grid]
particles_per_side = [8, 12]
kernel = ["cubic_spline", "lucy_quartic"]
"""

TIMING = {"wall_time_s", "loop_time_s", "ns_per_pair_update", "folder", "git_revision"}


def _figures(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in TIMING} for r in rows]


def test_a_dask_cluster_gives_the_serial_rows_bit_for_bit(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    (tmp_path / "four.toml").write_text(FOUR)
    sweep = load_sweep(tmp_path / "four.toml")
    serial = run_sweep(sweep, tmp_path / "serial", workers=1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        spread = run_sweep(sweep, tmp_path / "dask", dask=cluster.scheduler_address)
    assert len(serial) == 4 and all(r["status"] == "ok" for r in serial)
    assert _figures(serial) == _figures(spread)  # every summary figure, bit for bit
    with (tmp_path / "dask" / "results.csv").open() as fh:
        table = list(csv.DictReader(fh))
    assert [r["label"] for r in table] == [label for label, _ in sweep.variants]
    assert {"status", "wall_time_s", "set.kernel", "mean_abs_error"} <= set(table[0])


def test_a_variant_that_fails_is_a_row_and_the_others_go_on(tmp_path: Path) -> None:
    (tmp_path / "mixed.toml").write_text("""[sweep]
case = "dam_break"
[set]
dx = 0.0365
t_end = 0.03
[[variant]]
label = "fine"
[[variant]]
label = "blows_up"
dx = 0.009125
t_end = 0.016
fixed_dt = 0.002
allow_unstable_dt = true
[[variant]]
label = "refused"
courant = 7.0
""")
    rows = run_sweep(load_sweep(tmp_path / "mixed.toml"), tmp_path / "out", workers=2)
    status = {r["label"]: r["status"] for r in rows}
    assert status == {"fine": "ok", "blows_up": "blew up", "refused": "refused"}
    messages = {r["label"]: r["message"] for r in rows}
    assert "courant" in messages["refused"] and "fluid particle" in messages["blows_up"]
    assert (tmp_path / "out" / "blows_up" / "last_good.npz").is_file()


def test_an_interrupted_sweep_keeps_its_runs_and_resumes_the_rest(tmp_path: Path) -> None:
    (tmp_path / "slow.toml").write_text("""[sweep]
name = "slow"
case = "heat_plate"
[grid]
particles_per_side = [20, 22, 24, 26, 28, 30]
""")
    out = tmp_path / "out"
    argv = [sys.executable, "-m", "pysph_edu", "sweep", str(tmp_path / "slow.toml"), "--out",
            str(out), "--workers", "1"]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not list(out.glob("*/row.json")):
        assert time.time() < deadline and proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "--resume" in err and "Traceback" not in err
    finished = {p.parent.name for p in out.glob("*/row.json")}
    assert 1 <= len(finished) < 6
    again = subprocess.run(argv + ["--resume"], capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert f"{len(finished)} of 6 runs already finished" in again.stderr
    with (out / "results.csv").open() as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == 6 and all(r["status"] == "ok" for r in table)


def test_the_bundled_sweeps_read() -> None:
    assert {"convergence", "boundaries", "dam_break_resolution"} <= set(bundled_sweeps())
    assert len(load_sweep("convergence").variants) == 25
    assert [label for label, _ in load_sweep("boundaries").variants][0] == "paper_type_I"
