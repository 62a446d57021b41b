"""Section 5.1: heat diffusion in a flat plate, the orchestrator of Fig. 10.

The problem ``heat_diffusion``, whole: its case sections (the schema of
``cases/heat_plate.toml``) and their rules, ``build_plate`` (steps 1 and 2 of
the flowchart, Fig. 8), ``build_operator`` (steps 3 and 5, once: the particles
do not move), :class:`PlateRun` (one pass of the loop), the comparison with the
series solution and the problem's figures. :mod:`pysph_edu.driver` runs it,
writes its files and resumes it. Each stage is one call into the Fortran
facade, under the core routine's name; stages that the heat problem does not
use are named and skipped, not emulated.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._fortran import KERNEL_IDS, KIND_REAL, KIND_VIRTUAL_I, KIND_VIRTUAL_II, check, core, note
from ..case import (
    Case,
    Renamed,
)
from ..errors import BlowUp, CaseError
from ..kernels import support_factor
from ..plotting import plot_compare_plate, plot_error_map, plot_fig9
from ..progress import StageClock
from ..reference import (
    compare_with_series,
    compare_with_transient,
    slowest_mode_stop_time,
    stop_rule_floor,
)
from ..search import NeighbourLists, neighbour_lists, pair_list
from .base import DemoRun, Report, verdict
from .heat_plate_schema import SECTIONS, check_case

PAPER_STOP_TIME = 0.431
"""Steady state of Fig. 9 (b), 50 x 50 particles, cubic spline (Section 5.1)."""

RECORD_EVERY = 100
"""Steps between two rows of the history (t, largest change)."""


@dataclass(frozen=True)
class Plate:
    """Particles of the plate: the real ones first, then the virtual ones.

    ``mirror`` (1-based, for Fortran), ``t_wall`` and ``corner`` describe the
    type II virtual particles and are empty for type I.
    """

    x: NDArray
    kind: NDArray
    volume: NDArray
    temperature: NDArray
    dx: float
    n_real: int
    mirror: NDArray
    t_wall: NDArray
    corner: NDArray

    @property
    def n(self) -> int:
        return int(self.x.shape[0])


def _contour(case: Case, n: int, length: float) -> tuple[NDArray, NDArray]:
    """Type I virtual particles every ``virtual_spacing`` dx along the four sides, corners
    included; each carries its side's temperature, a corner the mean of its two sides."""
    p = case.physics
    m = max(1, round(1.0 / case.numerics.virtual_spacing))
    inner = np.linspace(0.0, length, n * m + 1)[1:-1]
    zeros, ones = np.zeros_like(inner), np.full_like(inner, length)
    corners = np.array([[0.0, 0.0], [length, 0.0], [0.0, length], [length, length]])
    x_virtual = np.vstack([
        np.column_stack([inner, zeros]),            # bottom
        np.column_stack([inner, ones]),             # top
        np.column_stack([zeros, inner]),            # left
        np.column_stack([ones, inner]),             # right
        corners,
    ])
    t_virtual = np.concatenate([
        np.full(inner.size, p.t_bottom), np.full(inner.size, p.t_top),
        np.full(inner.size, p.t_left), np.full(inner.size, p.t_right),
        0.5 * np.array([p.t_bottom + p.t_left, p.t_bottom + p.t_right,
                        p.t_top + p.t_left, p.t_top + p.t_right]),
    ])
    return x_virtual, t_virtual


def _mirrors(case: Case, n: int, length: float) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Type II virtual particles: the mirror images of the real ones across each side, in as
    many layers as reach within the support radius, and through both sides at a corner.
    Returns their positions, mirrored particle (1-based), wall temperature and corner flag."""
    p, dx = case.physics, length / n
    centres = (np.arange(n) + 0.5) * dx
    layers = math.ceil(case.numerics.support_radius + 0.5) - 1
    if layers > n:
        raise CaseError(f"{case.source}: geometry.particles_per_side = {n}: type2 needs at "
                        f"least {layers} (one per mirrored layer)")
    idx = np.arange(n)
    ghost_x, ghost_m, ghost_tw, ghost_c = [], [], [], []
    for layer in range(layers):  # side ghosts: 4 sides x `layers` rows of n
        d = (layer + 0.5) * dx
        for pos, mir, tw in (
            ((np.full(n, -d), centres), idx * n + layer, p.t_left),
            ((np.full(n, length + d), centres), idx * n + (n - 1 - layer), p.t_right),
            ((centres, np.full(n, -d)), layer * n + idx, p.t_bottom),
            ((centres, np.full(n, length + d)), (n - 1 - layer) * n + idx, p.t_top),
        ):
            ghost_x.append(np.column_stack(pos))
            ghost_m.append(mir)
            ghost_tw.append(np.full(n, tw))
            ghost_c.append(np.zeros(n, dtype=np.int32))
    ci, cj = np.meshgrid(np.arange(layers), np.arange(layers), indexing="ij")
    ci, cj = ci.ravel(), cj.ravel()
    di, dj = (ci + 0.5) * dx, (cj + 0.5) * dx
    for sx, sy in ((-1, -1), (1, -1), (-1, 1), (1, 1)):  # corner ghosts, through both sides
        ghost_x.append(np.column_stack([np.where(sx < 0, -di, length + di),
                                        np.where(sy < 0, -dj, length + dj)]))
        ghost_m.append(np.where(sy < 0, cj, n - 1 - cj) * n + np.where(sx < 0, ci, n - 1 - ci))
        ghost_tw.append(np.zeros(ci.size))
        ghost_c.append(np.ones(ci.size, dtype=np.int32))
    return (np.vstack(ghost_x), (np.concatenate(ghost_m) + 1).astype(np.int32),
            np.concatenate(ghost_tw), np.concatenate(ghost_c).astype(np.int32))


def build_plate(case: Case) -> Plate:
    """Steps 1 and 2 of the flowchart: initial conditions and virtual particles.

    As in the author's program: n x n real particles at the cell centres
    ((i - 1/2) dx, (j - 1/2) dx) with density 1 and mass dx^2, so volume dx^2.
    Type I virtual particles (:func:`_contour`) also have density 1 and mass dx^2
    (the author's choice, although they stand closer than dx); type II ones
    (:func:`_mirrors`) are mirror images of the real ones.
    """
    note("build_plate", "initial_conditions")
    g, p = case.geometry, case.physics
    n, length = g.particles_per_side, g.plate_length
    dx = length / n
    centres = (np.arange(n) + 0.5) * dx
    xx, yy = np.meshgrid(centres, centres, indexing="xy")
    x_real = np.column_stack([xx.ravel(), yy.ravel()])  # real particle (i, j) is j*n + i
    n_real = n * n
    shift = np.zeros_like(x_real)
    if case.numerics.jitter > 0:  # beyond the paper: the real particles off their lattice
        rng = np.random.default_rng(case.numerics.jitter_seed)
        shift = rng.uniform(-1.0, 1.0, size=x_real.shape) * case.numerics.jitter * dx
        x_real = x_real + shift
    if case.numerics.boundary == "type1":
        x_virtual, t_virtual = _contour(case, n, length)
        empty_i = np.zeros(0, dtype=np.int32)
        mirror, t_wall, corner = empty_i, np.zeros(0), empty_i
        kind_virtual = KIND_VIRTUAL_I
    else:
        x_virtual, mirror, t_wall, corner = _mirrors(case, n, length)
        # a ghost mirrors its particle where that particle is: the jitter reflected across
        # the wall (or both walls at a corner)
        flip = np.where((x_virtual < 0) | (x_virtual > length), -1.0, 1.0)
        x_virtual = x_virtual + flip * shift[mirror - 1]
        t_virtual = np.zeros(x_virtual.shape[0])
        kind_virtual = KIND_VIRTUAL_II
    x = np.ascontiguousarray(np.vstack([x_real, x_virtual]))
    temperature = np.concatenate([np.full(n_real, p.initial_temperature), t_virtual])
    kind = np.concatenate([np.full(n_real, KIND_REAL, dtype=np.int8),
                           np.full(x_virtual.shape[0], kind_virtual, dtype=np.int8)])
    volume = np.full(x.shape[0], dx * dx)
    return Plate(x=x, kind=kind, volume=volume, temperature=temperature, dx=dx, n_real=n_real,
                 mirror=mirror, t_wall=t_wall, corner=corner)


@dataclass(frozen=True)
class Operator:
    """What steps 3 and 5 compute once, since the particles do not move."""

    lists: NeighbourLists
    f: NDArray           # F_ab = (1/r) dW/dr per neighbour entry
    c: NDArray           # c_ab = 2 V_b F_ab, the weights of Eq. (13) (CSPM-corrected if on)
    h: float
    r_cut: float
    n_pairs: int
    dt_limit: float


def build_operator(case: Case, plate: Plate) -> Operator:
    """Steps 3 and 5: neighbour search and kernel values, plus the dt limit.

    Raises
    ------
    CaseError
        If ``numerics.dt`` is above the explicit stability limit of this
        resolution and kernel; nothing has been time-stepped yet.
    """
    num = case.numerics
    r_cut = num.support_radius * plate.dx
    h = r_cut / support_factor(num.kernel)
    # step 3; with routines.boundary_conditions off, no virtual particles: the real ones only
    searched = plate.x if case.routines.boundary_conditions else plate.x[: plate.n_real]
    pair_i, pair_j = pair_list(searched, r_cut, num.search)
    lists = neighbour_lists(pair_i, pair_j, plate.n_real)
    w, f, status = core.neighbour_kernels(id=KERNEL_IDS[num.kernel], x=plate.x.T, h=h,  # step 5
                                          start=lists.start, neighbour=lists.neighbour)
    check("neighbour_kernels", status)
    c, status = core.laplacian_weights(v=plate.volume, start=lists.start,            # Eq. (13)
                                       neighbour=lists.neighbour, f=f)
    check("laplacian_weights", status)
    if num.laplacian == "consistent":  # beyond the paper: exact for quadratic fields
        c, status = core.consistent_laplacian_weights(x=plate.x.T, v=plate.volume, h=h,
                                                      start=lists.start,
                                                      neighbour=lists.neighbour, w=w)
        check("consistent_laplacian_weights", status, "a support too thin for a quadratic fit")
    if case.routines.cspm:  # kernel-truncation correction (Chen et al. 1999)
        c, status = core.cspm_laplacian_weights(x=plate.x.T, v=plate.volume, start=lists.start,
                                                neighbour=lists.neighbour, f=f, c=c)
        check("cspm_laplacian_weights", status, "a particle has too few neighbours for CSPM")
    dt_limit, status = core.diffusion_dt_limit(alpha=case.physics.diffusivity,
                                               start=lists.start, c=c)
    check("diffusion_dt_limit", status)
    dt_limit = float(dt_limit)
    if num.dt > dt_limit:
        raise CaseError(
            f"{case.source}: numerics.dt = {num.dt!r}: allowed 0 < dt <= {dt_limit:.4g} s, the "
            f"explicit stability limit for {case.geometry.particles_per_side} particles per side "
            f"with the {num.kernel} kernel (kh = {num.support_radius} dx)")
    return Operator(lists=lists, f=f, c=c, h=h, r_cut=r_cut, n_pairs=int(pair_i.size),
                    dt_limit=dt_limit)


@dataclass
class HeatResult:
    """A finished (or interrupted) run of the plate."""

    case: Case
    plate: Plate
    temperature: NDArray          # every particle, real first
    reference: NDArray            # the series at the real particles
    summary: dict[str, Any]
    history: NDArray = field(default_factory=lambda: np.zeros((0, 2)))  # (t, change)
    out_dir: Path | None = None

    @property
    def x_real(self) -> NDArray:
        return self.plate.x[: self.plate.n_real]

    @property
    def error(self) -> NDArray:
        """T_SPH - T_series at the real particles."""
        return self.temperature[: self.plate.n_real] - self.reference


class PlateRun:
    """One run of the plate, a step at a time, for :func:`pysph_edu.driver.run`.

    ``advance`` is one pass of the flowchart: 2 the virtual particles, 9 the
    energy equation, 11 the explicit Euler step and 13 the steady-state test.
    """

    stop_reason = "t_end"

    def __init__(self, case: Case) -> None:
        self.case, num = case, case.numerics
        self.plate = build_plate(case)              # 1 initial conditions, 2 boundary conditions
        self.op = build_operator(case, self.plate)  # 3 neighbour search, 5 kernel definition (once)
        self.temperature = self.plate.temperature.copy()
        n_real = self.plate.n_real
        self.t_real = self.temperature[:n_real]  # a view: the Fortran steps update it in place
        # a view the Fortran updates in place (the facade refuses one it would copy)
        self.step, self.t, self.change, self.first_change = 0, 0.0, math.inf, math.inf
        self.max_steps = int(math.ceil(num.t_end / num.dt - 1e-9))
        self.stopped_by = self.stop_reason
        self.record_at_ends = False
        self.t_stop, self.record_every, self.check_every = num.t_end, RECORD_EVERY, 0
        # f2py passes no empty array: without mirrored particles, one that is not read
        self._no_ghosts = (np.ones(1, dtype=np.int32), np.zeros(1), np.zeros(1, dtype=np.int32))

    @property
    def kind(self) -> NDArray:
        return self.plate.kind

    def carried(self) -> dict[str, NDArray]:
        return {"temperature": self.temperature}

    def scalars(self) -> dict[str, Any]:
        return {"step": self.step, "change": self.change, "first_change": self.first_change}

    def restore(self, scalars: dict[str, Any]) -> None:
        self.step, self.change = int(scalars["step"]), float(scalars["change"])
        self.first_change = float(scalars["first_change"])
        self.t = self.step * self.case.numerics.dt

    def start(self) -> None:
        """Nothing to evaluate before the first step: the weights are built."""

    def done(self) -> bool:
        return self.step >= self.max_steps or self.stopped_by == "accuracy"

    def advance(self, clock: StageClock) -> None:
        """Fig. 10's loop (the stages the plate switches on): the first step here, stage by
        stage; then, in one call of ``plate_time_steps``, the steps up to the next record or
        snapshot: the same routines in the same order, so the same temperatures to the last
        bit, with one trip from Python per record instead of one per step."""
        if self.step == 0:
            self._first_step(clock)
            return
        every = self.case.output.every
        n = min(self.record_every - self.step % self.record_every, every - self.step % every,
                self.max_steps - self.step)
        plate, op, r, num = self.plate, self.op, self.case.routines, self.case.numerics
        mirror = num.boundary == "type2" and r.boundary_conditions and plate.mirror.size > 0
        ghosts = (plate.mirror, plate.t_wall, plate.corner) if mirror else self._no_ghosts
        steps, change, status = core.plate_time_steps(
            t=self.temperature, n_real=plate.n_real, mirror_on=int(mirror), mirror=ghosts[0],
            t_wall=ghosts[1], corner=ghosts[2], start=op.lists.start,
            neighbour=op.lists.neighbour, c=op.c, alpha=self.case.physics.diffusivity, dt=num.dt,
            energy=int(r.energy_equation), steady=int(r.accuracy), eps=num.steady_tolerance,
            n_steps=n)
        check("plate_time_steps", status)
        self.step += int(steps)
        self.t = self.step * num.dt
        self.change = float(change)
        clock.lap("integration")  # 2, 9, 11 and 13 in one Fortran loop: one stage of time
        if not math.isfinite(self.change):  # NaN or inf: never steady, and never right
            raise BlowUp(f"non-finite temperature change at step {self.step}, "
                         f"t = {self.t:.6g} s", self.step, self.t)
        if r.accuracy and self.change <= num.steady_tolerance:
            self.stopped_by = "accuracy"

    def _first_step(self, clock: StageClock) -> None:
        """The first step of Fig. 10, one stage at a time (and the steady test's check that
        the plate did not start at its steady state by mistake)."""
        plate, op, r = self.plate, self.op, self.case.routines
        alpha, dt = self.case.physics.diffusivity, self.case.numerics.dt
        self.step += 1
        # 2 boundary conditions: type II virtual particles mirror the real ones
        if self.case.numerics.boundary == "type2" and r.boundary_conditions:
            ghosts, status = core.mirror_temperature(t=self.t_real, mirror=plate.mirror,
                                                     t_wall=plate.t_wall, corner=plate.corner)
            check("mirror_temperature", status)
            self.temperature[plate.n_real:] = ghosts
        clock.lap("boundaries")
        # 3 neighbour search, 5 kernel definition: done once, the particles do not move
        # 4 pressure, 6 mass conservation, 7 surface forces, 8 external forces: skipped
        # 9 energy equation: dT/dt = alpha lap T at the real particles, with the weights of
        #   numerics.laplacian: Eq. (13), its CSPM correction or the consistent Laplacian
        lap, status = core.laplacian(a_field=self.temperature, start=op.lists.start,
                                     neighbour=op.lists.neighbour, c=op.c)
        check("laplacian", status)
        rate = core.temperature_rate(alpha=alpha, lap=lap) if r.energy_equation else \
            np.zeros_like(lap)
        clock.lap("energy")
        # 10 momentum equation: skipped (no flow)
        # 11 time integration: explicit Euler, T <- T + dt dT/dt (real particles only)
        core.explicit_euler(dt=dt, rate=rate, q=self.t_real)
        self.t = self.step * dt
        clock.lap("integration")
        # 13 accuracy: the largest change of this step against the steady tolerance
        self.change = core.largest_change(dt=dt, rate=rate)
        if not math.isfinite(self.change):  # NaN or inf: never steady, and never right
            raise BlowUp(f"non-finite temperature change at step {self.step}, "
                         f"t = {self.t:.6g} s", self.step, self.t)
        if self.step == 1:
            self.first_change = self.change
        if r.accuracy and self.change <= self.case.numerics.steady_tolerance:
            if self.step == 1 and r.energy_equation and r.boundary_conditions and \
                    not self._steady_at_start():
                raise CaseError(
                    f"{self.case.source}: the steady test is met at the first step (largest "
                    f"change {self.change:.3g} degC <= steady_tolerance "
                    f"{self.case.numerics.steady_tolerance:g}) although the sides are not at "
                    f"the initial temperature: nothing diffuses measurably in one step of "
                    f"dt = {dt:g} s with diffusivity {alpha:g} m^2/s; raise them, or lower "
                    "numerics.steady_tolerance")
            self.stopped_by = "accuracy"
        clock.lap("accuracy")

    def _steady_at_start(self) -> bool:
        """Whether the plate starts at its steady state: every side at the initial
        temperature (then stopping at the first step is right)."""
        p = self.case.physics
        return p.t_left == p.t_right == p.t_bottom == p.t_top == p.initial_temperature

    def check(self) -> None:
        """The state's own test (a resumed checkpoint's too; in the loop the change's test in
        ``advance`` is step 13's): every temperature finite and within the range that the
        sides and the start span, widened by twice that span (the heat equation's maximum
        principle keeps the real particles inside it, and a mirrored type II particle,
        2 T_w - T, within one span of it: a state beyond has blown up)."""
        phys = self.case.physics
        given = (phys.t_left, phys.t_right, phys.t_bottom, phys.t_top, phys.initial_temperature)
        lo, hi = min(given), max(given)
        span = 2.0 * max(hi - lo, 1.0)
        t = self.temperature
        bad = np.flatnonzero(~np.isfinite(t) | (t < lo - span) | (t > hi + span))
        if bad.size:
            a = int(bad[0])
            raise BlowUp(f"temperature of particle {a} is {float(t[a])!r} degC, outside "
                         f"[{lo - span:g}, {hi + span:g}] (the sides' and the start's range, "
                         f"widened by twice its width) at step {self.step}, t = "
                         f"{self.t:.6g} s", self.step, self.t)

    def finish(self) -> None:
        """Nothing to bring to one time: the plate's state is the temperature."""

    def history_row(self) -> dict[str, float]:
        return {"t": self.t, "change": self.change}

    def progress(self) -> tuple[str, float | None]:
        """How far the run is: in time, or on a log scale from the first change down to eps."""
        eps, num = self.case.numerics.steady_tolerance, self.case.numerics
        frac = self.t / num.t_end
        if self.case.routines.accuracy and self.first_change > eps and \
                0 < self.change < math.inf:
            frac = max(frac, math.log(self.first_change / self.change)
                       / math.log(self.first_change / eps))
        return f"max|dT| = {self.change:.2e} (eps {eps:.0e})", frac

    def output_due(self) -> bool:
        return self.step % self.case.output.every == 0

    def snapshot(self) -> dict[str, NDArray]:
        """What means something for the plate: positions, temperatures, kinds."""
        return {"x": self.plate.x, "temperature": self.temperature, "kind": self.plate.kind}

    def frame(self) -> dict[str, Any]:
        return {"t": self.t}

    def about(self) -> str:
        plate, op = self.plate, self.op
        return (f"{plate.n_real} real + {plate.n - plate.n_real} virtual particles, "
                f"{op.n_pairs} pairs, dt = {self.case.numerics.dt:g} s <= stability limit "
                f"{op.dt_limit:.4g} s")

    def summary(self, loop_time: float, steps_run: int) -> dict[str, Any]:
        num, phys, plate, op = self.case.numerics, self.case.physics, self.plate, self.op
        return {
            "kernel": num.kernel, "boundary": num.boundary, "cspm": self.case.routines.cspm,
            "particles": plate.n_real,
            "particles_per_side": self.case.geometry.particles_per_side,
            "virtual_particles": plate.n - plate.n_real, "pairs": op.n_pairs,
            "neighbour_entries": op.lists.n_entries,
            "last_change": float(self.change), "steady_tolerance": num.steady_tolerance,
            "dt": num.dt, "dt_limit": op.dt_limit,
            "exact_stop_time": slowest_mode_stop_time(
                num.steady_tolerance, num.dt, phys.t_top + phys.t_bottom + phys.t_left
                + phys.t_right - 4 * phys.initial_temperature, self.case.geometry.plate_length,
                phys.diffusivity),
            "paper_stop_time": PAPER_STOP_TIME,
            "ns_per_pair_update": 1e9 * loop_time / max(1, steps_run * op.lists.n_entries),
            "series_terms": num.series_terms,
        }

    def final_arrays(self, history: dict[str, NDArray]) -> dict[str, NDArray]:
        return {"x": self.plate.x, "kind": self.plate.kind, "temperature": self.temperature,
                "t": np.array(self.t),
                "history": np.column_stack([history.get("t", []),
                                            history.get("change", [])]).reshape(-1, 2)}

    def compare(self, history: dict[str, NDArray]) -> tuple[dict[str, Any], dict[str, NDArray]]:
        n_real = self.plate.n_real
        self.reference, figures = compare_with_series(self.case, self.plate.x[:n_real],
                                                      self.temperature[:n_real])
        figures.update(compare_with_transient(self.case, self.plate.x[:n_real],
                                              self.temperature[:n_real], self.t))
        return figures, {"reference": self.reference,
                         "error": self.temperature[:n_real] - self.reference}

    def result(self, summary: dict[str, Any], history: dict[str, NDArray],
               frames: list[dict[str, Any]], out: Path | None) -> HeatResult:
        hist = np.column_stack([history.get("t", []), history.get("change", [])]).reshape(-1, 2)
        return HeatResult(case=self.case, plate=self.plate, temperature=self.temperature,
                          reference=self.reference, summary=summary, history=hist, out_dir=out)


class HeatPlate:
    """Section 5.1: a square plate, its top side hot, the others cold, to steady state;
    against the series solution (Eq. 15). Fig. 10 is its flowchart."""

    name = "heat_diffusion"
    golden = {"heat_plate": {"particles_per_side": 20}}
    """The bundled cases at the sizes the numbers guard runs them (scripts/golden.py)."""
    paper_figure = "Fig. 10"
    sections = SECTIONS
    renamed = (Renamed("numerics.t_max", "numerics.t_end"),
               Renamed("numerics.laplacian", "routines.cspm", lambda value, section: True,
                       value="cspm"))
    """Old spellings a case file may still use (README lists them)."""
    studies = ("convergence", "boundaries")
    """The studies of several runs this problem has (``pysph-edu study``)."""
    default = True
    """The problem of a case file that names none: the paper's first case."""
    python_routines = {"build_plate": (build_plate, "initial_conditions")}
    """Its routines of the flowchart written in Python (``pysph-edu explain``)."""
    public = {"HeatResult": HeatResult}
    """Its names in the package's namespace (``pysph_edu.HeatResult``)."""
    examples = {
        "": ("pysph-edu run heat_plate                       the paper's Sect. 5.1 -> "
             "out/heat_plate/",
             "pysph-edu run heat_plate --set kernel=wendland_quintic  a variant, in its own "
             "folder",
             "pysph-edu compare heat_plate --toggle cspm     one routine flipped, errors "
             "side by side"),
        "run": ("pysph-edu run heat_plate",
                "pysph-edu run heat_plate --set particles_per_side=90 --set "
                "kernel=lucy_quartic"),
        "flowchart": ("pysph-edu flowchart heat_plate --format svg --out slides",),
        "compare": ("pysph-edu compare heat_plate --toggle cspm",),
        "study": ("pysph-edu study convergence",
                  "pysph-edu study convergence --sizes 50,70,90 --kernels cubic_spline",
                  "pysph-edu study boundaries"),
        "sweep": ("pysph-edu sweep convergence                      (a bundled sweep)",
                  "pysph-edu sweep convergence --resume             (after Ctrl-C)"),
        "explain": ("pysph-edu explain build_plate",),
    }
    """The lines of ``pysph-edu --help`` (``""``) and its commands' help that use it."""
    demo = (DemoRun("heat_plate", "heat_plate", "5.1"),
            DemoRun("heat_plate_type2", "heat_plate", "5.1", {"boundary": "type2"},
                    {"boundary": "type2"}, beyond=True),
            DemoRun("heat_plate_cspm", "heat_plate", "5.1", {"cspm": True}, {"cspm": True},
                    beyond=True))
    """The runs of the demo and the figure book (figures.make_all), the first the case its
    studies start from."""

    def check(self, case: Case) -> None:
        check_case(case)

    def short(self, case: Case, steps: int) -> Case:
        n = case.numerics
        return case.with_(t_end=min(n.t_end, steps * n.dt))

    def start(self, case: Case) -> PlateRun:
        return PlateRun(case)

    def rebuild(self, case: Case, summary: dict[str, Any], arrays: dict[str, NDArray],
                folder: Path) -> HeatResult:
        plate = build_plate(case)
        shapes = {"temperature": (plate.n,), "reference": (plate.n_real,)}
        for key, shape in shapes.items():
            if arrays[key].shape != shape:
                raise ValueError(f"{key} is {arrays[key].shape}, the plate's {shape}")
        if arrays["history"].ndim != 2 or arrays["history"].shape[1] != 2:
            raise ValueError(f"history is {arrays['history'].shape}, not rows of (t, change)")
        return HeatResult(case=case, plate=plate, temperature=arrays["temperature"],
                          reference=arrays["reference"], summary=summary,
                          history=arrays["history"], out_dir=folder)

    def figures(self, result: Any, out: Path | None) -> list[Any]:
        """Fig. 9 (the steady field beside the series) and the map of the error."""
        return [plot_fig9(result, out and out / "fig9_heat_plate.png"),
                plot_error_map(result, out and out / "error_map.png")]

    def compare_figure(self, results: Sequence[tuple[str, Any]], path: Path | None) -> Any:
        return plot_compare_plate(results, path)

    def verdict(self, case: Case, summary: dict[str, Any]) -> dict[str, Any]:
        """Within when the mean |T_SPH - T_series| at steady state is below the steady rule's
        noise floor (:func:`pysph_edu.reference.stop_rule_floor`: the slowest mode the rule
        leaves behind, 0.0051 degC with the paper's numbers): the series is exact, and below
        that floor an error measures the stop rule, not the SPH."""
        num, geo, phys = case.numerics, case.geometry, case.physics
        floor = stop_rule_floor(num.steady_tolerance, num.dt, geo.plate_length, phys.diffusivity)
        steady = summary.get("stopped_by") == "accuracy"
        return verdict("mean_abs_error", summary.get("mean_abs_error") if steady else None,
                       floor, "the steady rule's noise floor eps L^2 / (2 pi^2 alpha dt), below "
                       "which the error measures the stop rule" if steady else
                       "the run stopped before steady state, where the series is the "
                       "reference", "degC")

    def report(self, summary: dict[str, Any]) -> Report:
        s = summary
        mx, my = s["max_abs_error_at"]
        nx, ny = s["min_abs_error_at"]
        lines = [
            f"case {s['case']}: {s['particles']} particles ({s['particles_per_side']} per "
            f"side), kernel {s['kernel']}, boundary {s['boundary']}, cspm {s['cspm']}",
            f"  stopped by {s['stopped_by']} at t = {s['t_end']:.5f} s after {s['steps']} "
            f"steps (paper: {s['paper_stop_time']} s; exact solution under the same rule: "
            f"{s['exact_stop_time']:.4f} s)",
            f"  against the series ({s['series_terms']} odd terms):",
            f"    largest |T_SPH - T_series|  {s['max_abs_error']:.4f} degC at ({mx:.4f}, "
            f"{my:.4f})",
            f"    smallest                    {s['min_abs_error']:.2e} degC at ({nx:.4f}, "
            f"{ny:.4f})",
            f"    mean {s['mean_abs_error']:.4f} degC, rms {s['rms_error']:.4f} degC, "
            f"relative (rms) {100 * s['relative_error']:.2f} %",
            f"  wall time {s['wall_time_s']:.2f} s (time loop {s['loop_time_s']:.2f} s, "
            f"{s['ns_per_pair_update']:.2f} ns per pair-update)"]
        return Report("series solution", f"max {s['max_abs_error']:.3f} degC, mean "
                      f"{s['mean_abs_error']:.4f} degC, stop {s['t_end']:.3f} s", lines)



PROBLEM = HeatPlate()
"""The plate, as the registry (:mod:`pysph_edu.problems`) finds it."""
