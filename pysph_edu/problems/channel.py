"""What the two channel flows share: water between two walls, periodic along the flow.

Morris, Fox & Zhu (1997, J. Comput. Phys. 136:214, sect. 5) verified the laminar
viscosity of Eq. (14) on two flows that have a series solution: Poiseuille flow (a
body force F along x between walls at rest) and Couette flow (the upper wall set
moving at V0 at t = 0). Both are here one case: the
start-up flow from rest between y = 0 and y = L with a force F and an upper wall
moving at V (:func:`pysph_edu.reference.channel_velocity`). The channel is periodic
in x over ``particles_along`` spacings (sph_boundaries::periodic_image), its walls are
type II layers (Adami et al. 2012) with the no-slip velocity of the wall they stand
for, and every other routine is the tank's (:mod:`.tank`).

Compared at ``output.figure_times``: the loop stops at each of them, and the largest
|v_x - v_series| over the fluid particles, in v0 (the steady profile's largest speed),
is that time's error.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._fortran import KERNEL_IDS, KIND_REAL, KIND_VIRTUAL_II, core, note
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
from ..plotting_fluid import plot_channel_profiles
from ..reference import channel_steady_speed, channel_velocity
from .base import Report, verdict


@dataclass(frozen=True)
class ChannelGeometry:
    width: float = spec(1.0e-3, "m", "distance L between the two walls", length, "1e-6 to 1e6")
    particles_across: int = spec(20, "", "fluid particles across the channel: "
                                 "dx = width / particles_across",
                                 lambda v: 4 <= v <= 1000, "4 to 1000")
    particles_along: int = spec(16, "", "fluid particles along the periodic length (the "
                                "box is particles_along dx long: at least 3 times the support "
                                "radius plus the skin)", lambda v: 3 <= v <= 10000, "3 to 10000")


@dataclass(frozen=True)
class ChannelPhysics:
    rho0: float = spec(1000.0, "kg/m^3", "density at rest", positive, "> 0")
    viscosity: float = spec(1.0e-6, "m^2/s", "kinematic viscosity nu (Morris term)", positive,
                            "> 0")
    body_force: float = spec(0.0, "m/s^2", "body force F along the channel (Poiseuille)",
                             lambda v: abs(v) <= 1e6, "-1e6 to 1e6")
    wall_speed: float = spec(0.0, "m/s", "speed V of the upper wall along the channel, from "
                             "t = 0 (Couette)", lambda v: abs(v) <= 1e6, "-1e6 to 1e6")
    sound_speed_factor: float = spec(100.0, "", "c0 = factor * v0, v0 the steady profile's "
                                     "largest speed (100: Mach 0.01)",
                                     lambda v: 1.0 <= v <= 1e6, "1 to 1e6")
    gamma: float = spec(7.0, "", "exponent of the Tait equation (Eq. 8)",
                        lambda v: 1.0 <= v <= 10.0, "1 to 10")


SECTIONS: dict[str, type] = {
    "case": CaseInfo,
    "geometry": ChannelGeometry,
    "physics": ChannelPhysics,
    "numerics": FluidNumerics,
    "output": FluidOutput,
    "routines": FluidRoutines,
}
"""The sections of a channel's case file (numerics, output and routines: a tank's)."""


def spacing(case: Case) -> float:
    return case.geometry.width / case.geometry.particles_across


def reference_speed(case: Case) -> float:
    """v0: the largest speed of the steady profile (F L^2 / 8 nu for Poiseuille, V for
    Couette)."""
    g, p = case.geometry, case.physics
    return channel_steady_speed(g.width, p.viscosity, p.body_force, p.wall_speed)


def check_channel(case: Case) -> None:
    """Rules of a channel's case that involve several keys."""
    g, n, src = case.geometry, case.numerics, case.source
    if reference_speed(case) <= 0:
        raise CaseError(f"{src}: physics.body_force and physics.wall_speed are both 0: nothing "
                        "drives the flow; allowed: either of them nonzero")
    check_own_walls(case, "a channel's walls are type II layers and it has no gravity")
    reach = n.support_radius + n.skin
    if g.particles_along < 3 * reach:
        raise CaseError(f"{src}: geometry.particles_along = {g.particles_along}: the periodic "
                        f"box must be at least 3 (support_radius + skin) = {3 * reach:.4g} "
                        f"spacings long; allowed particles_along >= {math.ceil(3 * reach)}")
    steps = n.t_end / min(acoustic_dt(case), viscous_dt(case))
    if steps > 1e7:
        raise CaseError(f"{src}: numerics.t_end = {n.t_end!r}: about {steps:.3g} time steps; "
                        "allowed at most 1e7")
    if any(t < 0 for t in case.output.figure_times):
        raise CaseError(f"{src}: output.figure_times = {list(case.output.figure_times)!r}: "
                        "allowed times >= 0")


def sound_speed(case: Case) -> float:
    return case.physics.sound_speed_factor * reference_speed(case)


def acoustic_dt(case: Case) -> float:
    return case.numerics.courant * h_factor(case.numerics) * spacing(case) / sound_speed(case)


def viscous_dt(case: Case) -> float:
    """The viscous limit of the CFL step, 0.125 h^2 / nu (Morris et al. 1997)."""
    h = h_factor(case.numerics) * spacing(case)
    return 0.125 * h * h / case.physics.viscosity


def build_channel(case: Case) -> Tank:
    """Steps 1 and 2: the fluid at rest on the lattice ((i + 1/2) dx, (j + 1/2) dx) between
    y = 0 and y = L, periodic in x over particles_along dx, with rho0; the walls as layers of
    type II particles below y = 0 and above y = L, as many as the support reaches, the upper
    ones moving at the wall speed. A wall moving along itself is the same lattice at every
    instant, so its particles keep their places and carry the wall's velocity (what the
    no-slip condition and the continuity equation read)."""
    note("build_channel", "initial_conditions")
    geo, phys, num = case.geometry, case.physics, case.numerics
    dx = spacing(case)
    nx, ny = geo.particles_along, geo.particles_across
    xs = (np.arange(nx) + 0.5) * dx
    xx, yy = np.meshgrid(xs, (np.arange(ny) + 0.5) * dx, indexing="xy")
    x_fluid = np.column_stack([xx.ravel(), yy.ravel()])
    r_cut = support_factor(num.kernel) * h_factor(num) * dx
    layers = math.ceil(r_cut / dx - 1e-9)
    depth = (np.arange(layers) + 0.5) * dx
    below = np.array([(x, -d) for d in depth for x in xs])
    above = np.array([(x, geo.width + d) for d in depth for x in xs])
    x_wall = np.vstack([below, above])
    n_fluid, n_wall = x_fluid.shape[0], x_wall.shape[0]
    x = np.ascontiguousarray(np.vstack([x_fluid, x_wall]))
    v = np.zeros_like(x)
    v[n_fluid + below.shape[0]:, 0] = phys.wall_speed
    rho = np.full(x.shape[0], phys.rho0)
    kind = np.concatenate([np.full(n_fluid, KIND_REAL, dtype=np.int8),
                           np.full(n_wall, KIND_VIRTUAL_II, dtype=np.int8)])
    normals = np.array([[0.0, 1.0], [0.0, -1.0]]).T.copy(order="F")
    offsets = np.array([0.0, -geo.width])
    return Tank(x=x, v=v, rho=rho, p=np.zeros(x.shape[0]), m=rho * dx * dx, kind=kind,
                n_fluid=n_fluid, dx=dx, planes=(normals, offsets),
                period=np.array([nx * dx, 0.0]))


def channel_constants(case: Case, dx: float) -> Constants:
    """h, c0 = factor v0, Tait's B, the body force along x (also in the walls' pressure,
    Adami et al.'s (g - a_w) . X_wf) and the switches."""
    p, n = case.physics, case.numerics
    h = h_factor(n) * dx
    c0 = sound_speed(case)
    b = float(core.tait_b(rho0=p.rho0, c0=c0, gamma=p.gamma))
    force = np.array([p.body_force, 0.0])
    w0, _ = kernel(n.kernel, np.zeros(1), h, 2)
    acting = force if case.routines.external_forces else np.zeros(2)
    on, body = switches(case, force)
    return Constants(h=h, r_cut=support_factor(n.kernel) * h, c0=c0, b=b, g=acting, g_body=body,
                     switches=on, w_self=float(w0[0]), kernel_id=KERNEL_IDS[n.kernel],
                     lj_d=0.0, lj_r0=0.0)


def profile_errors(case: Case, t: float, y: NDArray, vx: NDArray) -> tuple[float, float]:
    """The largest and the rms |v_x - v_series(y, t)| over the fluid particles, in v0."""
    g, p = case.geometry, case.physics
    exact = channel_velocity(y, t, g.width, p.viscosity, p.body_force, p.wall_speed)
    err = np.abs(vx - exact) / reference_speed(case)
    return float(err.max()), float(np.sqrt(np.mean(err**2)))


CHANNEL_TOLERANCE = 0.005
"""The channels' bar, in v0 (scripts/validate_channels.py checks it at 40 across)."""


class ChannelRun(TankRun):
    """A tank's run with the channel's box, its histories, and a stop at every compared
    time (the error there is taken at that instant)."""

    def __init__(self, case: Case) -> None:
        super().__init__(case)
        n_times = len(case.output.figure_times)
        self.compared_errors = [math.nan] * n_times
        self.compared_rms = [math.nan] * n_times
        self.record_every = 10

    def scalars(self) -> dict[str, Any]:
        return {**super().scalars(), "compared_errors": self.compared_errors,
                "compared_rms": self.compared_rms}

    def restore(self, scalars: dict[str, Any]) -> None:
        super().restore(scalars)
        self.compared_errors = [float(v) for v in self.compared_errors]
        self.compared_rms = [float(v) for v in self.compared_rms]

    def stop_time(self) -> float:
        later = [t for t in self.case.output.figure_times if t > self.t + 1e-12]
        return float(min([self.case.numerics.t_end, *later]))

    def box(self) -> NDArray:
        geo, margin = self.case.geometry, 4.0 * self.tank.dx
        return np.array([-margin, self.tank.period[0] + margin, -margin, geo.width + margin])

    def history_row(self) -> dict[str, float]:
        tank, nf = self.tank, self.tank.n_fluid
        y, vx = tank.x[:nf, 1], tank.v[:nf, 0]
        centre = np.abs(y - 0.5 * self.case.geometry.width) < 0.5 * tank.dx + 1e-12
        error, _ = profile_errors(self.case, self.t, y, vx)
        return {"t": self.t,
                "kinetic_energy": float(0.5 * np.sum(tank.m[:nf, None] * tank.v[:nf]**2)),
                "centre_velocity": float(vx[centre].mean()) if centre.any() else math.nan,
                "velocity_error": error,
                "density_deviation": float(np.abs(tank.rho[:nf] / self.case.physics.rho0
                                                  - 1.0).max())}

    def frame(self) -> dict[str, Any]:
        """A tank's frame, with each fluid particle's v_x, and the error at this time."""
        fr = super().frame()
        nf = self.tank.n_fluid
        fr["vx"] = self.tank.v[:nf, 0].copy()
        times = list(self.case.output.figure_times)
        k = min(range(len(times)), key=lambda i: abs(times[i] - self.t))
        if abs(times[k] - self.t) <= 1e-9 * max(1.0, self.t):
            self.compared_errors[k], self.compared_rms[k] = profile_errors(
                self.case, self.t, self.tank.x[:nf, 1], fr["vx"])
        return fr

    def compare(self, history: dict[str, NDArray]) -> tuple[dict[str, Any], dict[str, NDArray]]:
        case = self.case
        times = list(case.output.figure_times)
        done = [k for k, e in enumerate(self.compared_errors) if e == e]
        nf = self.tank.n_fluid
        final, final_rms = profile_errors(case, self.t, self.tank.x[:nf, 1], self.tank.v[:nf, 0])
        worst = max((self.compared_errors[k] for k in done), default=math.nan)
        return {
            "reference_speed_v0": reference_speed(case),
            "reynolds_number": reference_speed(case) * case.geometry.width
            / case.physics.viscosity,
            "compared_times": [times[k] for k in done],
            "velocity_errors_rel": [self.compared_errors[k] for k in done],
            "velocity_rms_errors_rel": [self.compared_rms[k] for k in done],
            "max_velocity_error_rel": worst,
            "final_velocity_error_rel": final,
            "final_velocity_rms_error_rel": final_rms,
            "density_deviation_max": float(np.nanmax(history["density_deviation"]))
            if "density_deviation" in history else math.nan,
        }, {}

    def about(self) -> str:
        tank, cst, case = self.tank, self.cst, self.case
        dt = min(acoustic_dt(case), viscous_dt(case))
        return (f"{tank.n_fluid} fluid + {tank.n - tank.n_fluid} wall particles, "
                f"{case.geometry.particles_across} across, h = {cst.h:.4g} m, c0 = "
                f"{cst.c0:.4g} m/s, v0 = {reference_speed(case):.4g} m/s, Re = "
                f"{reference_speed(case) * case.geometry.width / case.physics.viscosity:.3g}, "
                f"dt {dt:.3g} s (acoustic {acoustic_dt(case):.3g}, viscous "
                f"{viscous_dt(case):.3g}), about {case.numerics.t_end / dt:,.0f} steps")


class ChannelProblem(TankProblem):
    """What Poiseuille and Couette flow share (each adds its name and its rule)."""

    name = "channel"
    paper_figure = "Eq. (14)"
    sections = SECTIONS
    renamed = ()
    exports = ()

    def check(self, case: Case) -> None:
        check_channel(case)

    def build(self, case: Case) -> Tank:
        return build_channel(case)

    def constants(self, case: Case, dx: float) -> Constants:
        return channel_constants(case, dx)

    def short(self, case: Case, steps: int) -> Case:
        step = min(acoustic_dt(case), viscous_dt(case))
        return case.with_(t_end=min(case.numerics.t_end, steps * step))

    def start(self, case: Case) -> ChannelRun:
        return ChannelRun(case)

    def verdict(self, case: Case, summary: dict[str, Any]) -> dict[str, Any]:
        """Within when the largest error over the compared times is at most 0.5 % of v0: the
        series is exact (to 1e-6 v0 as summed), so the tolerance is the verification's bar,
        set beside a research code's (PySPH's own poiseuille: 0.67 % at 60 across)."""
        return verdict("max_velocity_error_rel", summary.get("max_velocity_error_rel"),
                       CHANNEL_TOLERANCE, "the verification's bar for an exact series (PySPH's "
                       "own poiseuille: 0.67 % at 60 across)", "%")

    def figures(self, result: Any, out: Path | None) -> list[Any]:
        """The velocity profiles over the series at the compared times."""
        return [plot_channel_profiles(result, out and out / f"{self.name}_profiles.png")]

    def compare_figure(self, results: Sequence[tuple[str, Any]], path: Path | None) -> Any:
        return plot_channel_profiles(results[0][1], path) if results else None

    def report(self, summary: dict[str, Any]) -> Report:
        s = summary
        times = ", ".join(f"{t:g}" for t in s.get("compared_times", []))
        errors = ", ".join(f"{100 * e:.2f}" for e in s.get("velocity_errors_rel", []))
        lines = [
            f"case {s['case']}: {s['particles']} fluid + {s['virtual_particles']} wall particles "
            f"(dx = {s['dx']:.4g} m), kernel {s['kernel']}, {s['integrator']}, Re = "
            f"{s['reynolds_number']:.3g}, v0 = {s['reference_speed_v0']:.4g} m/s",
            f"  t = {s['t_end']:.4f} s after {s['steps']} steps ({s['stopped_by']})",
            f"  against the series: largest |v - v_series| / v0 at t = {times} s: {errors} %; "
            f"largest {100 * s['max_velocity_error_rel']:.3f} %",
            f"  at the end: largest {100 * s['final_velocity_error_rel']:.3f} %, rms "
            f"{100 * s['final_velocity_rms_error_rel']:.3f} %; density within "
            f"{100 * s['density_deviation_max']:.3g} % of rho0",
            self.speed_line(s)]
        return Report("series", f"max {100 * s['max_velocity_error_rel']:.2f} % of v0", lines)
