"""README's set-up on a machine that has only the system tools README names.

The repository is cloned into a temporary folder and `make setup` runs there with
PATH reduced to one folder of links: python3, gcc/cc, gfortran, make, git, the
binutils they call (as, ld, ar, ranlib), a shell and the few coreutils the
bootstrap uses. A meson, ninja or f2py installed anywhere else on the
developer's machine is therefore invisible, as it is on a fresh machine. The
package is then imported from the clone's venv, still with that PATH.

It takes about a minute (pip's cache is used) and `make test-full` runs it.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# The tools README names as what a machine needs (see "Before you start").
SYSTEM_TOOLS = ("gcc", "cc", "gfortran", "make", "git", "as", "ld", "ar", "ranlib")
SHELL_TOOLS = ("sh", "bash", "env", "id", "dirname", "rm", "touch", "mkdir", "cp", "cat",
               "uname", "mv")


def _base_python() -> str:
    """The interpreter the venv was made from (not the venv's own, not a shim)."""
    base = getattr(sys, "_base_executable", None) or sys.executable
    return os.path.realpath(base)


def _tool_folder(where: Path) -> Path:
    bin_dir = where / "system-bin"
    bin_dir.mkdir()
    missing = []
    for name in SYSTEM_TOOLS + SHELL_TOOLS:
        found = shutil.which(name)
        if found is None:
            missing.append(name)
            continue
        (bin_dir / name).symlink_to(os.path.realpath(found))
    assert not missing, f"the machine lacks tools README names: {missing}"
    (bin_dir / "python3").symlink_to(_base_python())
    return bin_dir


@pytest.mark.fresh_machine
@pytest.mark.full
def test_make_setup_with_only_the_system_tools(tmp_path: Path) -> None:
    if not (ROOT / ".git").exists():
        pytest.fail("the tests must run in a git checkout: this test clones it")
    clone = tmp_path / "clone"
    subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
    bin_dir = _tool_folder(tmp_path)
    env = {
        "PATH": str(bin_dir),
        "HOME": os.environ.get("HOME", str(tmp_path)),
        "LANG": "C.UTF-8",
    }
    # pip's own settings and the network's (indexes, certificates, proxies) pass through:
    # they say where packages come from, not which tools the machine has
    env.update({k: v for k, v in os.environ.items()
                if k.startswith("PIP_") or k.lower() in ("http_proxy", "https_proxy", "no_proxy")
                or k in ("SSL_CERT_FILE", "SSL_CERT_DIR", "REQUESTS_CA_BUNDLE")})
    # no meson, ninja or f2py can be reached except through the clone's own venv
    for name in ("meson", "ninja", "f2py"):
        assert shutil.which(name, path=env["PATH"]) is None
    setup = subprocess.run(["make", "setup"], cwd=clone, env=env, capture_output=True,
                           text=True, timeout=1500)
    assert setup.returncode == 0, (
        f"`make setup` failed with PATH={bin_dir}:\n{setup.stdout[-4000:]}\n"
        f"{setup.stderr[-4000:]}")
    venv_python = clone / ".venv" / "bin" / "python"
    probe = ("import numpy as np, pysph_edu, pysph_edu._core as c; "
             "print(pysph_edu.__file__); "
             "w, dwdr = pysph_edu.kernel('cubic_spline', [0.0], h=1.0, dim=2); "
             "print(repr(float(w[0])))")
    run = subprocess.run([str(venv_python), "-c", probe], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-4000:]
    where, w0 = run.stdout.split()
    # the package imported is the clone's, not the developer's
    assert Path(where).resolve().is_relative_to(clone.resolve())
    # W(0) of the 2-D cubic spline at h = 1 is (2/3) 15/(7 pi) = 10/(7 pi)
    assert abs(float(w0) - 10.0 / (7.0 * 3.141592653589793)) < 1e-14
