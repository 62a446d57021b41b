"""A heated rod: a new problem in one file, built on pysph-edu's public API.

A rod of length L starts at T0; from t = 0 its ends are held at T_left and
T_right. The heat equation dT/dt = alpha d2T/dx2 (the paper's Eq. 11 in one
dimension) has the Fourier series solution

    T(x, t) = T_left + (T_right - T_left) x / L
              + sum_n b_n sin(n pi x / L) exp(-alpha (n pi / L)^2 t),
    b_n = 2 / (n pi) [(T0 - T_left) (1 - (-1)^n) + (T_right - T_left) (-1)^n],

which the run compares with at its end. Every stage is a routine of the
package's Fortran core: the search (step 3), the kernel (5), the Laplacian's
weights (the consistent one, or Eq. 13), the mirrored ends (2), the energy
equation (9) and the explicit Euler step (11).

A case file names it with ``problem = "rod.py:HeatedRod"`` (this file, beside it).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pysph_edu._fortran import KERNEL_IDS, KIND_REAL, KIND_VIRTUAL_II, check, core, note
from pysph_edu.case import (
    FIXED_LOOP,
    FIXED_PAIRS,
    FIXED_STARTS,
    MOST_STEPS,
    Case,
    CaseInfo,
    positive,
    spec,
    temperature,
)
from pysph_edu.errors import CaseError
from pysph_edu.kernels import support_factor
from pysph_edu.plotting import save_figure, subplots
from pysph_edu.problems import Report, RunBase
from pysph_edu.problems.base import verdict
from pysph_edu.progress import StageClock
from pysph_edu.search import neighbour_lists, pair_list

# ------------------------------------------------------------------ the case file's sections


@dataclass(frozen=True)
class Geometry:
    length: float = spec(1.0, "m", "length L of the rod", positive, "> 0")
    particles: int = spec(40, "", "real particles along the rod", lambda v: 8 <= v <= 100000,
                          "8 to 100000")


@dataclass(frozen=True)
class Physics:
    diffusivity: float = spec(1.0, "m^2/s", "thermal diffusivity alpha", positive, "> 0")
    initial_temperature: float = spec(0.0, "degC", "T0 of the rod at t = 0", temperature,
                                      "-273.15 to 1e6")
    t_left: float = spec(100.0, "degC", "temperature held at x = 0", temperature,
                         "-273.15 to 1e6")
    t_right: float = spec(0.0, "degC", "temperature held at x = L", temperature,
                          "-273.15 to 1e6")


@dataclass(frozen=True)
class Numerics:
    kernel: str = spec("cubic_spline", "", "smoothing function W", choices=tuple(KERNEL_IDS))
    h_factor: float = spec(1.3, "dx", "smoothing length h in particle spacings",
                           lambda v: 1.0 <= v <= 3.0, "1 to 3")
    laplacian: str = spec("consistent", "", "the Laplacian: second-order consistent, or "
                          "Eq. (13) (brookshaw)", choices=("consistent", "brookshaw"))
    dt: float = spec(5e-5, "s", "time step", positive, "> 0, at most the stability limit")
    t_end: float = spec(0.05, "s", "simulated time at the end of the run", positive, "> 0")
    series_terms: int = spec(2000, "", "terms of the reference series",
                             lambda v: 1 <= v <= 100000, "1 to 100000")


@dataclass(frozen=True)
class Output:
    every: int = spec(200, "steps", "write a snapshot every this many steps", positive, ">= 1")
    format: str = spec("npz", "", "snapshot files (npz: a 1-D rod has no VTK cells)",
                       choices=("npz",))


@dataclass(frozen=True)
class Routines:
    initial_conditions: bool = spec(True, "", "step 1: the particles", fixed=FIXED_STARTS)
    boundary_conditions: bool = spec(True, "", "step 2: the mirrored ends (off: insulated "
                                     "cut ends)")
    neighbour_search: bool = spec(True, "", "step 3: pair search", fixed=FIXED_PAIRS)
    kernel_definition: bool = spec(True, "", "step 5: kernel values", fixed="the Laplacian's "
                                   "weights are the kernel's")
    energy_equation: bool = spec(True, "", "step 9: dT/dt = alpha d2T/dx2")
    time_integration: bool = spec(True, "", "step 11: explicit Euler", fixed=FIXED_LOOP)
    output: bool = spec(True, "", "step 12: snapshots")


# ------------------------------------------------------------------ the reference


def rod_series(x: NDArray, t: float, case: Case) -> NDArray:
    """The Fourier series of the module's docstring at positions ``x`` and time ``t``."""
    p, big_l = case.physics, case.geometry.length
    n = np.arange(1, case.numerics.series_terms + 1)
    sign = (-1.0) ** n
    b = 2.0 / (n * math.pi) * ((p.initial_temperature - p.t_left) * (1 - sign)
                               + (p.t_right - p.t_left) * sign)
    decay = np.exp(-p.diffusivity * (n * math.pi / big_l) ** 2 * t)
    modes = np.sin(np.outer(x, n) * math.pi / big_l) @ (b * decay)
    return p.t_left + (p.t_right - p.t_left) * x / big_l + modes


# ------------------------------------------------------------------ the run


@dataclass
class RodResult:
    case: Case
    x: NDArray
    temperature: NDArray
    reference: NDArray
    summary: dict[str, Any]
    history: dict[str, NDArray] = field(default_factory=dict)
    out_dir: Path | None = None


def build_rod(case: Case) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Step 1 and 2: real particles at (i + 1/2) dx, and beyond each end the mirror images of
    the real ones that the support reaches. Returns x (n, 1), kind, mirror (1-based), t_wall."""
    note("build_rod", "initial_conditions")
    n, big_l = case.geometry.particles, case.geometry.length
    dx = big_l / n
    x = (np.arange(n) + 0.5) * dx
    reach = math.ceil(support_factor(case.numerics.kernel) * case.numerics.h_factor)
    left, right = np.arange(reach), n - 1 - np.arange(reach)
    if not case.routines.boundary_conditions:
        left = right = np.zeros(0, dtype=int)
    ghosts = np.concatenate([-x[left], 2 * big_l - x[right]])
    mirror = np.concatenate([left, right]) + 1
    t_wall = np.concatenate([np.full(left.size, case.physics.t_left),
                             np.full(right.size, case.physics.t_right)])
    kind = np.concatenate([np.full(n, KIND_REAL), np.full(ghosts.size, KIND_VIRTUAL_II)])
    return (np.ascontiguousarray(np.concatenate([x, ghosts])[:, None]), kind.astype(np.int8),
            mirror.astype(np.int32), t_wall)


class RodRun(RunBase):
    """One run of the rod, a step at a time: 2 the mirrored ends, 9 the energy equation,
    11 the explicit Euler step."""

    record_every = 20

    def __init__(self, case: Case) -> None:
        super().__init__(case, case.numerics.t_end, case.numerics.dt)
        num, n = case.numerics, case.geometry.particles
        self.x, self._kind, self.mirror, self.t_wall = build_rod(case)
        self.n_real, dx = n, case.geometry.length / n
        volume = np.full(self.x.shape[0], dx)
        h = num.h_factor * dx
        pair_i, pair_j = pair_list(self.x, support_factor(num.kernel) * h, "grid")   # 3
        self.lists = neighbour_lists(pair_i, pair_j, n)
        w, f, status = core.neighbour_kernels(id=KERNEL_IDS[num.kernel], x=self.x.T, h=h,
                                              start=self.lists.start,
                                              neighbour=self.lists.neighbour)     # 5
        check("neighbour_kernels", status)
        if num.laplacian == "consistent":
            self.c, status = core.consistent_laplacian_weights(
                x=self.x.T, v=volume, h=h, start=self.lists.start,
                neighbour=self.lists.neighbour, w=w)
        else:  # Eq. (13)
            self.c, status = core.laplacian_weights(v=volume, start=self.lists.start,
                                                    neighbour=self.lists.neighbour, f=f)
        check("laplacian weights", status)
        limit, status = core.diffusion_dt_limit(alpha=case.physics.diffusivity,
                                                start=self.lists.start, c=self.c)
        check("diffusion_dt_limit", status)
        self.dt_limit = float(limit)
        if num.dt > self.dt_limit:
            raise CaseError(f"{case.source}: numerics.dt = {num.dt!r}: allowed at most the "
                            f"stability limit {self.dt_limit:.4g} s at {n} particles")
        self.temperature = np.full(self.x.shape[0], case.physics.initial_temperature)
        self.t_real = self.temperature[:n]  # a view: explicit_euler updates it in place
        self.max_steps = int(math.ceil(num.t_end / num.dt - 1e-9))

    @property
    def kind(self) -> NDArray:
        return self._kind

    def carried(self) -> dict[str, NDArray]:
        return {"temperature": self.temperature}

    def done(self) -> bool:
        return self.step >= self.max_steps

    def advance(self, clock: StageClock) -> None:
        r, alpha, dt = self.case.routines, self.case.physics.diffusivity, self.dt
        self.step += 1
        if self.mirror.size:  # 2 boundary conditions: the ends held by odd mirror images
            ghosts, status = core.mirror_temperature(t=self.t_real, mirror=self.mirror,
                                                     t_wall=self.t_wall,
                                                     corner=np.zeros(self.mirror.size, bool))
            check("mirror_temperature", status)
            self.temperature[self.n_real:] = ghosts
        clock.lap("boundaries")
        lap, status = core.laplacian(a_field=self.temperature, start=self.lists.start,
                                     neighbour=self.lists.neighbour, c=self.c)      # 9
        check("laplacian", status)
        rate = core.temperature_rate(alpha=alpha, lap=lap) if r.energy_equation else \
            np.zeros_like(lap)
        clock.lap("energy")
        core.explicit_euler(dt=dt, rate=rate, q=self.t_real)                        # 11
        self.t = self.step * dt
        clock.lap("integration")

    def snapshot(self) -> dict[str, NDArray]:
        return {"x": self.x, "temperature": self.temperature, "kind": self._kind}

    def summary(self, loop_time: float, steps_run: int) -> dict[str, Any]:
        return {"particles": self.n_real, "dt": self.dt, "dt_limit": self.dt_limit,
                "laplacian": self.case.numerics.laplacian}

    def final_arrays(self, history: dict[str, NDArray]) -> dict[str, NDArray]:
        return {"x": self.x, "kind": self._kind, "temperature": self.temperature,
                "t": np.array(self.t)}

    def compare(self, history: dict[str, NDArray]) -> tuple[dict[str, Any], dict[str, NDArray]]:
        x, t_sph = self.x[: self.n_real, 0], self.t_real
        self.reference = rod_series(x, self.t, self.case)
        err = t_sph - self.reference
        return ({"reference": "Fourier series of the heated rod",
                 "max_abs_error": float(np.abs(err).max()),
                 "mean_abs_error": float(np.abs(err).mean()),
                 "rms_error": float(np.sqrt(np.mean(err**2)))},
                {"reference": self.reference, "error": err})

    def result(self, summary: dict[str, Any], history: dict[str, NDArray],
               frames: list[dict[str, Any]], out: Path | None) -> RodResult:
        return RodResult(case=self.case, x=self.x[: self.n_real, 0],
                         temperature=self.t_real.copy(), reference=self.reference,
                         summary=summary, history=history, out_dir=out)


# ------------------------------------------------------------------ the problem


class HeatedRod:
    """A heated rod: 1-D heat conduction between two held ends, against its Fourier series."""

    name = "heated_rod"
    paper_figure = "Fig. 10 (in 1-D)"
    sections = {"case": CaseInfo, "geometry": Geometry, "physics": Physics,
                "numerics": Numerics, "output": Output, "routines": Routines}

    def check(self, case: Case) -> None:
        n = case.numerics
        if n.dt > n.t_end or n.t_end / n.dt > MOST_STEPS:
            raise CaseError(f"{case.source}: numerics.dt = {n.dt!r}: allowed at most t_end = "
                            f"{n.t_end!r}, and at most {MOST_STEPS:.0e} steps")

    def short(self, case: Case, steps: int) -> Case:
        return case.with_(t_end=min(case.numerics.t_end, steps * case.numerics.dt))

    def start(self, case: Case) -> RodRun:
        return RodRun(case)

    def rebuild(self, case: Case, summary: dict[str, Any], arrays: dict[str, NDArray],
                folder: Path) -> RodResult:
        n = case.geometry.particles
        return RodResult(case=case, x=arrays["x"][:n, 0], temperature=arrays["temperature"][:n],
                         reference=arrays["reference"], summary=summary, out_dir=folder)

    def figures(self, result: RodResult, out: Path | None) -> list[Any]:
        """The temperature along the rod beside its series, and the error."""
        fig, (ax, ax_err) = subplots(1, 2, figsize=(10, 4))
        ax.plot(result.x, result.reference, "k-", label="Fourier series")
        ax.plot(result.x, result.temperature, "o", ms=3, label="SPH")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("T (°C)")
        ax.set_title(f"t = {result.summary['t_end']:.4g} s")
        ax.legend()
        ax_err.plot(result.x, result.temperature - result.reference, ".-")
        ax_err.set_xlabel("x (m)")
        ax_err.set_ylabel("T_SPH − T_series (°C)")
        ax_err.set_title(f"max |error| {result.summary['max_abs_error']:.3g} °C")
        return [save_figure(fig, out and out / "rod.png")]

    def compare_figure(self, results: Sequence[tuple[str, Any]], path: Path | None) -> Any:
        fig, ax = subplots(figsize=(6, 4))
        for label, r in results:
            ax.plot(r.x, r.temperature - r.reference, ".-", label=label)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("T_SPH − T_series (°C)")
        ax.legend()
        return save_figure(fig, path)

    def verdict(self, case: Case, summary: dict[str, Any]) -> dict[str, Any]:
        """Within when the largest error is at most 0.5 % of the ends' temperature difference:
        the series is exact, so the tolerance is a verification's bar (the channel flows'),
        not a number fitted to a run."""
        p = case.physics
        bar = 0.005 * max(abs(p.t_left - p.t_right), abs(p.t_left - p.initial_temperature))
        return verdict("max_abs_error", summary.get("max_abs_error"), bar,
                       "0.5 % of the ends' temperature difference, the bar of an exact series",
                       "degC")

    def report(self, summary: dict[str, Any]) -> Report:
        s = summary
        line = (f"max {s['max_abs_error']:.3g} degC, mean {s['mean_abs_error']:.3g} degC at "
                f"t = {s['t_end']:.4g} s")
        return Report("Fourier series", line,
                      [f"case {s['case']}: {s['particles']} particles, {s['laplacian']} "
                       f"Laplacian, dt = {s['dt']:g} s (limit {s['dt_limit']:.3g} s)",
                       f"  against the Fourier series: {line}"])
