"""The Taylor-Green vortex: a periodic array of vortices decaying by viscosity alone.

In the box [0, L)^2, periodic in both directions (sph_boundaries::periodic_image), the
exact solution of the Navier-Stokes equations (Taylor & Green 1937; the setting of PySPH's
``taylor_green`` example: L = 1 m, U = 1 m/s, Re = U L / nu = 100, c0 = 10 U) is

    u = -U e^(bt) cos(2 pi x / L) sin(2 pi y / L),   v = U e^(bt) sin(2 pi x / L) cos(2 pi y / L),
    p = -rho0 U^2 e^(2bt) (cos(4 pi x / L) + cos(4 pi y / L)) / 4,   b = -8 pi^2 nu / L^2.

The particles start on the lattice with that velocity, and the density of Eq. (8) inverted
for that pressure. The errors are PySPH's: the L1 error of the speed relative to the mean
exact speed, sum |(|v| - |v_exact|)| / sum |v_exact| at the particles' positions
(``l1_velocity_error``), and the largest speed against the exact decay U e^(bt)
(``max_speed_decay_error``). Everything else is the tank's (:mod:`.tank`): the same
routines, switched by the same [routines] flags (boundary_conditions: the periodic box).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._fortran import KERNEL_IDS, KIND_REAL, core, note
from ..case import Case, CaseError, CaseInfo, length, positive, spec
from ..fluid import (
    Constants,
    FluidNumerics,
    FluidOutput,
    FluidRoutines,
    Tank,
    TankProblem,
    TankRun,
    check_own_walls,
    h_factor,
    switches,
)
from ..kernels import kernel, support_factor
from ..plotting_fluid import plot_vortex_decay
from .base import Report, verdict


@dataclass(frozen=True)
class VortexGeometry:
    length: float = spec(1.0, "m", "side L of the periodic box", length, "1e-6 to 1e6")
    nx: int = spec(50, "", "particles along each side: dx = L / nx", lambda v: 8 <= v <= 2000,
                   "8 to 2000")


@dataclass(frozen=True)
class VortexPhysics:
    rho0: float = spec(1.0, "kg/m^3", "density at rest", positive, "> 0")
    velocity: float = spec(1.0, "m/s", "U, the vortices' largest speed at t = 0", positive,
                           "> 0")
    viscosity: float = spec(0.01, "m^2/s", "kinematic viscosity nu (Morris term): Re = U L / "
                            "nu", positive, "> 0")
    sound_speed_factor: float = spec(10.0, "", "c0 = factor * U (10: Mach 0.1, PySPH's)",
                                     lambda v: 1.0 <= v <= 1e4, "1 to 1e4")
    gamma: float = spec(7.0, "", "exponent of the Tait equation (Eq. 8)",
                        lambda v: 1.0 <= v <= 10.0, "1 to 10")


SECTIONS: dict[str, type] = {
    "case": CaseInfo,
    "geometry": VortexGeometry,
    "physics": VortexPhysics,
    "numerics": FluidNumerics,
    "output": FluidOutput,
    "routines": FluidRoutines,
}
"""The sections of the vortex's case file (numerics, output and routines: a tank's)."""


def viscosity(case: Case) -> float:
    return float(case.physics.viscosity)


def reynolds_number(case: Case) -> float:
    return case.physics.velocity * case.geometry.length / case.physics.viscosity


def decay_rate(case: Case) -> float:
    """b = -8 pi^2 nu / L^2: the velocity decays as e^(bt)."""
    return -8.0 * math.pi**2 * viscosity(case) / case.geometry.length**2


def exact_velocity(case: Case, x: NDArray, t: float) -> NDArray:
    """(u, v) of the vortex at the points x (n, 2) at time t."""
    k = 2.0 * math.pi / case.geometry.length
    amp = case.physics.velocity * math.exp(decay_rate(case) * t)
    return np.column_stack([-amp * np.cos(k * x[:, 0]) * np.sin(k * x[:, 1]),
                            amp * np.sin(k * x[:, 0]) * np.cos(k * x[:, 1])])


def exact_pressure(case: Case, x: NDArray, t: float) -> NDArray:
    k = 2.0 * math.pi / case.geometry.length
    p = case.physics
    return -p.rho0 * p.velocity**2 * math.exp(2.0 * decay_rate(case) * t) * (
        np.cos(2.0 * k * x[:, 0]) + np.cos(2.0 * k * x[:, 1])) / 4.0


def errors(case: Case, x: NDArray, v: NDArray, t: float) -> tuple[float, float]:
    """PySPH's two errors at time t: the L1 error of the speed, sum | |v| - |v_e| | / sum |v_e|,
    and the largest speed against the exact decay, | max |v| - U e^(bt) | / (U e^(bt))."""
    exact = np.linalg.norm(exact_velocity(case, x, t), axis=1)
    speed = np.linalg.norm(v, axis=1)
    l1 = float(np.abs(speed - exact).sum() / exact.sum())
    top = case.physics.velocity * math.exp(decay_rate(case) * t)
    return l1, float(abs(speed.max() - top) / top)


def spacing(case: Case) -> float:
    return case.geometry.length / case.geometry.nx


def sound_speed(case: Case) -> float:
    return case.physics.sound_speed_factor * case.physics.velocity


def acoustic_dt(case: Case) -> float:
    return case.numerics.courant * h_factor(case.numerics) * spacing(case) / \
        (sound_speed(case) + case.physics.velocity)


def check_vortex(case: Case) -> None:
    n, src = case.numerics, case.source
    check_own_walls(case, "the vortex has no walls and no gravity")
    reach = n.support_radius + n.skin
    if case.geometry.nx < 3 * reach:
        raise CaseError(f"{src}: geometry.nx = {case.geometry.nx}: the periodic box must be at "
                        f"least 3 (support_radius + skin) = {3 * reach:.4g} spacings; allowed "
                        f"nx >= {math.ceil(3 * reach)}")
    steps = n.t_end / acoustic_dt(case)
    if steps > 1e7:
        raise CaseError(f"{src}: numerics.t_end = {n.t_end!r}: about {steps:.3g} time steps; "
                        "allowed at most 1e7")


def build_vortex(case: Case) -> Tank:
    """Steps 1 and 2: the lattice ((i + 1/2) dx, (j + 1/2) dx) in the box, the exact velocity
    and the density of Eq. (8) inverted for the exact pressure, m = rho dx^2; no walls, the
    box periodic in both directions (with routines.boundary_conditions off: not periodic, a
    square of water in the void)."""
    note("build_vortex", "initial_conditions")
    geo, phys = case.geometry, case.physics
    dx = spacing(case)
    cells = (np.arange(geo.nx) + 0.5) * dx
    xx, yy = np.meshgrid(cells, cells, indexing="xy")
    x = np.ascontiguousarray(np.column_stack([xx.ravel(), yy.ravel()]))
    cst = vortex_constants(case, dx)
    rho = core.tait_density(p=exact_pressure(case, x, 0.0), rho0=phys.rho0, b=cst.b,
                            gamma=phys.gamma)
    v = np.ascontiguousarray(exact_velocity(case, x, 0.0))
    n = x.shape[0]
    box = geo.length if case.routines.boundary_conditions else 0.0
    return Tank(x=x, v=v, rho=rho, p=np.zeros(n), m=rho * dx * dx,
                kind=np.full(n, KIND_REAL, dtype=np.int8), n_fluid=n, dx=dx,
                # no wall: one plane y = -1e30 that nothing is ever behind (the loop's
                # penetration measure and particles_outside read planes)
                planes=(np.array([[0.0], [1.0]], order="F"), np.array([-1e30])),
                period=np.array([box, box]))


def vortex_constants(case: Case, dx: float) -> Constants:
    """h, c0 = factor U, Tait's B; no body force."""
    p, n = case.physics, case.numerics
    h = h_factor(n) * dx
    c0 = sound_speed(case)
    b = float(core.tait_b(rho0=p.rho0, c0=c0, gamma=p.gamma))
    w0, _ = kernel(n.kernel, np.zeros(1), h, 2)
    on, body = switches(case, np.zeros(2))
    on["type2_walls"] = False  # the box has no wall particles whose state to set (step 2 is
    #                            its periodicity, routines.boundary_conditions)
    return Constants(h=h, r_cut=support_factor(n.kernel) * h, c0=c0, b=b, g=np.zeros(2),
                     g_body=body, switches=on, w_self=float(w0[0]),
                     kernel_id=KERNEL_IDS[n.kernel], lj_d=0.0, lj_r0=0.0)


class VortexRun(TankRun):
    """A tank's run in the periodic box, with the vortex's histories and errors."""

    def box(self) -> NDArray:
        side, margin = self.case.geometry.length, 4.0 * self.tank.dx
        return np.array([-margin, side + margin, -margin, side + margin])

    def history_row(self) -> dict[str, float]:
        tank = self.tank
        l1, decay = errors(self.case, tank.x, tank.v, self.t)
        return {"t": self.t,
                "kinetic_energy": float(0.5 * np.sum(tank.m[:, None] * tank.v**2)),
                "max_speed": float(np.linalg.norm(tank.v, axis=1).max()),
                "l1_velocity_error": l1, "max_speed_decay_error": decay,
                "density_deviation": float(np.abs(tank.rho / self.case.physics.rho0
                                                  - 1.0).max())}

    def about(self) -> str:
        tank, cst, case = self.tank, self.cst, self.case
        dt = acoustic_dt(case)
        return (f"{tank.n_fluid} particles ({case.geometry.nx} per side), h = {cst.h:.4g} m, c0 "
                f"= {cst.c0:.4g} m/s, Re = {reynolds_number(case):g}, nu = "
                f"{viscosity(case):.4g} m^2/s, dt {dt:.3g} s, about "
                f"{case.numerics.t_end / dt:,.0f} steps")

    def compare(self, history: dict[str, NDArray]) -> tuple[dict[str, Any], dict[str, NDArray]]:
        case, tank = self.case, self.tank
        l1, decay = errors(case, tank.x, tank.v, self.t)
        e0 = 0.5 * case.physics.rho0 * case.physics.velocity**2 * case.geometry.length**2 / 2
        ke = float(0.5 * np.sum(tank.m[:, None] * tank.v**2))
        return {"l1_velocity_error": l1, "max_speed_decay_error": decay,
                "kinetic_energy_ratio_to_exact": ke / (e0 * math.exp(2 * decay_rate(case)
                                                                     * self.t)),
                "reynolds_number": reynolds_number(case),
                "density_deviation_max": float(np.nanmax(history["density_deviation"]))
                if "density_deviation" in history else math.nan}, {}


class TaylorGreen(TankProblem):
    """The decaying Taylor-Green vortex in a periodic box, against its exact solution."""

    name = "taylor_green"
    golden = {"taylor_green": {"nx": 16, "t_end": 0.1}}
    """The bundled case at the size the numbers guard runs it (scripts/golden.py)."""
    paper_figure = "Eq. (14)"
    sections = SECTIONS
    renamed = ()
    exports = ()

    def check(self, case: Case) -> None:
        check_vortex(case)

    def build(self, case: Case) -> Tank:
        return build_vortex(case)

    def constants(self, case: Case, dx: float) -> Constants:
        return vortex_constants(case, dx)

    def short(self, case: Case, steps: int) -> Case:
        return case.with_(t_end=min(case.numerics.t_end, steps * acoustic_dt(case)))

    def start(self, case: Case) -> VortexRun:
        return VortexRun(case)

    def verdict(self, case: Case, summary: dict[str, Any]) -> dict[str, Any]:
        """Within when the L1 error of the speed is at most 0.02, what PySPH 1.0b2's best
        scheme (EDAC) gives at nx = 50 and t = 2 (the vortex is exact: the bar is a research
        code's, measured on this machine by benchmarks/bench_exact_peer.py)."""
        return verdict("l1_velocity_error", summary.get("l1_velocity_error"), 0.02,
                       "PySPH 1.0b2's EDAC at nx = 50, t = 2 (the exact vortex has no "
                       "uncertainty of its own)")

    def figures(self, result: Any, out: Path | None) -> list[Any]:
        """The largest speed's decay against the exact one, and the error field at the end."""
        return [plot_vortex_decay(result, exact_velocity,
                                  out and out / "taylor_green_decay.png")]

    def compare_figure(self, results: Sequence[tuple[str, Any]], path: Path | None) -> Any:
        return plot_vortex_decay(results[0][1], exact_velocity, path) if results else None

    def report(self, summary: dict[str, Any]) -> Report:
        s = summary
        lines = [
            f"case {s['case']}: {s['particles']} particles (dx = {s['dx']:.4g} m), kernel "
            f"{s['kernel']}, {s['integrator']}, h = {s['h']:.4g} m, c0 = {s['c0']:.4g} m/s",
            f"  t = {s['t_end']:.4f} s after {s['steps']} steps ({s['stopped_by']})",
            f"  against the exact vortex (PySPH's errors): L1 of the speed "
            f"{s['l1_velocity_error']:.4f}, largest speed against the exact decay "
            f"{s['max_speed_decay_error']:.4f}; kinetic energy / exact "
            f"{s['kinetic_energy_ratio_to_exact']:.4f}; density within "
            f"{100 * s['density_deviation_max']:.3g} % of rho0",
            self.speed_line(s)]
        return Report("exact vortex", f"L1 {s['l1_velocity_error']:.4f}, decay error "
                      f"{s['max_speed_decay_error']:.4f}", lines)


PROBLEM = TaylorGreen()
"""The Taylor-Green vortex, as the registry (:mod:`pysph_edu.problems`) finds it."""
