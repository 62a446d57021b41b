"""Every example that README.md and every ``pysph-edu ... --help`` shows, run verbatim.

Each command runs in a folder of its own (with the files it names: ``my_case.toml``,
``my_sweep.toml``, an earlier run in ``out/dam_break``). A command that is still running
after :data:`CAP` seconds gets Ctrl-C, as a user would press it: it must then stop within
:data:`GRACE` seconds with exit status 130 and no traceback. Any other answer but 0 fails.
"""

from __future__ import annotations

import functools
import os
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

pytestmark = pytest.mark.full  # every command README and --help give: make test-full

REPO = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
CAP = 6.0
"""Seconds a documented command may run before it gets Ctrl-C."""
GRACE = 60.0
"""Seconds it then has to stop."""


@functools.cache
def readme_commands() -> list[str]:
    """The ``pysph-edu`` lines of README's shell blocks, without their trailing comments."""
    text = (REPO / "README.md").read_text()
    found = []
    for block in re.findall(r"```sh\n(.*?)```", text, flags=re.S):
        for line in block.splitlines():
            line = line.split(" #")[0].strip()
            if re.match(r"(\.venv/bin/)?pysph-edu\b", line):
                found.append(line)
    return found


def _help(*command: str) -> str:
    return subprocess.run([sys.executable, "-m", "pysph_edu", *command, "--help"],
                          capture_output=True, text=True, check=True).stdout


@functools.cache
def help_commands() -> list[str]:
    """The examples of ``pysph-edu --help`` and of every command's ``--help``."""
    top = _help()
    commands = re.findall(r"^    (\w+)\s", top.split("positional arguments:")[1],
                          flags=re.M)
    found = []
    for text in [top] + [_help(c) for c in commands]:
        section = text.split("examples:", 1)[1].split("exit status:", 1)[0]
        for line in section.splitlines():
            line = re.split(r"\s{2,}|\s+\(", line.strip())[0].strip()
            if line.startswith("pysph-edu"):
                found.append(line)
    return found


def test_the_examples_are_found() -> None:
    assert len(readme_commands()) >= 25 and len(help_commands()) >= 25
    assert "pysph-edu export dam_break --to pysph db.py" in readme_commands()
    assert "pysph-edu export still_tank_eos --set dx=0.005 --to pysph tank.py" in \
        help_commands()


def _cluster_port_free() -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", 8786)) != 0


def _prepare(folder: Path, command: str) -> None:
    """The files a documented command names, as a user would have them."""
    folder.mkdir(parents=True)
    (folder / "docs").mkdir()
    shutil.copytree(REPO / "sweeps", folder / "sweeps")  # README's commands run in the checkout
    shutil.copytree(REPO / "examples", folder / "examples")
    shutil.copy(REPO / "cases" / "heat_plate.toml", folder / "my_case.toml")
    (folder / "my_sweep.toml").write_text('[sweep]\nname = "mine"\ncase = "heat_plate"\n'
                                          "[set]\nparticles_per_side = 8\nt_end = 0.02\n"
                                          "[grid]\nkernel = [\"lucy\", \"cubic_spline\"]\n")
    if "out/dam_break" in command:  # an earlier run there: finished, or interrupted
        argv = [sys.executable, "-m", "pysph_edu", "run", "dam_break", "--no-figures"]
        if "--resume" in command:
            proc = subprocess.Popen(argv, cwd=folder, stdout=subprocess.DEVNULL,
                                    stderr=subprocess.DEVNULL)
            while not (folder / "out" / "dam_break" / "snapshots").is_dir():
                time.sleep(0.05)
            time.sleep(1.0)
            proc.send_signal(signal.SIGINT)
            assert proc.wait(timeout=GRACE) == 130
        else:
            subprocess.run([*argv, "--set", "dx=0.0365", "--set", "t_end=0.05", "--out",
                            "out/dam_break"], cwd=folder, check=True, capture_output=True)


def run_verbatim(command: str, folder: Path) -> tuple[str, int, bool, str]:
    """(command, exit status, whether it got Ctrl-C, standard error)."""
    _prepare(folder, command)
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"}
    if command.startswith(".venv/bin/"):
        command = str(BIN.parent) + command[len(".venv"):]
    shell = any(c in command for c in "<>|&;$")  # a redirection needs the shell
    argv: str | list[str] = command if shell else shlex.split(command)
    if not shell:
        argv[0] = str(BIN / argv[0]) if "/" not in argv[0] else argv[0]
    proc = subprocess.Popen(argv, shell=shell, cwd=folder, env=env, text=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    interrupted = False
    try:
        _, err = proc.communicate(timeout=CAP)
    except subprocess.TimeoutExpired:
        interrupted = True
        os.killpg(proc.pid, signal.SIGINT)
        try:
            _, err = proc.communicate(timeout=GRACE)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            _, err = proc.communicate()
            return command, -9, True, "did not stop within the grace time after Ctrl-C"
    return command, proc.returncode, interrupted, err


def test_every_documented_command_runs_verbatim(tmp_path: Path) -> None:
    commands = list(dict.fromkeys([*readme_commands(), *help_commands()]))
    cluster = None
    if any("--dask" in c for c in commands):
        distributed = pytest.importorskip("distributed")
        if _cluster_port_free():
            cluster = distributed.LocalCluster(scheduler_port=8786, n_workers=1,
                                               threads_per_worker=1, dashboard_address=None)
    try:
        with ThreadPoolExecutor(max_workers=2) as pool:
            results = list(pool.map(run_verbatim, commands,
                                    [tmp_path / f"c{k}" for k in range(len(commands))]))
    finally:
        if cluster is not None:
            cluster.close()
    bad = [(c, code, err.strip().splitlines()[-1:] if err.strip() else "")
           for c, code, interrupted, err in results
           if "Traceback" in err or not (code == 0 or (interrupted and code == 130))
           and not (cluster is None and "--dask" in c and code == 2)]
    assert not bad, bad


def test_the_readme_python_lines_run(tmp_path: Path) -> None:
    text = (REPO / "README.md").read_text()
    block = re.search(r"```python\n(.*?)```", text, flags=re.S).group(1)
    (tmp_path / "readme.py").write_text(block)
    proc = subprocess.run([sys.executable, "readme.py"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=600, env={**os.environ, "MPLBACKEND": "Agg"})
    assert proc.returncode == 0, proc.stderr[-2000:]
