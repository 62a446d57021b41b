"""The compiled Fortran facade and the tables it shares with the Python side.

The kernel identifiers, status codes and particle kinds are stated once here, and
``tests/test_layers.py`` compares them with the Fortran parameters (``sph_facade::tables``);
the fluid's tables (its terms, switches, budget entries and the slots of its packed
arrays) are not copied at all: :mod:`pysph_edu.fluid.tables` reads them from the core.
"""

from __future__ import annotations

import functools
import os
import re
from collections.abc import Iterator
from contextlib import contextmanager
from functools import cache
from pathlib import Path
from typing import Any

# The OpenMP threads of the core wait for work spinning briefly, then asleep, unless told
# otherwise: within one evaluation of the rates the parallel regions follow each other within
# microseconds, and a thread that sleeps at once has to be woken at each of them (the rates on
# two threads, one dam-break state: 600-790 us asleep at once, 550-635 us with this, 846 us on
# one thread), while a thread that spun on (libgomp's default: 300,000 rounds, or for ever when
# active) would take a core from someone else between two calls of the loop.
# GOMP_SPINCOUNT bounds the spin to 20,000 rounds, tens of microseconds.
if "OMP_WAIT_POLICY" not in os.environ and "GOMP_SPINCOUNT" not in os.environ:
    os.environ["OMP_WAIT_POLICY"] = "ACTIVE"
    os.environ["GOMP_SPINCOUNT"] = "20000"


def _keep_freed_memory() -> None:
    """Ask glibc's allocator to keep the memory the Fortran routines free, for their next call.

    Each step allocates work arrays of a few hundred kB (the per-thread accumulators of the
    fused pass, the search's cells). By default glibc gives blocks that large back to the
    system when they are freed (``mmap``/``munmap``, trimming the heap), so that the next
    step takes page faults on fresh memory, and the threads queue on the kernel's lock for
    them: measured, a second thread then made the fused pass slower, not faster. With
    fixed thresholds (64 MiB, 128 MiB) the blocks stay in the process between calls.
    Elsewhere than glibc (macOS, musl) nothing is changed."""
    if os.environ.get("PYSPH_EDU_MALLOC") == "system":
        return
    try:
        import ctypes
        import ctypes.util

        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return
    m_trim_threshold, m_mmap_threshold = -1, -3  # glibc's <malloc.h>
    mallopt(m_mmap_threshold, 64 << 20)
    mallopt(m_trim_threshold, 128 << 20)


_keep_freed_memory()

import numpy as np  # noqa: E402

from . import _core  # noqa: E402  (after the environment the OpenMP runtime reads)


class _RecordingFacade:
    """The f2py facade behind one attribute look-up that notes which routines a run calls.

    The first look-up of a routine caches it on this object, so that later calls cost what
    a call on the module itself costs; :func:`recording` empties that cache, so that within
    a record every routine is noted once, at its first call."""

    def __init__(self, module: Any) -> None:
        self.__dict__["_module"] = module
        self.__dict__["_calls"] = None

    def __getattr__(self, name: str) -> Any:
        value = _guarded(name, getattr(self.__dict__["_module"], name))
        calls = self.__dict__["_calls"]
        if calls is not None and name not in calls:
            calls[name] = ""  # a facade routine: its stage is its core module's
        self.__dict__[name] = value
        return value

    def _forget(self) -> None:
        for key in [k for k in self.__dict__ if not k.startswith("_")]:
            del self.__dict__[key]


_F2PY_TYPES = {"d": np.float64, "i": np.int32}
"""The numpy type of each f2py array code the facade uses (``real(dp)``, ``integer``)."""


def _in_place(doc: str) -> tuple[list[str], dict[str, tuple[int, Any]]]:
    """From an f2py routine's docstring: its argument names in order, and the arrays it
    updates in place (``intent(inout)``: f2py's "in/output" arrays), with their rank and
    numpy type."""
    head = doc.strip().splitlines()[0]
    inside = head[head.index("(") + 1: head.rindex(")")]
    order = [a for a in re.split(r"[,\[\]]+", inside) if a]
    given = re.findall(r"^(\w+) : in/output rank-(\d+) array\('(\w)'\)", doc, re.M)
    return order, {n: (int(r), _F2PY_TYPES.get(c)) for n, r, c in given}


def _guarded(name: str, routine: Any) -> Any:
    """``routine`` as it is, or, for one that updates arrays in place, behind a check of
    those arrays: f2py writes into a read-only array (numpy's flag is not looked at: a
    segfault on a read-only memory map) and refuses one of another type or layout in words
    that do not name the argument. Each is refused with a one-line ValueError instead."""
    doc = getattr(routine, "__doc__", None)
    if not callable(routine) or not isinstance(doc, str) or "(" not in doc.split("\n")[0]:
        return routine
    order, arrays = _in_place(doc)
    if not arrays:
        return routine

    @functools.wraps(routine)
    def checked(*args: Any, **kwargs: Any) -> Any:
        for key, value in (*zip(order, args, strict=False), *kwargs.items()):
            if key in arrays:
                _check_in_place(name, key, value, *arrays[key])
        return routine(*args, **kwargs)

    return checked


def _check_in_place(routine: str, key: str, value: Any, rank: int, dtype: Any) -> None:
    """Refuse an array that the Fortran would not update where the caller looks."""
    if isinstance(value, np.ndarray) and value.dtype == dtype and value.flags.writeable \
            and value.ndim == rank and value.flags.f_contiguous:
        return  # the common case, at every call of the loop: nothing to say
    what = f"core.{routine}: {key} is updated in place, so it must be a writeable " \
           f"{np.dtype(dtype).name} array{' in Fortran order' if rank > 1 else ''}"
    if not isinstance(value, np.ndarray):
        raise ValueError(f"{what}; got {type(value).__name__}")
    if value.dtype != dtype:
        raise ValueError(f"{what}; got {value.dtype} (the update would go to a copy)")
    if not value.flags.writeable:
        raise ValueError(f"{what}; got a read-only one")
    if value.ndim != rank or not value.flags.f_contiguous:
        raise ValueError(f"{what}; got {value.ndim} dimensions, not contiguous in Fortran "
                         "order (the update would go to a copy; pass x.T of a C-ordered "
                         "(n, dim) array)")


core: Any = _RecordingFacade(_core.sph_facade)
"""The f2py wrapper of ``fortran/sph_facade.f90``: every routine the Python side calls,
each with the name of the core routine it forwards to."""

testing: Any = _RecordingFacade(_core.sph_testing)
"""The f2py wrapper of ``fortran/sph_testing.f90``: the routines the tests call one at a time
(a stage's loop of the per-equation form, a fluid's rates on given pairs), not the package."""


@contextmanager
def recording() -> Iterator[dict[str, str]]:
    """Note every facade routine called inside the block, and the Python routines that
    :func:`note` names (the integrators, the set-up, the output): ``{name: stage}`` in the
    order of their first call ("" for a facade routine, whose stage is its module's)."""
    calls: dict[str, str] = {}
    outer = core.__dict__["_calls"]
    core._forget()
    core.__dict__["_calls"] = calls
    try:
        yield calls
    finally:
        core.__dict__["_calls"] = outer
        core._forget()


def recorded() -> dict[str, str]:
    """The record being kept so far ({} outside one): a checkpoint carries it."""
    return dict(core.__dict__["_calls"] or {})


PYTHON_ROUTINES = frozenset({"build_plate", "build_tank", "build_channel", "build_vortex",
                             "write_snapshot"})
"""The package's routines of the flowchart written in Python, as a run's record names them
(``tests/test_layers.py`` finds every ``note`` of the package here or in the Fortran)."""

_NOTED: set[str] = set()
"""Every name :func:`note` was given in this process (a student's problem's own too)."""


def note(name: str, stage: str) -> None:
    """A routine written in Python (``leapfrog``, ``build_tank``, ...) was called, in
    ``stage`` of the flowchart: noted in the record, if one is being kept."""
    _NOTED.add(name)
    calls = core.__dict__["_calls"]
    if calls is not None and name not in calls:
        calls[name] = stage


def known_routine(name: str) -> bool:
    """Whether a record may name ``name``: a routine of the facade or of a Fortran module, a
    Python routine of the package, or one noted in this process (a checkpoint's record is
    checked against this before it is believed)."""
    return name in PYTHON_ROUTINES or name in _NOTED or name in module_of_routine() or \
        _is_facade_routine(name)


def _is_facade_routine(name: str) -> bool:
    facade = core.__dict__["_module"]
    return not name.startswith("_") and callable(getattr(facade, name, None))


STAGE_OF_MODULE = {
    "sph_kernels": "kernel_definition",
    "sph_search": "neighbour_search",
    "sph_boundaries": "boundary_conditions",
    "sph_mirror": "boundary_conditions",
    "sph_gate": "boundary_conditions",
    "sph_periodic": "boundary_conditions",
    "sph_eos": "pressure",
    "sph_density": "mass_conservation",
    "sph_forces": "surface_forces",
    "sph_external": "external_forces",
    "sph_heat": "energy_equation",
    "sph_budget": "accuracy",  # the fluid's energy budget checks the run; it is not step 9's
    #                            energy equation, which the isothermal fluids do not solve
    "sph_momentum": "momentum_equation",
    "sph_shifting": "particle_shifting",
    "sph_corrections": "cspm",
    "sph_integration": "time_integration",
    "sph_loops": "time_integration",
    "sph_accuracy": "accuracy",
}
"""The flowchart routine (a case's [routines] toggle) that switches a module on."""

STAGE_ORDER = ("initial_conditions", "boundary_conditions", "neighbour_search", "pressure",
               "kernel_definition", "cspm", "mass_conservation", "surface_forces",
               "external_forces", "energy_equation", "momentum_equation", "time_integration",
               "particle_shifting", "output", "accuracy", "not an equation")
"""The flowchart's order of stages (Fig. 8), CSPM beside the kernel it corrects, and the
facade's helpers that compute no equation last."""


def fortran_dir() -> Path:
    """The Fortran sources: installed with the package, or the checkout's ``fortran/``."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "fortran", here.parent / "fortran"):
        if candidate.is_dir() and any(candidate.glob("sph_*.f90")):
            return candidate
    raise FileNotFoundError("the Fortran sources are not installed with this package")


@cache
def module_of_routine() -> dict[str, str]:
    """The core module of every public routine, read from the Fortran sources."""
    found: dict[str, str] = {}
    for path in sorted(fortran_dir().glob("sph_*.f90")):
        if path.stem in ("sph_facade", "sph_testing"):  # they forward: the equation is in
            #                                             the core module
            continue
        text = path.read_text(encoding="utf-8")
        for names in re.findall(r"^\s*public\s*::\s*(.*)$", text, flags=re.M):
            for name in names.split(","):
                found.setdefault(name.strip(), path.stem)
    return found


def called(calls: dict[str, str]) -> list[dict[str, str]]:
    """A record as ``summary.json`` keeps it (``routines_called``): each routine with its
    stage, in the flowchart's order of stages, alphabetically within a stage."""
    modules = module_of_routine()
    rows = [{"routine": name, "stage": stage or STAGE_OF_MODULE.get(
        modules.get(name, ""), "not an equation")} for name, stage in calls.items()]
    return sorted(rows, key=lambda r: (STAGE_ORDER.index(r["stage"]), r["routine"]))

STATUS_OK = 0
STATUS_OVERFLOW = 1
STATUS_BAD_ARGUMENT = 2
STATUS_NO_MEMORY = 3
"""The codes of ``sph_status``."""

KERNEL_IDS: dict[str, int] = {
    "lucy_quartic": 1,
    "cubic_spline": 2,
    "new_quartic": 3,
    "quintic_spline": 4,
    "wendland_quintic": 5,
}
"""Canonical kernel names and their identifiers in ``sph_kernels``."""

KIND_REAL = 0        # a real particle: the plate's, or the fluid's
KIND_VIRTUAL_I = 1   # on the contour: a wall temperature, or Lennard-Jones repulsion
KIND_VIRTUAL_II = 2  # outside the contour: mirror images (plate), Adami's walls (fluid)
"""Particle kinds (Section 3, Fig. 6) in the ``kind`` array of every run's files."""

_MESSAGES = {
    STATUS_OVERFLOW: "a caller-sized list is too small",
    STATUS_BAD_ARGUMENT: "an argument is out of range",
    STATUS_NO_MEMORY: "a work array could not be allocated",
}


class FortranError(RuntimeError):
    """A Fortran routine returned a non-zero status."""

    def __init__(self, routine: str, status: int, detail: str = "") -> None:
        message = f"{routine}: {_MESSAGES.get(status, f'status {status}')}"
        if detail:
            message += f" ({detail})"
        super().__init__(message)
        self.routine = routine
        self.status = status


def check(routine: str, status: int, detail: str = "") -> None:
    """Raise :class:`FortranError` unless ``status`` is zero."""
    if int(status) != STATUS_OK:
        raise FortranError(routine, int(status), detail)


def fortran_tables() -> dict[str, list[int]]:
    """The Fortran side's tables: kernel identifiers, support factors, status codes."""
    n, ids, supports, statuses, _, _ = _core.sph_facade.tables()
    return {"kernel_ids": ids[:n].tolist(), "supports": supports[:n].tolist(),
            "statuses": statuses.tolist()}


def facade_tables() -> str:
    """The core's tables as text (``sph_facade::tables``): sph_terms' table of the fluid's
    terms and sph_setup's slots and codes, one line each (:mod:`pysph_edu.fluid.tables`
    reads them)."""
    *_, text, length = _core.sph_facade.tables()
    if length <= 0:
        raise RuntimeError("sph_facade::tables: the tables do not fit in its text")
    return bytes(text[:length]).decode("ascii")


def threads() -> int:
    """The OpenMP threads a fused pass runs on (``OMP_NUM_THREADS``; 1 in a serial build)."""
    return int(core.threads(wanted=0))


def build_info() -> dict[str, str]:
    """The Fortran compiler and the options the extension was built with."""
    version, options = core.build_info()
    flags, skip = [], False
    for token in options.decode().split():
        if skip:
            skip = False
        elif token in ("-I", "-J"):
            skip = True  # include and module folders: where it was built, not how
        elif not token.startswith(("-I", "-J", "-fpre-include", "-fdiagnostics")):
            flags.append(token)
    return {"compiler": version.decode().strip(), "compiler_options": " ".join(flags)}
