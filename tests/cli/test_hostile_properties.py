"""Property-based: sweep files, case files and checkpoints with hostile names and values,
through the command line. Whatever hypothesis draws, the answer is an exit status of the
documented table (never 1, the internal error), no traceback, nothing written or removed
outside the folder the command was given, and nothing of the input executed."""

from __future__ import annotations

import ast
import contextlib
import io
import json
import math
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from pysph_edu import cli, driver, load_case
from pysph_edu.errors import EXIT_CODES

ANSWERS = {code for code, _ in EXIT_CODES} - {1}
"""Every documented exit status but the internal error's."""

PAYLOAD = "__import__('os').system('touch PWNED')"
NAMES = st.one_of(
    st.sampled_from(["..", ".", "../x", "../../x", "/abs/x", "a/b", "", " ", "x" * 200,
                     "C:\\Users\\x", '"""', "'''", "\x1b[31m", "a\nb", "PWNED", PAYLOAD,
                     "ok", "ok_name-1.2", ".hidden", "~", "$HOME", "a\x00b"]),
    st.text(max_size=20))
VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([1e308, -1e308, 1e-310, 0.0]),
    st.integers(min_value=-2**70, max_value=2**70), st.booleans(), NAMES,
    st.lists(st.floats(allow_nan=False, allow_infinity=False, width=32), max_size=4))
FAIR_NAMES = ("c", "ok_name-1.2", "Run2")
FAIR = st.sampled_from(FAIR_NAMES)
"""Names that are fine, so that some draws run to the end and are checked there too."""
MAYBE_NAMES = st.one_of(FAIR, FAIR, NAMES)
MAYBE_VALUES = st.one_of(st.none(), st.none(), VALUES)
"""None: the key keeps its small setting (no hostile value this time)."""

KEYS = {"heat_diffusion": ["particles_per_side", "t_top", "t_left", "dt", "t_end",
                           "diffusivity", "support_radius", "kernel", "boundary", "every",
                           "jitter", "steady_tolerance", "plate_length", "series_terms"],
        "dam_break": ["dx", "t_end", "gravity", "rho0", "av_alpha", "courant", "support_radius",
                      "interval", "figure_times", "lj_strength", "fixed_dt", "viscosity",
                      "kernel", "integrator", "boundary", "tank_width"]}
SMALL = {"heat_diffusion": {"particles_per_side": 8, "t_end": 0.01},
         "dam_break": {"dx": 0.0365, "t_end": 0.02}}
SETTINGS = settings(max_examples=50, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])


def toml_value(value: Any) -> str:
    """A value as TOML writes it (strings as JSON-escaped basic strings)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if value != value else ("inf" if value > 0 else "-inf") \
            if math.isinf(value) else repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return json.dumps(value)


def files(root: Path) -> dict[str, tuple[int, int]]:
    return {str(p.relative_to(root)): (p.lstat().st_size, p.lstat().st_mtime_ns)
            for p in root.rglob("*") if p.is_file() or p.is_symlink()}


def sandboxed(argv_for: Any) -> tuple[int, str, Path]:
    """Run ``pysph-edu`` in a sandbox: a victim run beside the named folder. Asserts the
    properties and returns (exit status, standard error, the named folder)."""
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        victim = root / "victim"
        with contextlib.redirect_stdout(io.StringIO()), \
                contextlib.redirect_stderr(io.StringIO()):
            assert cli.main(["run", "heat_plate", "--set", "particles_per_side=8", "--set",
                             "t_end=0.01", "--no-figures", "--out", str(victim)]) == 0
        named = root / "named"
        argv = argv_for(root, named)
        before = files(root)
        err = io.StringIO()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            code = cli.main(argv)  # an exception here is a traceback: the test fails
        after = files(root)
        outside = {p for p in set(before) | set(after) if before.get(p) != after.get(p)
                   and not p.startswith("named")}
        assert code in ANSWERS, (argv, code, err.getvalue())
        assert not outside, (argv, outside)
        assert not list(root.rglob("PWNED")) and not Path("PWNED").exists()
        if code == 0 and argv[0] == "export":
            generated = Path(argv[2])
            for node in ast.walk(ast.parse(generated.read_text())):  # no call of the input's
                assert not (isinstance(node, ast.Name) and node.id == "__import__")
        return code, err.getvalue(), named


@SETTINGS
@example(problem="dam_break", name="c", description="c", key=0, value=None,
         command="run").via("a fair case runs")
@given(problem=st.sampled_from(["heat_diffusion", "dam_break"]), name=MAYBE_NAMES,
       description=MAYBE_NAMES, key=st.integers(0, 99), value=MAYBE_VALUES,
       command=st.sampled_from(["check", "run", "export"]))
def test_hostile_case_files(problem: str, name: str, description: str, key: int, value: Any,
                            command: str) -> None:
    chosen = KEYS[problem][key % len(KEYS[problem])]

    def argv(root: Path, named: Path) -> list[str]:
        path = root / "case.toml"
        settings_ = {**SMALL[problem], **({} if value is None else {chosen: value})}
        path.write_text(f"[case]\nname = {toml_value(name)}\nproblem = \"{problem}\"\n"
                        f"description = {toml_value(description)}\n", encoding="utf-8")
        sets = [a for k, v in settings_.items() for a in ("--set", f"{k}={toml_value(v)}")]
        if command == "check":
            return ["check", str(path), *sets]
        if command == "run":
            return ["run", str(path), *sets, "--no-figures", "--out", str(named)]
        named.mkdir()
        return ["export", str(path), str(named / "x.py"), *sets]

    code, err, _ = sandboxed(argv)
    if value is None and name in FAIR_NAMES and description in FAIR_NAMES and \
            (command != "export" or problem == "dam_break"):
        assert code == 0, err  # a fair case is not refused: the draws reach the end too


@SETTINGS
@example(sweep_name="c", labels=["c", "Run2"], key=0, value=None).via("a fair sweep")
@given(sweep_name=MAYBE_NAMES,
       labels=st.lists(MAYBE_NAMES, min_size=1, max_size=2, unique=True),
       key=st.integers(0, 99), value=MAYBE_VALUES)
def test_hostile_sweep_files(sweep_name: str, labels: list[str], key: int, value: Any) -> None:
    chosen = KEYS["heat_diffusion"][key % len(KEYS["heat_diffusion"])]

    def argv(root: Path, named: Path) -> list[str]:
        path = root / "sweep.toml"
        extra = "" if value is None else f"{chosen} = {toml_value(value)}\n"
        variants = "".join(f"[[variant]]\nlabel = {toml_value(label)}\n{extra}"
                           for label in labels)
        path.write_text(f"[sweep]\nname = {toml_value(sweep_name)}\ncase = \"heat_plate\"\n"
                        "[set]\nparticles_per_side = 8\nt_end = 0.01\n" + variants,
                        encoding="utf-8")
        return ["sweep", str(path), "--out", str(named / "sweep"), "--workers", "1"]

    code, err, _ = sandboxed(argv)
    if value is None and sweep_name in FAIR_NAMES and set(labels) <= set(FAIR_NAMES):
        assert code == 0, err


CASE = ["dam_break", "--set", "dx=0.0365", "--set", "t_end=0.05", "--no-figures"]


def _checkpoint(folder: Path) -> dict[str, Any]:
    driver.checkpoint_after(load_case("dam_break", {"dx": 0.0365, "t_end": 0.05}), folder, 5)
    with np.load(folder / "checkpoint.npz") as data:
        return {k: data[k] for k in data.files}


@SETTINGS
@example(where="none", key=0, value=0.0).via("an untouched checkpoint")
@given(where=st.sampled_from(["scalars", "top", "array", "none"]), key=st.integers(0, 99),
       value=VALUES)
def test_hostile_checkpoints(where: str, key: int, value: Any) -> None:
    def argv(root: Path, named: Path) -> list[str]:
        arrays = _checkpoint(named)
        meta = json.loads(str(arrays["meta"]))
        if where == "scalars":
            names = [*sorted(meta["scalars"]), "case"]
            meta["scalars"][names[key % len(names)]] = value
        elif where == "top":
            names = [*sorted(meta), "x"]
            meta[names[key % len(names)]] = value
        elif where == "array":
            name = ["x", "v", "rho", "m", "v_half", "dt_prev"][key % 6]
            arrays[name] = np.full_like(arrays[name], value) if isinstance(value, float) \
                else np.array(str(value))
        arrays["meta"] = np.array(json.dumps(meta, default=repr))
        np.savez(named / "checkpoint.npz", **arrays)
        return ["run", *CASE, "--resume", str(named)]

    code, err, _ = sandboxed(argv)
    if where == "none":
        assert code == 0, err  # an untouched checkpoint resumes
