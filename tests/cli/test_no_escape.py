"""Nothing escapes, nothing is injected, nothing is lost: one test for each defect a hostile
user found in sweeps, export, checkpoints and run folders (the hardening issue's items)."""

from __future__ import annotations

import ast
import base64
import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import zlib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import pysph_edu
from pysph_edu import driver, load_case
from pysph_edu.errors import EXIT_CODES

PLATE = ["--set", "particles_per_side=8", "--set", "t_end=0.02"]


def cli(*argv: str, cwd: Path | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pysph_edu", *argv], capture_output=True,
                          text=True, cwd=cwd, timeout=timeout)


def one_line(proc: subprocess.CompletedProcess, code: int) -> str:
    assert proc.returncode == code, (proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr, proc.stderr
    return proc.stderr


def started(argv: list[str], until: Any, timeout: float = 60) -> subprocess.Popen:
    """``pysph-edu ARGV`` in the background, returned once ``until()`` is true (a file it
    writes has appeared): the moment a test signals or kills it."""
    proc = subprocess.Popen([sys.executable, "-m", "pysph_edu", *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.time() + timeout
    while not until():
        assert time.time() < deadline and proc.poll() is None, proc.communicate()
        time.sleep(0.01)
    return proc


def tree(root: Path) -> dict[str, int]:
    """Every file below ``root`` with its modification time: what a command must not touch."""
    return {str(p.relative_to(root)): p.lstat().st_mtime_ns for p in root.rglob("*")
            if p.is_file() or p.is_symlink()}


def sweep_file(path: Path, body: str, name: str = "s") -> Path:
    path.write_text(f'[sweep]\nname = "{name}"\ncase = "heat_plate"\n[set]\n'
                    f"particles_per_side = 8\nt_end = 0.02\n{body}")
    return path


def rows_of(folder: Path) -> list[dict[str, str]]:
    with (folder / "results.csv").open() as fh:
        return list(csv.DictReader(fh))


# ---------------------------------------------------------------- 1. sweeps stay in their folder

@pytest.mark.parametrize("body", ['[[variant]]\nlabel = ".."\n', '[[variant]]\nlabel = "."\n',
                                  '[[variant]]\nlabel = "../x"\n',
                                  '[[variant]]\nlabel = "/tmp/x"\n',
                                  '[grid]\n"../kernel" = ["lucy"]\n'])
def test_a_variant_label_that_is_not_a_folder_name_is_refused(tmp_path: Path, body: str) -> None:
    other = tmp_path / "other_run"
    assert cli("run", "heat_plate", *PLATE, "--no-figures", "--out", str(other)).returncode == 0
    path = sweep_file(tmp_path / "s.toml", body)
    before = tree(tmp_path)
    err = one_line(cli("sweep", str(path), "--out", str(tmp_path / "sweepdir")), 2)
    assert "not a folder name" in err
    assert tree(tmp_path) == before  # nothing written, nothing removed


@pytest.mark.parametrize("name", ["../../x", "/abs/x", "..", "a/b", ""])
def test_a_sweep_name_that_is_not_a_folder_name_is_refused(tmp_path: Path, name: str) -> None:
    path = sweep_file(tmp_path / "s.toml", '[[variant]]\nlabel = "a"\n', name=name)
    before = tree(tmp_path)
    err = one_line(cli("sweep", str(path), cwd=tmp_path), 2)
    assert "[sweep] name" in err and tree(tmp_path) == before


def test_a_sweep_never_overwrites_what_it_did_not_write(tmp_path: Path) -> None:
    other = tmp_path / "mine"
    assert cli("run", "heat_plate", *PLATE, "--no-figures", "--out", str(other)).returncode == 0
    path = sweep_file(tmp_path / "s.toml", '[[variant]]\nlabel = "a"\n')
    before = tree(other)
    err = one_line(cli("sweep", str(path), "--out", str(other)), 2)  # a run's folder
    assert "did not write" in err and tree(other) == before
    out = tmp_path / "sweep"
    (out / "a").mkdir(parents=True)
    (out / "sweep.json").write_text('{"sweep": "s"}')
    (out / "a" / "summary.json").write_text("someone's file")  # a folder the sweep did not mark
    one_line(cli("sweep", str(path), "--out", str(out)), 5)
    assert (out / "a" / "summary.json").read_text() == "someone's file"
    (row,) = rows_of(out)
    assert row["status"] == "refused" and "did not write" in row["message"]


# ---------------------------------------------------------------- 2. export writes literals only

def exported(tmp_path: Path, description: str, k: int) -> tuple[subprocess.CompletedProcess,
                                                                 Path]:
    case = tmp_path / f"c{k}.toml"
    case.write_text('[case]\nname = "c"\nproblem = "dam_break"\ndescription = '
                    + json.dumps(description) + "\n")
    target = tmp_path / f"c{k}.py"
    return cli("export", str(case), str(target)), target


def shape(path: Path) -> str:
    """The exported module with every string constant blanked: its code, and nothing else."""
    module = ast.parse(path.read_text())
    for node in ast.walk(module):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            node.value = ""
    return ast.dump(module)


@pytest.mark.parametrize("description", [
    'x """ ; import os; os.system("touch PWNED") ; """', "C:\\Users\\x", 'ends with a quote"',
    "'''; raise SystemExit(3); '''", 'x """\nimport os\n"""', "a\u0000b"])
def test_export_writes_the_description_as_a_literal(tmp_path: Path, description: str) -> None:
    benign, plain = exported(tmp_path, "a dam break", 0)
    assert benign.returncode == 0, benign.stderr
    proc, path = exported(tmp_path, description, 1)
    if "\n" in description or "\u0000" in description:  # not one printable line: refused
        assert "case.description" in one_line(proc, 2) and not path.exists()
        return
    assert proc.returncode == 0, proc.stderr
    compile(path.read_text(), str(path), "exec")  # it parses
    assert shape(path) == shape(plain)  # the same code: the description added no statement
    namespace: dict = {}
    exec(compile(ast.Module(body=[s for s in ast.parse(path.read_text()).body
                                  if isinstance(s, ast.Assign)], type_ignores=[]),
                 str(path), "exec"), namespace)
    assert namespace["DESCRIPTION"] == description
    assert not (tmp_path / "PWNED").exists()


def test_export_refuses_to_overwrite_and_never_writes_over_the_case(tmp_path: Path) -> None:
    target = tmp_path / "db.py"
    target.write_text("# mine\n")
    err = one_line(cli("export", "dam_break", "--to", "pysph", str(target)), 2)
    assert "--overwrite" in err and target.read_text() == "# mine\n"
    assert cli("export", "dam_break", "--to", "pysph", str(target), "--overwrite").returncode == 0
    assert "Application" in target.read_text()
    case = tmp_path / "case.toml"
    case.write_text('[case]\nname = "c"\nproblem = "dam_break"\n')
    one_line(cli("export", str(case), str(case), "--overwrite"), 2)
    assert case.read_text().startswith("[case]")
    err = one_line(cli("export", "dam_break", "--set", "interval=1e-7", str(tmp_path / "b.py")), 2)
    assert "outputs" in err and not (tmp_path / "b.py").exists()


# ---------------------------------------------------------------- 3. the documented export runs

def test_the_documented_export_commands_run(tmp_path: Path) -> None:
    for argv in (["export", "dam_break", "--to", "pysph", "db.py"],
                 ["export", "still_tank_eos", "--set", "dx=0.005", "--to", "pysph", "tank.py"]):
        proc = cli(*argv, cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr
        compile((tmp_path / argv[-1]).read_text(), argv[-1], "exec")


# ---------------------------------------------------------------- 4. one failure is one row

def test_a_failing_member_is_a_row_and_the_sweep_says_so(tmp_path: Path) -> None:
    path = sweep_file(tmp_path / "s.toml", '[[variant]]\nlabel = "a"\n[[variant]]\nlabel = "b"\n'
                      't_top = 1.7e308\n[[variant]]\nlabel = "c"\nkernel = "lucy"\n')
    err = one_line(cli("sweep", str(path), "--out", str(tmp_path / "o"), "--workers", "2"), 5)
    assert "1 of 3 runs did not finish" in err
    assert {r["label"]: r["status"] for r in rows_of(tmp_path / "o")} == \
        {"a": "ok", "b": "refused", "c": "ok"}
    again = cli("sweep", str(path), "--out", str(tmp_path / "o"), "--resume")
    assert "3 of 3 runs already finished" in one_line(again, 5)


def test_a_killed_worker_is_a_row_and_the_others_finish(tmp_path: Path) -> None:
    path = sweep_file(tmp_path / "s.toml", "[grid]\nparticles_per_side = [8, 30, 9]\n"
                      "t_end = [0.3]\n")
    out = tmp_path / "o"
    victim = out / "particles_per_side=30--t_end=0.3" / "run.lock"
    proc = started(["sweep", str(path), "--out", str(out), "--workers", "2"], victim.is_file)
    time.sleep(0.2)
    os.kill(json.loads(victim.read_text())["pid"], signal.SIGKILL)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 5 and "Traceback" not in err, err
    rows = {r["label"]: r for r in rows_of(out)}
    killed = rows.pop("particles_per_side=30--t_end=0.3")
    assert killed["status"] == "error" and "SIGKILL" in killed["message"]
    assert {r["status"] for r in rows.values()} == {"ok"}


# ---------------------------------------------------------------- 5. Ctrl-C stops a parallel sweep

def test_ctrl_c_on_a_parallel_sweep_stops_writes_and_resumes(tmp_path: Path) -> None:
    path = sweep_file(tmp_path / "s.toml", "[grid]\nparticles_per_side = [30, 31, 32, 33, 34]\n"
                      "t_end = [0.3]\n")
    out = tmp_path / "o"
    argv = ["sweep", str(path), "--out", str(out), "--workers", "2"]
    proc = started(argv, lambda: len(list(out.glob("*/run.lock"))) >= 2)
    began = time.time()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "--resume" in err and "Traceback" not in err, err
    assert time.time() - began < 20  # the members stop at their next step
    rows = rows_of(out)
    assert {r["status"] for r in rows} <= {"ok", "interrupted"} and len(rows) <= 2
    assert not list(out.glob("*/run.lock"))  # no member is left writing
    resumed = {r["label"] for r in rows if r["status"] == "interrupted"}
    assert len(list(out.glob("*/checkpoint.npz"))) == len(resumed)
    again = cli(*argv, "--resume")
    assert again.returncode == 0, again.stderr
    rows = rows_of(out)
    assert len(rows) == 5 and {r["status"] for r in rows} == {"ok"}
    for r in rows:  # a member that was interrupted ends as an uninterrupted run would
        if r["label"] in resumed:
            fresh = pysph_edu.run(load_case("heat_plate", {
                "particles_per_side": int(r["set.particles_per_side"]), "t_end": 0.3}))
            assert float(r["mean_abs_error"]) == fresh.summary["mean_abs_error"]


# ---------------------------------------------------------------- 6. resume reruns what changed

def test_resume_reruns_a_variant_whose_sweep_file_changed(tmp_path: Path) -> None:
    path = sweep_file(tmp_path / "s.toml", '[[variant]]\nlabel = "a"\n[[variant]]\nlabel = "b"\n'
                      'kernel = "gauss"\n')
    out = tmp_path / "o"
    one_line(cli("sweep", str(path), "--out", str(out)), 5)
    path.write_text(path.read_text().replace("t_end = 0.02", "t_end = 0.03")
                    .replace('"gauss"', '"lucy"'))
    again = cli("sweep", str(path), "--out", str(out), "--resume")
    assert again.returncode == 0, again.stderr
    assert "already finished" not in again.stderr  # both reran: a new t_end, a fixed kernel
    rows = rows_of(out)
    assert {r["status"] for r in rows} == {"ok"} and {r["set.t_end"] for r in rows} == {"0.03"}


# ---------------------------------------------------------------- 7. one run per folder

def test_a_second_run_into_a_held_folder_is_refused_and_a_stale_lock_is_said(
        tmp_path: Path) -> None:
    out = tmp_path / "r"
    first = started(["run", "heat_plate", "--set", "particles_per_side=30", "--set",
                     "accuracy=false", "--set", "t_end=100", "--no-figures",
                     "--out", str(out)], (out / "run.lock").is_file)
    second = cli("run", "heat_plate", *PLATE, "--no-figures", "--out", str(out), "--overwrite")
    assert "another run" in one_line(second, 2)
    first.kill()  # kill -9: the lock stays behind
    first.communicate()
    assert (out / "run.lock").is_file()
    third = cli("run", "heat_plate", *PLATE, "--no-figures", "--out", str(out), "--overwrite")
    assert third.returncode == 0 and "stale lock" in third.stderr, third.stderr
    assert not (out / "run.lock").exists()


# ---------------------------------------------------------------- 8. no link is followed

def test_a_snapshots_link_is_refused_and_the_linked_run_kept(tmp_path: Path) -> None:
    victim = tmp_path / "victim"
    assert cli("run", "heat_plate", *PLATE, "--no-figures", "--out", str(victim)).returncode == 0
    for name in ("snapshots", "summary.json"):
        out = tmp_path / f"r_{name}"
        assert cli("run", "heat_plate", *PLATE, "--no-figures", "--out", str(out)).returncode == 0
        target = out / name
        shutil.rmtree(target) if target.is_dir() else target.unlink()
        target.symlink_to(victim / name)
        before = tree(victim)
        err = one_line(cli("run", "heat_plate", *PLATE, "--no-figures", "--out", str(out),
                           "--overwrite"), 2)
        assert "symbolic link" in err and tree(victim) == before


def test_a_manifest_that_names_files_outside_is_not_followed(tmp_path: Path) -> None:
    keep = tmp_path / "keep.txt"
    keep.write_text("mine")
    out = tmp_path / "r"
    assert cli("run", "heat_plate", *PLATE, "--no-figures", "--out", str(out)).returncode == 0
    (out / "manifest.json").write_text(json.dumps({"files": ["../keep.txt", str(keep)]}))
    assert cli("run", "heat_plate", *PLATE, "--no-figures", "--out", str(out),
               "--overwrite").returncode == 0
    assert keep.read_text() == "mine"


# ---------------------------------------------------------------- 9. one line, never a traceback

@pytest.mark.parametrize(("argv", "code", "says"), [
    (["check", "heat_plate", "--set", "t_top=1.7e308"], 2, "physics.t_top"),
    (["check", "dam_break", "--set", "gravity=1e308"], 2, "physics.gravity"),
    (["check", "dam_break", "--set", "lj_strength=1e300"], 2, "numerics.lj_strength"),
    (["study", "convergence", "--sizes", "20,24", "--kernels", "cubic_spline", "--set",
      "dt=1e-3"], 2, "stability"),
    (["explain", "eq" + "9" * 5000], 2, "explain"),
    (["run", "heat_plate", "--out", ""], 2, "--out ''"),
    (["sweep", "convergence", "--dask", ""], 2, "--dask ''"),
    (["sweep", "convergence", "--dask", "tcp://127.0.0.1:1"], 2, "no Dask scheduler"),
])
def test_inputs_that_gave_tracebacks_or_wrong_codes(argv: list[str], code: int, says: str,
                                                     tmp_path: Path) -> None:
    assert says in one_line(cli(*argv, cwd=tmp_path, timeout=120), code)


@pytest.mark.parametrize("problem", ["[1, 2]", "{ a = 1 }"])
def test_a_problem_that_is_not_a_name(tmp_path: Path, problem: str) -> None:
    case = tmp_path / "c.toml"
    case.write_text(f'[case]\nname = "c"\nproblem = {problem}\n')
    assert "case.problem" in one_line(cli("check", str(case)), 2)


@pytest.mark.parametrize("body", ["grid = 5\n", "set = 5\n", "variant = 5\n",
                                  'variant = ["ab"]\n', "[grid]\nkernel = 5\n"])
def test_malformed_sweep_files(tmp_path: Path, body: str) -> None:
    path = tmp_path / "s.toml"
    path.write_text(f'{body}[sweep]\nname = "s"\ncase = "heat_plate"\n')
    one_line(cli("sweep", str(path), "--out", str(tmp_path / "o")), 2)


def damage(folder: Path, how: str) -> None:
    if how == "bad zip":
        (folder / "final.npz").write_bytes(b"PK\x03\x04 not a zip at all")
    elif how == "missing array":
        with np.load(folder / "final.npz") as data:
            arrays = {k: data[k] for k in data.files if k != "temperature"}
        np.savez(folder / "final.npz", **arrays)
    elif how == "case a list":
        summary = json.loads((folder / "summary.json").read_text())
        summary["resolved_case"] = [1, 2]
        (folder / "summary.json").write_text(json.dumps(summary))
    else:
        (folder / "summary.json").write_text("{ not json")


@pytest.mark.parametrize("how", ["bad zip", "missing array", "case a list", "corrupt summary"])
def test_figures_of_a_damaged_folder_name_the_file(tmp_path: Path, how: str) -> None:
    out = tmp_path / "r"
    assert cli("run", "heat_plate", *PLATE, "--no-figures", "--out", str(out)).returncode == 0
    damage(out, how)
    err = one_line(cli("figures", str(out)), 2)
    assert str(out) in err and len(err.strip().splitlines()) == 1


def test_ctrl_c_during_start_up_is_one_line() -> None:
    proc = subprocess.Popen([sys.executable, "-m", "pysph_edu", "list"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    time.sleep(0.4)  # Python is up; numpy and matplotlib are loading
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    # 130, or killed by SIGINT itself (-2, which a shell reports as 130 too) when the signal
    # lands while Python itself is still starting: never a traceback
    assert "Traceback" not in err and proc.returncode in (0, 130, -2), (proc.returncode, err)


# ---------------------------------------------------------------- 10. checkpoints are checked

def checkpoint(folder: Path, edit: Any) -> list[str]:
    """An interrupted small dam break's checkpoint in ``folder``, its meta data edited; the
    command that resumes it."""
    driver.checkpoint_after(load_case("dam_break", {"dx": 0.0365, "t_end": 0.1}), folder, 10)
    with np.load(folder / "checkpoint.npz") as data:
        arrays = {k: data[k] for k in data.files}
    arrays["meta"] = np.array(json.dumps(edit(json.loads(str(arrays["meta"])))))
    np.savez(folder / "checkpoint.npz", **arrays)
    return ["run", "dam_break", "--set", "dx=0.0365", "--set", "t_end=0.1", "--no-figures",
            "--resume", str(folder)]


def scal(**changes: Any) -> Any:
    return lambda m: {**m, "scalars": {**m["scalars"], **changes}}


@pytest.mark.parametrize("edit", [
    lambda m: [], lambda m: {**m, "scalars": []}, scal(t="abc"), scal(t=-1e9),
    scal(next_output=-1e9), scal(step=-5), scal(dt_limits={"0": "x"}), scal(case=1),
    lambda m: {k: v for k, v in m.items() if k != "frame_times"},
    lambda m: {**m, "output_times": [5.0]}, lambda m: {**m, "checks": "many"}])
def test_an_edited_checkpoint_is_refused_in_one_line(tmp_path: Path, edit: Any) -> None:
    err = one_line(cli(*checkpoint(tmp_path, edit)), 2)
    assert "checkpoint" in err and len(err.strip().splitlines()) == 1


def test_an_unedited_checkpoint_resumes(tmp_path: Path) -> None:
    assert cli(*checkpoint(tmp_path, lambda m: m)).returncode == 0


# ---------------------------------------------------------------- 11. step 0 is bad input

def test_a_starting_state_that_fails_the_checks_is_bad_input(tmp_path: Path) -> None:
    out = tmp_path / "r"
    err = one_line(cli("run", "dam_break", "--set", "dx=0.0365", "--set", "t_end=0.1", "--set",
                       "max_density_deviation=0.0000001", "--no-figures", "--out", str(out)), 2)
    assert "starting state" in err and "last_good" not in err
    assert not (out / "last_good.npz").exists()


def test_every_message_that_names_last_good_names_a_file_that_exists(tmp_path: Path) -> None:
    out = tmp_path / "r"
    err = one_line(cli("run", "dam_break", "--set", "dx=0.009125", "--set", "fixed_dt=0.002",
                       "--set", "allow_unstable_dt=true", "--set", "t_end=0.016",
                       "--no-figures", "--out", str(out)), 4)
    assert "last_good.npz" in err and (out / "last_good.npz").is_file()


# ---------------------------------------------------------------- 12. exit codes

@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 143), (signal.SIGHUP, 129),
                                           (signal.SIGINT, 130)])
def test_each_signal_has_its_exit_code(tmp_path: Path, sig: int, code: int) -> None:
    out = tmp_path / "r"
    proc = started(["run", "heat_plate", "--set", "particles_per_side=50", "--no-figures",
                    "--out", str(out)], (out / "snapshots").is_dir)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code and "Traceback" not in err, err
    assert (out / "checkpoint.npz").is_file()
    assert json.loads((out / "summary.json").read_text())["interrupted_by"] == \
        signal.Signals(sig).name


def test_ctrl_c_while_figures_are_drawn_says_the_run_is_complete(tmp_path: Path, monkeypatch,
                                                                 capsys) -> None:
    from pysph_edu import cli as command
    from pysph_edu.problems import heat_plate

    def interrupted(result: Any, path: Any) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(heat_plate, "plot_error_map", interrupted)
    code = command.main(["run", "heat_plate", "--set", "particles_per_side=8", "--out",
                         str(tmp_path)])
    assert code == 130
    assert "the run itself is complete" in capsys.readouterr().err
    listed = json.loads((tmp_path / "manifest.json").read_text())["files"]
    assert "fig9_heat_plate.png" in listed and "summary.json" in listed
    monkeypatch.undo()
    assert command.main(["figures", str(tmp_path)]) == 0


def test_the_exit_code_table_is_the_one_in_readme_and_help() -> None:
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    helptext = " ".join(cli("--help").stdout.split())
    for code, text in EXIT_CODES:
        assert f"| {code} | {text} |" in readme, code
        assert " ".join(f"{code} {text}".split()) in helptext, code


# ---------------------------------------------------------------- 13. bounded figure inputs

def test_hundreds_of_figure_times_are_refused() -> None:
    times = "[" + ", ".join(str(0.001 * k) for k in range(700)) + "]"
    err = one_line(cli("check", "dam_break", "--set", f"figure_times={times}"), 2)
    assert "at most 16" in err


# ---------------------------------------------------------------- 14. the minor ones

def test_truncated_and_bomb_vtu_files_are_refused(tmp_path: Path) -> None:
    out = tmp_path / "r"
    assert cli("run", "heat_plate", *PLATE, "--set", "format=vtk", "--no-figures", "--out",
               str(out)).returncode == 0
    run = pysph_edu.load(out)
    vtu = run.files[0]
    text = vtu.read_text()
    vtu.write_text(text[: len(text) // 2])
    with pytest.raises(OSError, match="not a complete .vtu"):
        run[0]
    raw = bytes(20_000_000)  # 20 MB of zeros, a few kB packed: a zlib bomb
    packed = zlib.compress(raw, 9)
    head = np.array([1, len(raw), len(raw), len(packed)], dtype="<u8").tobytes()
    body = (base64.b64encode(head) + base64.b64encode(packed)).decode()
    first = text.split("<PointData>")[1].split(">", 1)[1].split("<")[0]
    vtu.write_text(text.replace(first, body, 1))
    with pytest.raises(OSError, match="not a complete .vtu"):
        run[0]


def test_kernel_and_series_refuse_what_they_cannot_compute() -> None:
    with pytest.raises(ValueError, match="overflow"):
        pysph_edu.kernel("cubic_spline", [0.0], h=1e-310)
    with pytest.raises(ValueError, match="sides > 0"):
        pysph_edu.plate_series(0.5, 0.5, length=0)


def test_the_predictor_corrector_keeps_the_initial_positions() -> None:
    case = load_case("dam_break", {"dx": 0.0365, "t_end": 0.05,
                                   "integrator": "predictor_corrector"})
    problem = driver.problem_for(case)
    carried = problem.carried()
    assert carried["x0"].shape == (problem.tank.n_fluid, 2)
    assert "x_step_start" in carried


def test_a_plate_that_cannot_diffuse_is_refused_not_steady(tmp_path: Path) -> None:
    err = one_line(cli("run", "heat_plate", *PLATE, "--set", "diffusivity=1e-12",
                       "--no-figures", "--out", str(tmp_path / "r")), 2)
    assert "first step" in err


def test_a_full_disk_names_the_file(tmp_path: Path, monkeypatch) -> None:
    from pysph_edu import output

    def full(*args: Any, **kwargs: Any) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(output.os, "fchmod", full)
    with pytest.raises(OSError) as err:
        output.write_json(tmp_path / "summary.json", {"a": 1})
    assert err.value.filename == str(tmp_path / "summary.json")


# ---------------------------------------------------------------- 15. kill -9 loses nothing

def test_a_killed_run_resumes_from_its_timed_checkpoint_bit_for_bit(tmp_path: Path) -> None:
    args = ["run", "heat_plate", "--set", "particles_per_side=50", "--no-figures"]
    whole = tmp_path / "whole"
    assert cli(*args, "--out", str(whole)).returncode == 0
    out = tmp_path / "killed"
    proc = started([*args, "--out", str(out), "--checkpoint-every", "0.3"],
                   (out / "checkpoint.npz").is_file)
    proc.kill()
    proc.communicate()
    again = cli(*args, "--resume", str(out))
    assert again.returncode == 0 and "stale lock" in again.stderr, again.stderr
    with np.load(whole / "final.npz") as a, np.load(out / "final.npz") as b:
        for key in a.files:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert not (out / "checkpoint.npz").exists()
