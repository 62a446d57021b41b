"""Sections 5.2 and 5.3: the still tank and the dam break, the loop of Figs. 13 and 15.

``build_tank`` is steps 1 and 2 of the flowchart (Fig. 8), ``evaluate`` steps 2
to 10 at one state, and :class:`TankRun` one pass of the loop: the time step,
the integrator of :mod:`pysph_edu.integrators` (step 11), and the checks of
step 13. :mod:`pysph_edu.driver` runs it, writes its files and resumes it.
Every stage is one call into the Fortran facade, under the core routine's name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._fortran import KERNEL_IDS, KIND_REAL, KIND_VIRTUAL_I, KIND_VIRTUAL_II, check, core, note
from .case import Case, CaseError, sound_speed
from .errors import BlowUp
from .integrators import INTEGRATORS, FluidArrays
from .kernels import interpolate, kernel, pair_kernels, support_factor
from .progress import StageClock
from .reference import dam_break_figures, hydrostatic_figures
from .search import PairBuffer, pair_list

CHECK_EVERY = 10
"""Steps between two full blow-up checks of every field (the time step is checked always)."""

RECORD_EVERY = 10
"""Steps between two rows of the histories (front, height, kinetic energy, ...)."""

KIND_FLUID = KIND_REAL

PROFILE_POINTS = 20
"""Heights at which the still tank's pressure is interpolated along its centreline."""


@dataclass
class Tank:
    """Particles of a tank: fluid first, then the virtual (wall) particles.

    Arrays are C-ordered (n, 2), passed to Fortran as their transposes.
    """

    x: NDArray
    v: NDArray
    rho: NDArray
    p: NDArray
    m: NDArray
    kind: NDArray
    n_fluid: int
    dx: float
    planes: tuple[NDArray, NDArray]  # normals (2, k), offsets (k): the walls as planes
    pairs: PairBuffer | None = None  # the pair list and kernel values, reused every step
    v_visc: NDArray | None = None    # velocity the laminar viscous term sees (walls mirrored)

    @cached_property
    def n_sph_particles(self) -> int:
        """Particles that enter the SPH sums: all but the type I contour ones (kept last)."""
        return int(np.count_nonzero(self.kind != KIND_VIRTUAL_I))

    @property
    def n(self) -> int:
        return int(self.x.shape[0])


@dataclass(frozen=True)
class Constants:
    """Numbers derived once from the case."""

    h: float
    r_cut: float
    c0: float
    b: float
    g: NDArray           # gravity in the momentum equation and the walls' extrapolation
    g_removed: NDArray   # with the modified pressure and no gravity: -g, its hydrostatic part
    w_self: float        # W(0, h), the particle's own term of Eq. (4)
    kernel_id: int
    lj_d: float
    lj_r0: float


def constants(case: Case, dx: float) -> Constants:
    """Smoothing length, sound speed, Tait stiffness (Eq. 8) and the rest."""
    g, p, n = case.geometry, case.physics, case.numerics
    h = n.h_factor * dx
    c0 = sound_speed(case)
    b = float(core.tait_b(rho0=p.rho0, c0=c0, gamma=p.gamma))
    # with the modified pressure the hydrostatic part, and gravity with it, is taken out;
    # with routines.external_forces off there is no gravity
    gravity = np.array([0.0, -p.gravity])
    acting = gravity if n.pressure == "full" and case.routines.external_forces else np.zeros(2)
    w0, _ = kernel(n.kernel, np.zeros(1), h, 2)
    removed = -gravity if n.pressure == "modified" and not case.routines.external_forces \
        else np.zeros(2)
    return Constants(h=h, r_cut=support_factor(n.kernel) * h, c0=c0, b=b, g=acting,
                     g_removed=removed,
                     w_self=float(w0[0]), kernel_id=KERNEL_IDS[n.kernel],
                     lj_d=n.lj_strength * p.gravity * g.column_height, lj_r0=n.lj_r0 * dx)


def _contour(case: Case) -> NDArray:
    """Type I virtual particles: one line on the contour (the wall planes), every dx/2."""
    geo = case.geometry
    half = 0.5 * geo.dx
    bx = np.arange(round(geo.tank_width / half) + 1) * half
    wy = np.arange(1, round(geo.tank_height / half) + 1) * half
    return np.vstack([np.column_stack([bx, np.zeros_like(bx)]),
                      np.column_stack([np.zeros_like(wy), wy]),
                      np.column_stack([np.full_like(wy, geo.tank_width), wy])])


def _walls(case: Case, r_cut: float) -> tuple[NDArray, NDArray]:
    """The wall particles and their kinds: type2, layers of fixed particles outside the walls,
    as many as the support reaches (with ``numerics.contour``, then the type I line too);
    type1, one line on the contour every dx/2; reflection, none (the walls are planes)."""
    geo, num = case.geometry, case.numerics
    dx, width, top = geo.dx, geo.tank_width, geo.tank_height
    if num.boundary == "type2":
        layers = math.ceil(r_cut / dx - 1e-9)
        outer = (np.arange(layers) + 0.5) * dx
        bx = np.arange(-layers, round(width / dx) + layers) * dx + 0.5 * dx
        bottom = np.array([(x, -d) for d in outer for x in bx])
        wy = np.arange(round(top / dx)) * dx + 0.5 * dx
        left = np.array([(-d, y) for d in outer for y in wy])
        right = np.array([(width + d, y) for d in outer for y in wy])
        layered = np.vstack([bottom, left, right])
        contour = _contour(case) if num.contour else np.zeros((0, 2))
        return np.vstack([layered, contour]), np.concatenate([
            np.full(layered.shape[0], KIND_VIRTUAL_II, dtype=np.int8),
            np.full(contour.shape[0], KIND_VIRTUAL_I, dtype=np.int8)])
    if num.boundary == "type1":
        contour = _contour(case)
        return contour, np.full(contour.shape[0], KIND_VIRTUAL_I, dtype=np.int8)
    return np.zeros((0, 2)), np.zeros(0, dtype=np.int8)


def build_tank(case: Case) -> Tank:
    """Steps 1 and 2: the water column at rest and the walls around it.

    Fluid particles sit at ((i - 1/2) dx, (j - 1/2) dx) inside the column, with
    the hydrostatic density of Eq. (8) inverted (full pressure) or rho0
    (modified pressure, where the hydrostatic part is taken out), and mass
    rho dx^2. Walls are x = 0, x = tank_width and y = 0; the top is open.
    """
    note("build_tank", "initial_conditions")
    geo, phys, num = case.geometry, case.physics, case.numerics
    dx = geo.dx
    nx, ny = round(geo.column_width / dx), round(geo.column_height / dx)
    xx, yy = np.meshgrid((np.arange(nx) + 0.5) * dx, (np.arange(ny) + 0.5) * dx, indexing="xy")
    x_fluid = np.column_stack([xx.ravel(), yy.ravel()])
    cst = constants(case, dx)
    if num.pressure == "modified":
        rho_fluid = np.full(x_fluid.shape[0], phys.rho0)
    else:  # hydrostatic equilibrium: P = rho0 g (H - y), rho from Eq. (8) inverted
        p_hyd = phys.rho0 * phys.gravity * (geo.column_height - x_fluid[:, 1])
        rho_fluid = core.tait_density(p=p_hyd, rho0=phys.rho0, b=cst.b, gamma=phys.gamma)
    x_wall, kind_wall = _walls(case, cst.r_cut)
    n_fluid, n_wall = x_fluid.shape[0], x_wall.shape[0]
    x = np.ascontiguousarray(np.vstack([x_fluid, x_wall]))
    rho = np.concatenate([rho_fluid, np.full(n_wall, phys.rho0)])
    # every particle has the lattice's volume dx^2; type II walls get m = rho_w dx^2 from
    # their density at every step (step 2), the others keep rho0 dx^2
    m = rho * dx * dx
    kind = np.concatenate([np.full(n_fluid, KIND_FLUID, dtype=np.int8), kind_wall])
    normals = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]]).T.copy(order="F")
    offsets = np.array([0.0, -geo.tank_width, 0.0])
    return Tank(x=x, v=np.zeros_like(x), rho=rho, p=np.zeros(x.shape[0]), m=m, kind=kind,
                n_fluid=n_fluid, dx=dx, planes=(normals, offsets), v_visc=np.zeros_like(x))


def pressure(case: Case, cst: Constants, rho: NDArray) -> NDArray:
    """Step 4: the pressure of Eq. (8) (with the modified pressure, its dynamic part)."""
    phys = case.physics
    return core.tait_pressure(rho=rho, rho0=phys.rho0, b=cst.b, gamma=phys.gamma)


def evaluate(case: Case, cst: Constants, tank: Tank, dvdt: NDArray, drhodt: NDArray,
             clock: StageClock | None = None) -> int:
    """Steps 2 to 10 at the current state: accelerations and density rates.

    Fills ``dvdt`` and ``drhodt`` (fluid rows) in place and returns the number
    of pairs. Summation density (Eq. 4) replaces the fluid densities here.
    With ``clock``, the time of each stage is booked to it.
    """
    num, phys, r = case.numerics, case.physics, case.routines
    nf, x_t, v_t = tank.n_fluid, tank.x.T, tank.v.T
    clock = clock if clock is not None else StageClock()
    # 3 neighbour search (grid, every step; wall-wall pairs left out). It comes before 2:
    #   the wall particles take their state from the fluid pairs found here. With
    #   routines.boundary_conditions off there are no walls: the fluid's pairs only.
    if tank.pairs is None:  # room for about 16 neighbours a particle; grown when needed
        tank.pairs = PairBuffer(8 * tank.n * tank.x.shape[1])
    searched = tank.x if r.boundary_conditions else tank.x[:nf]
    pi, pj = pair_list(searched, cst.r_cut, num.search, n_active=nf, buffer=tank.pairs)
    n_sph = pi.size
    if tank.n_sph_particles < tank.n:  # the contour particles only repel (step 8): their pairs
        _, _, n_sph, status = core.split_pairs(n_first=tank.n_sph_particles, pair_i=pi,
                                               pair_j=pj)  # last
        check("split_pairs", status)
    clock.lap("search")
    lj_i, lj_j = pi[n_sph:], pj[n_sph:]
    pi, pj = pi[:n_sph], pj[:n_sph]
    # 5 kernel definition: W_ab and F_ab = (1/r) dW/dr per SPH pair (before 4: continuity,
    #   the walls and every force below need them)
    w, f = pair_kernels(cst.kernel_id, x_t, cst.h, pi, pj, out=(tank.pairs.w, tank.pairs.f))
    if n_sph == 0:  # f2py passes no empty array: one self-pair with W = F = 0 adds nothing
        pi = pj = np.ones(1, dtype=np.int32)
        w = f = np.zeros(1)
    clock.lap("kernels")
    # 6 mass conservation, summation density (Eq. 4) only: before 4, which needs this density
    if num.density == "summation":
        _mass_conservation(case, cst, tank, pi, pj, w, f, drhodt)
    clock.lap("density")
    # 4 pressure: Eq. (8) from the fluid's density
    if r.pressure:
        tank.p[:nf] = pressure(case, cst, tank.rho[:nf])
    clock.lap("pressure")
    # 2 boundary conditions: type II wall particles take the fluid's pressure (after 4)
    v_visc_t = _wall_state(case, cst, tank, pi, pj, w)
    clock.lap("boundaries")
    # 6 mass conservation, continuity (Eq. 9): after 2, the walls' masses are this state's
    if num.density == "continuity":
        _mass_conservation(case, cst, tank, pi, pj, w, f, drhodt)
    clock.lap("density")
    # 7 surface forces: pressure gradient, then the viscous terms
    dvdt[:] = 0.0
    acc = dvdt.T
    if r.surface_forces:
        _pressure_gradient(case, tank, pi, pj, f, acc)
        if r.artificial_viscosity:
            _, status = core.artificial_viscosity(
                m=tank.m, rho=tank.rho, c0=cst.c0, alpha=num.av_alpha, beta=num.av_beta, h=cst.h,
                x=x_t, v=v_t, pair_i=pi, pair_j=pj, f=f, dvdt=acc)
            check("artificial_viscosity", status)
        if r.morris_viscosity:
            _, status = core.morris_viscosity(m=tank.m, rho=tank.rho, nu=phys.viscosity, h=cst.h,
                                              x=x_t, v=v_visc_t, pair_i=pi, pair_j=pj, f=f,
                                              dvdt=acc)
            check("morris_viscosity", status)
    # 8 external forces: gravity (absorbed by the modified pressure); the type I walls'
    #   Lennard-Jones repulsion is theirs (step 2's particles, a force of step 8)
    if r.external_forces and num.pressure == "full":
        core.add_gravity(g=cst.g, dvdt=dvdt[:nf].T)
    elif not r.external_forces and num.pressure == "modified":  # no gravity: take its
        core.add_gravity(g=cst.g_removed, dvdt=dvdt[:nf].T)    # hydrostatic part out again
    if r.boundary_conditions and lj_i.size:
        _, status = core.lennard_jones(d=cst.lj_d, r0=cst.lj_r0, x=x_t, pair_i=lj_i,
                                       pair_j=lj_j, n_fluid=nf, dvdt=acc)
        check("lennard_jones", status)
    # 9 energy equation: skipped (isothermal)
    # 10 momentum equation: dv/dt is the sum of the terms above (fluid rows are used); with
    #   routines.momentum_equation off the particles keep their velocities
    if not r.momentum_equation:
        dvdt[:] = 0.0
    clock.lap("forces")
    return int(n_sph)


def _mass_conservation(case: Case, cst: Constants, tank: Tank, pi: NDArray, pj: NDArray,
                       w: NDArray, f: NDArray, drhodt: NDArray) -> None:
    """Step 6: summation density (Eq. 4, Shepard-normalised with CSPM) into the fluid rows
    of ``tank.rho``, or the continuity equation (Eq. 9) with its density diffusion into
    ``drhodt``."""
    num, phys, r, nf = case.numerics, case.physics, case.routines, tank.n_fluid
    drhodt[:] = 0.0
    if not r.mass_conservation:  # the density, and so the pressure, never changes
        return
    if num.density == "summation":
        if r.cspm:
            fresh, status = core.shepard_density(m=tank.m, rho_old=tank.rho, w_self=cst.w_self,
                                                 pair_i=pi, pair_j=pj, w=w)
            check("shepard_density", status)
        else:
            fresh, status = core.summation_density(m=tank.m, w_self=cst.w_self, pair_i=pi,
                                                   pair_j=pj, w=w)
            check("summation_density", status)
        tank.rho[:nf] = fresh[:nf]
    else:
        rate, status = core.continuity_rate(m=tank.m, x=tank.x.T, v=tank.v.T, pair_i=pi,
                                            pair_j=pj, f=f)
        check("continuity_rate", status)
        drhodt[:] = rate
        if r.density_diffusion:  # delta-SPH term of Eq. (9), fluid-fluid pairs
            _, status = core.density_diffusion_rate(
                n_fluid=nf, delta=num.diffusion_delta, h=cst.h, c0=cst.c0, rho0=phys.rho0,
                b=cst.b, gamma=phys.gamma, g=cst.g,
                hydrostatic=int(num.diffusion_form == "fourtakas"), m=tank.m, rho=tank.rho,
                x=tank.x.T, pair_i=pi, pair_j=pj, f=f, drhodt=drhodt)
            check("density_diffusion_rate", status)


def _wall_state(case: Case, cst: Constants, tank: Tank, pi: NDArray, pj: NDArray,
                w: NDArray) -> NDArray:
    """Step 2 for type II walls (Adami et al. 2012): pressure, density and mass from the
    fluid around them. Returns the velocities the laminar viscous term sees, (dim, n)."""
    num, phys = case.numerics, case.physics
    if num.boundary != "type2" or not case.routines.boundary_conditions:
        return tank.v.T
    _, _, _, _, status = core.adami_wall_state(
        n_fluid=tank.n_fluid, rho0=phys.rho0, b=cst.b, gamma=phys.gamma, g=cst.g,
        no_slip=int(num.wall == "no_slip"), volume=tank.dx**2, x=tank.x.T, v=tank.v.T,
        rho=tank.rho, p=tank.p, m=tank.m, pair_i=pi, pair_j=pj, w=w, v_visc=tank.v_visc.T)
    check("adami_wall_state", status)
    return tank.v_visc.T


def _pressure_gradient(case: Case, tank: Tank, pi: NDArray, pj: NDArray, f: NDArray,
                       acc: NDArray) -> None:
    """Step 7's pressure term: Eq. (6), or its CSPM-corrected form."""
    x_t = tank.x.T
    if case.routines.cspm:
        l_mat, status = core.cspm_gradient_matrices(m=tank.m, rho=tank.rho, x=x_t, pair_i=pi,
                                                    pair_j=pj, f=f)
        check("cspm_gradient_matrices", status)
        _, status = core.pressure_acceleration_cspm(m=tank.m, rho=tank.rho, p=tank.p, x=x_t,
                                                    pair_i=pi, pair_j=pj, f=f, l_mat=l_mat,
                                                    dvdt=acc)
        check("pressure_acceleration_cspm", status)
    else:
        _, status = core.pressure_acceleration(m=tank.m, rho=tank.rho, p=tank.p, x=x_t,
                                               pair_i=pi, pair_j=pj, f=f, dvdt=acc)
        check("pressure_acceleration", status)


@dataclass
class FluidResult:
    """A finished run of a tank."""

    case: Case
    tank: Tank
    x0: NDArray
    summary: dict[str, Any]
    history: dict[str, NDArray]
    frames: list[dict[str, Any]] = field(default_factory=list)
    out_dir: Path | None = None


def absolute_pressure(case: Case, tank: Tank) -> NDArray:
    """The pressure of the fluid particles; with modified pressure, plus rho0 g (H - y)."""
    p = tank.p[: tank.n_fluid].copy()
    if case.numerics.pressure == "modified":
        phys = case.physics
        p += phys.rho0 * phys.gravity * (case.geometry.column_height - tank.x[: tank.n_fluid, 1])
    return p


def absolute_pressure_all(case: Case, tank: Tank) -> NDArray:
    """Pressure of every particle, fluid ones as :func:`absolute_pressure`."""
    p = tank.p.copy()
    p[: tank.n_fluid] = absolute_pressure(case, tank)
    return p


def bulk_edge(coordinate: NDArray, gap: float) -> float:
    """The far edge of the connected bulk along one coordinate, from its low end.

    Sorted values are followed upwards until two neighbours are more than
    ``gap`` apart: drops thrown ahead of the surge front, or left stuck high
    on the back wall, are not the front or the column height.
    """
    if coordinate.size == 0:
        return 0.0
    values = np.sort(coordinate)
    jumps = np.nonzero(np.diff(values) > gap)[0]
    return float(values[jumps[0]] if jumps.size else values[-1])


def _depth_beyond_planes(tank: Tank) -> NDArray:
    """How far each fluid particle is beyond each wall plane of ``tank.planes``, (n_fluid, k):
    d - n . X, positive behind the plane."""
    normals, offsets = tank.planes
    return offsets[None, :] - tank.x[: tank.n_fluid] @ normals


def particles_outside(case: Case, tank: Tank) -> int:
    """Fluid particles beyond a wall plane (x < 0, x > tank_width or y < 0)."""
    return int(np.count_nonzero((_depth_beyond_planes(tank) > 0.0).any(axis=1)))


def wall_penetration(case: Case, tank: Tank) -> float:
    """How far the deepest fluid particle is beyond a wall plane (x = 0, x = tank_width,
    y = 0), in m; 0 when none is. Type II wall particles sit dx/2 and more behind the planes,
    so a particle closer to the wall than its neighbours are to each other can dip beyond a
    plane without having gone through the wall; one deeper than dx/2 is behind the wall's
    first row of particles."""
    if tank.n_fluid == 0:
        return 0.0
    return max(float(_depth_beyond_planes(tank).max()), 0.0)


def stuck_to_walls(case: Case, tank: Tank) -> int:
    """Fluid particles alone on a wall: within dx of a wall plane, no other fluid particle
    within 2 dx (a drop glued to the side of the tank, not water running along it)."""
    xf = np.ascontiguousarray(tank.x[: tank.n_fluid])
    dx, width = tank.dx, case.geometry.tank_width
    pi, pj = pair_list(xf, 2.0 * dx, "grid")
    company = np.bincount(np.concatenate([pi, pj]) - 1, minlength=xf.shape[0])
    on_wall = (xf[:, 0] < dx) | (xf[:, 0] > width - dx) | (xf[:, 1] < dx)
    return int(np.count_nonzero(on_wall & (company == 0)))


def hydrostatic_errors(case: Case, cst: Constants, tank: Tank) -> tuple[float, float]:
    """rms and largest |P - rho0 g (H - y)| over the fluid particles, in rho0 g H, with the
    pressure of Eq. (8) from the densities they have now."""
    phys, nf = case.physics, tank.n_fluid
    p = pressure(case, cst, tank.rho[:nf])
    if case.numerics.pressure == "modified":
        p += phys.rho0 * phys.gravity * (case.geometry.column_height - tank.x[:nf, 1])
    err = p - phys.rho0 * phys.gravity * (case.geometry.column_height - tank.x[:nf, 1])
    scale = phys.rho0 * phys.gravity * case.geometry.column_height
    return float(np.sqrt(np.mean(err**2)) / scale), float(np.abs(err).max() / scale)


def centreline_profile(case: Case, tank: Tank) -> tuple[NDArray, NDArray]:
    """The pressure along the tank's centreline at :data:`PROFILE_POINTS` heights
    ((k + 1/2) H / 20), interpolated from the fluid particles by Eq. (4), normalised."""
    geo, nf = case.geometry, tank.n_fluid
    y = (np.arange(PROFILE_POINTS) + 0.5) * geo.column_height / PROFILE_POINTS
    points = np.column_stack([np.full_like(y, 0.5 * geo.tank_width), y])
    p, _ = interpolate(case.numerics.kernel, case.numerics.h_factor * tank.dx, points,
                       tank.x[:nf], tank.m[:nf], tank.rho[:nf], absolute_pressure(case, tank))
    return y, p


def compare(case: Case, tank: Tank, hist: dict[str, NDArray]) -> dict[str, Any]:
    """The figures against the case's reference: hydrostatics or the experiments."""
    if case.case.problem == "still_tank":
        y_line, p_line = centreline_profile(case, tank)
        return hydrostatic_figures(case, tank.x[: tank.n_fluid, 1], absolute_pressure(case, tank),
                                   y_line, p_line, hist, tank.dx)
    return {**dam_break_figures(case, hist),
            "particles_stuck_to_walls": stuck_to_walls(case, tank)}


class TankRun:
    """One run of a tank, a step at a time, for :func:`pysph_edu.driver.run`.

    ``advance`` is one pass of the flowchart: the time step (11), steps 2 to 10
    evaluated by the integrator where its scheme needs them, and the step itself
    (11). ``check`` is step 13; output (12) is the driver's.
    """

    stop_reason = "t_end"

    def __init__(self, case: Case) -> None:
        if case.case.problem not in ("still_tank", "dam_break"):
            raise CaseError(f"{case.source}: case.problem = {case.case.problem!r}: a tank run "
                            "needs still_tank or dam_break")
        self.case, num = case, case.numerics
        self.tank = build_tank(case)                          # 1 initial, 2 boundary conditions
        self.cst = constants(case, self.tank.dx)
        nf, tank = self.tank.n_fluid, self.tank
        self.x0 = tank.x[:nf].copy()
        self.dvdt, self.drhodt = np.zeros_like(tank.x), np.zeros(tank.n)
        self.arrays = FluidArrays(x=tank.x[:nf].ravel(), v=tank.v[:nf].ravel(),
                                  a=self.dvdt[:nf].ravel(), rho=tank.rho[:nf],
                                  drho=self.drhodt[:nf], continuity=num.density == "continuity")
        self.integrator = INTEGRATORS[num.integrator](self.arrays)
        self.reflecting = case.routines.boundary_conditions and (
            num.boundary == "reflection" or num.wall_backstop)
        self.step, self.t, self.dt, self.n_pairs = 0, 0.0, 0.0, 0
        self.bounces, self.pair_steps, self.pair_steps_start = 0, 0, 0
        self.penetration = 0.0  # the deepest any fluid particle has been beyond a wall plane
        self.dt_limits = {0: 0, 1: 0, 2: 0, 3: 0}
        self.dt_range = [math.inf, 0.0]
        self.next_output = 0.0
        self.stopped_by = self.stop_reason
        self.clock = StageClock()
        self.record_at_ends = True
        self.t_stop, self.record_every = num.t_end, RECORD_EVERY
        self.check_every = CHECK_EVERY if case.routines.accuracy else 0

    # ------------------------------------------------------------ the state carried

    @property
    def kind(self) -> NDArray:
        return self.tank.kind

    def carried(self) -> dict[str, NDArray]:
        """The arrays that carry the run from one step to the next (checkpoint, last good)."""
        tank = self.tank
        return {"x": tank.x, "v": tank.v, "rho": tank.rho, "p": tank.p, "m": tank.m,
                "dvdt": self.dvdt, "drhodt": self.drhodt, "x0": self.x0,
                **self.integrator.state()}

    def scalars(self) -> dict[str, Any]:
        return {"step": self.step, "t": self.t, "n_pairs": self.n_pairs,
                "bounces": self.bounces, "penetration": self.penetration,
                "pair_steps": self.pair_steps,
                "dt_limits": self.dt_limits, "dt_range": self.dt_range,
                "next_output": self.next_output}

    def restore(self, scalars: dict[str, Any]) -> None:
        """The scalars of :meth:`scalars`, as a checkpoint holds them (checked by the driver's
        schema: no other name is set)."""
        for key in self.scalars():
            setattr(self, key, scalars[key])
        self.dt_limits = {int(k): int(v) for k, v in self.dt_limits.items()}
        self.pair_steps_start = self.pair_steps
        self.integrator.started = True

    # ------------------------------------------------------------ the loop

    def start(self) -> None:
        """Steps 2 to 10 at t = 0: the rates the first step needs."""
        self.n_pairs = evaluate(self.case, self.cst, self.tank, self.dvdt, self.drhodt)

    def done(self) -> bool:
        return not self.t < self.case.numerics.t_end - 1e-12

    def advance(self, clock: StageClock) -> None:
        """One step: 11 the time step, 2-10 and 11 through the integrator."""
        num = self.case.numerics
        self.clock = clock
        dt, limit = self.time_step()
        self.dt_limits[int(limit)] += 1
        self.dt_range = [min(self.dt_range[0], dt), max(self.dt_range[1], dt)]
        if not dt == dt or (self.check_every and not dt >= num.dt_floor):
            self.check(dt)  # 13: name what went bad (a NaN dt stops the run in any case)
        dt = min(dt, num.t_end - self.t)
        clock.lap("time_step")
        self.integrator.step(dt, self._evaluate, self._reflect)  # 11, with 2-10 inside
        clock.lap("integration")
        self.step += 1
        self.t += dt
        self.dt = dt
        self.pair_steps += self.n_pairs
        self.penetration = max(self.penetration, wall_penetration(self.case, self.tank))

    def time_step(self) -> tuple[float, int]:
        """Step 11's time step from the CFL condition at this state (or ``fixed_dt``), and
        which limit set it (0 fixed, 1 acoustic, 2 viscous, 3 force)."""
        num, nf = self.case.numerics, self.tank.n_fluid
        if num.fixed_dt > 0:
            return num.fixed_dt, 0
        nu = self.case.physics.viscosity if self.case.routines.morris_viscosity else 0.0
        dt, limit = core.cfl_time_step(courant=num.courant, h=self.cst.h, c0=self.cst.c0, nu=nu,
                                       v=self.tank.v[:nf].T, dvdt=self.dvdt[:nf].T)
        return float(dt), int(limit)

    def _evaluate(self) -> None:
        self.clock.lap("integration")
        self.n_pairs = evaluate(self.case, self.cst, self.tank, self.dvdt, self.drhodt,
                                self.clock)

    def _reflect(self) -> None:
        """Step 2 for walls as planes: reflect the fluid particles that crossed one (Fig. 5)."""
        if not self.reflecting:
            return
        self.clock.lap("integration")
        nf, (normals, offsets) = self.tank.n_fluid, self.tank.planes
        _, _, n_bounces = core.reflect_planes(normal=normals, offset=offsets,
                                              restitution=self.case.numerics.restitution,
                                              x=self.tank.x[:nf].T, v=self.tank.v[:nf].T)
        self.bounces += int(n_bounces)
        self.clock.lap("boundaries")

    def check(self, dt: float | None = None) -> None:
        """Step 13: stop on a non-finite value, a particle far outside the tank, a density far
        from rho0 or a collapsing time step, naming the step, time, particle and quantity."""
        note("check_state", "accuracy")
        tank, nf, num, geo = self.tank, self.tank.n_fluid, self.case.numerics, self.case.geometry
        where = f"at step {self.step}, t = {self.t:.6g} s"
        for name, arr in (("position", tank.x[:nf]), ("velocity", tank.v[:nf]),
                          ("acceleration", self.dvdt[:nf]), ("density", tank.rho[:nf]),
                          ("density rate", self.drhodt[:nf]), ("pressure", tank.p[:nf])):
            bad = ~np.isfinite(arr.reshape(nf, -1)).all(axis=1)
            if bad.any():
                raise BlowUp(f"non-finite {name} of fluid particle {int(np.argmax(bad))} "
                             f"{where}", self.step, self.t)
        margin, x = 4.0 * tank.dx, tank.x[:nf]
        out = ((x[:, 0] < -margin) | (x[:, 0] > geo.tank_width + margin) | (x[:, 1] < -margin)
               | (x[:, 1] > 10.0 * geo.tank_height))
        if out.any():
            a = int(np.argmax(out))
            raise BlowUp(f"fluid particle {a} left the domain {where}: at ({x[a, 0]:.4g}, "
                         f"{x[a, 1]:.4g}) m", self.step, self.t)
        deviation = np.abs(tank.rho[:nf] / self.case.physics.rho0 - 1.0)
        a = int(np.argmax(deviation))
        if deviation[a] > num.max_density_deviation:
            raise BlowUp(f"density of fluid particle {a} is {tank.rho[a]:.6g} kg/m^3, "
                         f"{100 * deviation[a]:.1f} % from rho0 (allowed "
                         f"{100 * num.max_density_deviation:.0f} %) {where}", self.step, self.t)
        if dt is not None and not dt >= num.dt_floor:  # NaN too: no field to blame, the step
            raise BlowUp(f"time step {dt:.3g} s below the floor {num.dt_floor:.3g} s {where}",
                         self.step, self.t)

    def finish(self) -> None:
        """The saved state at one time: the pressure from the final density."""
        if self.case.routines.pressure:
            nf = self.tank.n_fluid
            self.tank.p[:nf] = pressure(self.case, self.cst, self.tank.rho[:nf])

    # ------------------------------------------------------------ what the driver records

    def history_row(self) -> dict[str, float]:
        tank, nf, dx = self.tank, self.tank.n_fluid, self.tank.dx
        xf = tank.x[:nf]
        still = self.case.case.problem == "still_tank"
        rms, worst = hydrostatic_errors(self.case, self.cst, tank) if still else (math.nan,
                                                                                  math.nan)
        near_wall = xf[:, 0] < 2.0 * dx
        return {
            "t": self.t,
            # the front as the experiments saw it: the far edge of the outermost particle of
            # the connected layer (a particle is dx wide), so that Z(0) = 1 at the column's edge
            "front": bulk_edge(xf[:, 0], 2.0 * dx) + 0.5 * dx,
            "height": bulk_edge(xf[near_wall, 1], 2.0 * dx) + 0.5 * dx,
            "kinetic_energy": float(0.5 * np.sum(tank.m[:nf, None] * tank.v[:nf]**2)),
            "pressure_rms": rms, "pressure_max": worst,
            "displacement": float(np.sqrt(np.max(np.sum((xf - self.x0)**2, axis=1)))),
        }

    def progress(self) -> tuple[str, float | None]:
        return f"dt = {self.dt:.2e} s", None

    def output_due(self) -> bool:
        """Step 12 at t >= the next multiple of output.interval."""
        if not self.t >= self.next_output - 1e-12:
            return False
        self.next_output += self.case.output.interval
        return True

    def snapshot(self) -> dict[str, NDArray]:
        """The fields of a snapshot, the fluid pressure from the density at this time."""
        self.finish()
        tank = self.tank
        return {"x": tank.x, "v": tank.v, "rho": tank.rho,
                "p": absolute_pressure_all(self.case, tank), "temperature": np.zeros(tank.n),
                "kind": tank.kind}

    def frame(self) -> dict[str, Any]:
        """What a frame of Fig. 14 needs."""
        self.finish()
        tank = self.tank
        return {"t": self.t, "x": tank.x.copy(), "p": absolute_pressure(self.case, tank),
                "speed": np.linalg.norm(tank.v[: tank.n_fluid], axis=1)}

    def summary(self, loop_time: float, steps_run: int) -> dict[str, Any]:
        num, r, tank, nf = self.case.numerics, self.case.routines, self.tank, self.tank.n_fluid
        pair_steps = self.pair_steps - self.pair_steps_start
        return {
            "kernel": num.kernel, "boundary": num.boundary, "integrator": num.integrator,
            "density": num.density, "pressure": num.pressure, "cspm": r.cspm,
            "particles": nf, "virtual_particles": tank.n - nf, "dx": tank.dx, "h": self.cst.h,
            "c0": self.cst.c0,
            "particle_steps_per_s": nf * steps_run / loop_time if loop_time > 0 else 0.0,
            "ns_per_pair": 1e9 * loop_time / max(pair_steps, 1),
            "pairs_per_step": pair_steps / max(steps_run, 1),
            "dt_limited_by": {"acoustic": self.dt_limits[1], "viscous": self.dt_limits[2],
                              "force": self.dt_limits[3], "fixed": self.dt_limits[0]},
            "dt_min": self.dt_range[0], "dt_max": self.dt_range[1],
            "wall_bounces": self.bounces,
            "particles_outside": particles_outside(self.case, tank),
            "wall_penetration_max_dx": self.penetration / tank.dx,
            "max_displacement_dx": float(np.linalg.norm(tank.x[:nf] - self.x0, axis=1).max()
                                         / tank.dx),
        }

    def final_arrays(self, history: dict[str, NDArray]) -> dict[str, NDArray]:
        tank = self.tank
        return {"x": tank.x, "v": tank.v, "rho": tank.rho, "p": tank.p, "kind": tank.kind,
                "x0": self.x0, **{f"history_{k}": v for k, v in history.items()}}

    def compare(self, history: dict[str, NDArray]) -> tuple[dict[str, Any], dict[str, NDArray]]:
        return compare(self.case, self.tank, history), {}

    def result(self, summary: dict[str, Any], history: dict[str, NDArray],
               frames: list[dict[str, Any]], out: Path | None) -> FluidResult:
        return FluidResult(case=self.case, tank=self.tank, x0=self.x0, summary=summary,
                           history=history, frames=frames, out_dir=out)
