"""A fluid case's sections and their rules: the schema of the still tank's case and
the dam break's, which every fluid problem starts from.

Each section is a frozen dataclass whose fields carry their unit, meaning and allowed
range (:func:`pysph_edu.case.spec`); :func:`check_tank` holds the rules that involve
several keys. The derived numbers every fluid needs (the smoothing length in spacings,
the sound speed, the acoustic time step) are here too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .._fortran import KERNEL_IDS
from ..case import (
    FIXED_LOOP,
    FIXED_PAIRS,
    FIXED_STARTS,
    MOST_STEPS,
    OUTPUT_FORMATS,
    Case,
    CaseError,
    CaseInfo,
    length,
    non_negative,
    positive,
    spec,
)
from ..kernels import kernel_name, support_factor
from ..search import SEARCH_METHODS

# why a [routines] flag is not a switch of a tank (case.fixed_routines;
# those every problem keeps are case.FIXED_STARTS, FIXED_PAIRS, FIXED_LOOP)
_KERNEL = "every SPH sum weighs its pairs by the kernel"


@dataclass(frozen=True)
class FluidGeometry:
    column_width: float = spec(0.146, "m", "width a of the water column", length,
                               "1e-6 to 1e6")
    column_height: float = spec(0.292, "m", "height of the water column (2a)", length,
                                "1e-6 to 1e6")
    tank_width: float = spec(0.584, "m", "inner width of the tank (4a)", length,
                             ">= column_width, up to 1e6")
    tank_height: float = spec(0.584, "m", "height of the side walls", length,
                              ">= column_height, up to 1e6")
    dx: float = spec(0.146 / 32, "m", "initial particle spacing", length, "1e-6 to 1e6")


@dataclass(frozen=True)
class FluidPhysics:
    rho0: float = spec(1000.0, "kg/m^3", "density at rest", positive, "> 0")
    gravity: float = spec(9.81, "m/s^2", "magnitude of gravity, pointing down",
                          lambda v: 0 <= v <= 1000.0, "0 to 1000")
    viscosity: float = spec(1.0e-6, "m^2/s", "kinematic viscosity nu (Morris term)",
                            non_negative, ">= 0")
    sound_speed_factor: float = spec(10.0, "", "c0 = factor * sqrt(2 g column_height)",
                                     lambda v: 1.0 <= v <= 100.0, "1 to 100")
    gamma: float = spec(7.0, "", "exponent of the Tait equation (Eq. 8)",
                        lambda v: 1.0 <= v <= 10.0, "1 to 10")


@dataclass(frozen=True)
class FluidNumerics:
    kernel: str = spec("cubic_spline", "", "smoothing function W (Section 3)",
                       choices=tuple(KERNEL_IDS))
    support_radius: float = spec(2.6, "dx", "radius kh of the influence domain; the smoothing "
                                 "length is h = kh / k (k = 2 for the cubic spline and "
                                 "Wendland's kernel)", lambda v: 1.0 <= v <= 10.0,
                                 "1 to 10 (in particle spacings)")
    integrator: str = spec("leapfrog", "", "time integration (step 11)",
                           choices=("leapfrog", "predictor_corrector"))
    courant: float = spec(0.2, "", "Courant number of the acoustic limit",
                          lambda v: 0.0 < v <= 1.0, "0 < C <= 1")
    t_end: float = spec(1.0, "s", "simulated time at the end of the run", positive, "> 0")
    boundary: str = spec("type2", "", "walls: type2 layers (Adami), type1 contour (Lennard-Jones)"
                         " or reflection off planes", choices=("type2", "type1", "reflection"))
    wall: str = spec("free_slip", "", "type II walls: free slip (wall particles at rest) or "
                     "no slip (mirrored velocity)", choices=("free_slip", "no_slip"))
    density: str = spec("continuity", "", "density by the continuity equation (Eq. 9) or by "
                        "summation (Eq. 4)", choices=("continuity", "summation"))
    pressure: str = spec("full", "", "full Tait pressure with gravity, or Batchelor's modified "
                         "pressure (gravity absorbed)", choices=("full", "modified"))
    av_alpha: float = spec(0.1, "", "alpha of Monaghan's artificial viscosity", non_negative,
                           ">= 0")
    av_beta: float = spec(0.0, "", "beta of Monaghan's artificial viscosity", non_negative,
                          ">= 0")
    shifting_coefficient: float = spec(0.25, "", "A of the particle shifting's D = A h^2 "
                                       "(routines.particle_shifting; 0.25 as King & Lind 2021)",
                                       lambda v: 0.0 < v <= 1.0, "0 < A <= 1")
    viscosity_eta2: float = spec(0.01, "h^2", "eta^2 of the laminar viscosity's "
                                 "1/(r^2 + eta^2) (Eq. 14; 0.01, Morris et al.'s, weakens the "
                                 "nearest pairs by 4 % at h = 2 dx, at every resolution)",
                                 lambda v: 0.0 < v <= 1.0, "0 < value <= 1")
    contour: bool = spec(False, "", "type II walls: add type I virtual particles on the wall "
                         "planes, every dx/2, that repel with the Lennard-Jones force (the two "
                          "types of Fig. 6 together, as Liu & Liu 2003 use them; type1 walls "
                          "are that line alone)")
    lj_strength: float = spec(5.0, "g H", "D of the Lennard-Jones wall force, in g column_height",
                              positive, "> 0")
    lj_r0: float = spec(0.5, "dx", "cut-off r0 of the Lennard-Jones force",
                        lambda v: 0.05 <= v <= 2.0, "0.05 to 2 (in dx)")
    restitution: float = spec(1.0, "", "restitution e of reflections off the walls",
                              lambda v: 0.0 <= v <= 1.0, "0 to 1")
    wall_backstop: bool = spec(False, "", "with type1/type2 walls, reflect any particle that "
                               "crosses a wall plane anyway (counted as wall_bounces): on in "
                               "the dam breaks, whose impact pushes a few particles past the "
                               "far wall's plane; off in the tanks, so that particles_outside "
                               "can fail there")
    diffusion_delta: float = spec(0.1, "", "delta of the density diffusion term "
                                  "(routines.density_diffusion)", lambda v: 0.0 <= v <= 1.0,
                                  "0 to 1")
    diffusion_form: str = spec("fourtakas", "", "density diffusion with the hydrostatic part "
                               "taken out (Fourtakas et al. 2019) or the plain Molteni-Colagrossi "
                               "term", choices=("fourtakas", "molteni_colagrossi"))
    dt_floor: float = spec(1.0e-8, "s", "a time step below this stops the run", positive, "> 0")
    fixed_dt: float = spec(0.0, "s", "a fixed time step instead of the CFL one (0: CFL)",
                           non_negative, ">= 0 (0 means the CFL condition), at most the "
                           "acoustic limit courant h / c0")
    allow_unstable_dt: bool = spec(False, "", "accept a fixed_dt above the acoustic limit "
                                   "(an experiment in instability)")
    max_density_deviation: float = spec(0.5, "", "|rho/rho0 - 1| above this stops the run",
                                        lambda v: 0.0 < v <= 10.0, "0 < value <= 10")
    search: str = spec("grid", "", "neighbour search (Fig. 3), every step",
                       choices=tuple(SEARCH_METHODS))
    skin: float = spec(0.3, "dx", "the pair list holds the pairs within the support radius "
                       "plus this skin, and is searched again only when the two fluid "
                       "particles that moved most have moved more than it together (a Verlet "
                       "list; 0: a search every step)",
                       lambda v: 0.0 <= v <= 5.0, "0 to 5 (in particle spacings)")
    passes: str = spec("fused", "", "steps 2 and 4 to 10 in one pass over the pairs (fused) or "
                       "one loop per term (per_equation, as the equations read): the same "
                       "numbers", choices=("fused", "per_equation"))


@dataclass(frozen=True)
class FluidOutput:
    interval: float = spec(0.05, "s", "simulated time between snapshots", positive, "> 0")
    figure_times: tuple = spec((0.0, 0.25, 0.5, 0.75, 1.0), "s",
                               "times of the snapshots drawn in Fig. 12 / Fig. 14")
    format: str = spec("npz", "", "snapshot files: npz, VTK XML (.vtu + .pvd) or both",
                       choices=OUTPUT_FORMATS)


@dataclass(frozen=True)
class FluidRoutines:
    """Which routines of the flowchart (Fig. 8) a fluid case switches on."""

    initial_conditions: bool = spec(True, "", "step 1: positions, velocities, densities",
                                    fixed=FIXED_STARTS)
    boundary_conditions: bool = spec(True, "", "step 2: the walls, of any type (off: no "
                                      "walls, the water falls out of the tank)")
    neighbour_search: bool = spec(True, "", "step 3: pair search, every step",
                                  fixed=FIXED_PAIRS)
    pressure: bool = spec(True, "", "step 4: Tait equation of state (Eq. 8); off: P = 0 in "
                          "the fluid, nothing resists compression")
    kernel_definition: bool = spec(True, "", "step 5: kernel values per pair",
                                   fixed=_KERNEL)
    mass_conservation: bool = spec(True, "", "step 6: density (Eq. 4 or 9, with its "
                                    "diffusion); off: the density, so P, never changes")
    density_diffusion: bool = spec(False, "", "step 6: delta-SPH density diffusion in Eq. (9)")
    surface_forces: bool = spec(True, "", "step 7: pressure gradient (Eq. 6) and the viscous "
                                "terms below; off: none of them")
    artificial_viscosity: bool = spec(True, "", "step 7: Monaghan's artificial viscosity")
    morris_viscosity: bool = spec(False, "", "step 7: laminar viscosity (Eq. 14)")
    external_forces: bool = spec(True, "", "step 8: gravity (off: none; with the modified "
                                  "pressure, its hydrostatic part pushes the water up)")
    energy_equation: bool = spec(False, "", "step 9: not used (isothermal)",
                                 fixed="the fluid cases are isothermal")
    momentum_equation: bool = spec(True, "", "step 10: accelerations; off: dv/dt = 0, the "
                                   "particles keep their velocities")
    time_integration: bool = spec(True, "", "step 11: leap-frog or predictor-corrector",
                                  fixed=FIXED_LOOP)
    output: bool = spec(True, "", "step 12: snapshots (off: final.npz and summary.json only)")
    accuracy: bool = spec(True, "", "step 13: checks for blow-up (NaN, dt collapse); counted "
                          "as accuracy_checks")
    cspm: bool = spec(False, "", "CSPM correction of density and pressure gradient")
    particle_shifting: bool = spec(False, "", "after step 11: Fickian particle shifting (Lind "
                                   "et al. 2012; not in the paper), numerics.shifting_coefficient")


SECTIONS: dict[str, type] = {
    "case": CaseInfo,
    "geometry": FluidGeometry,
    "physics": FluidPhysics,
    "numerics": FluidNumerics,
    "output": FluidOutput,
    "routines": FluidRoutines,
}
"""The sections of a tank's case file."""


def h_factor(numerics: Any) -> float:
    """The smoothing length h in particle spacings: the support radius kh over the kernel's k."""
    return numerics.support_radius / support_factor(numerics.kernel)


def _support_from_h(value: Any, section: Any) -> Any:
    """The support radius kh of an old ``h_factor`` (h in dx), with the section's kernel."""
    try:
        k = support_factor(kernel_name(section.get("kernel", FluidNumerics.kernel)))
    except (ValueError, TypeError):  # the kernel's own check names it
        k = support_factor(FluidNumerics.kernel)
    return value * k if isinstance(value, (int, float)) and not isinstance(value, bool) \
        else value


def sound_speed(case: Case) -> float:
    """c0 of Eq. (8): ten times (sound_speed_factor) the free-fall speed sqrt(2 g H) of the
    column (Monaghan 1994), or the factor itself in m/s without gravity."""
    p = case.physics
    if p.gravity > 0:
        return p.sound_speed_factor * math.sqrt(2.0 * p.gravity * case.geometry.column_height)
    return p.sound_speed_factor


def acoustic_dt(case: Case) -> float:
    """The CFL step of a fluid at rest, courant h / c0: the largest stable fixed_dt."""
    n = case.numerics
    return n.courant * h_factor(n) * case.geometry.dx / sound_speed(case)


def check_tank(case: Case) -> None:
    """Rules of every tank's case that involve several keys."""
    g, n, src = case.geometry, case.numerics, case.source
    steps = n.t_end / (n.fixed_dt if n.fixed_dt > 0 else acoustic_dt(case))
    if not steps <= MOST_STEPS:
        raise CaseError(f"{src}: numerics.t_end = {n.t_end!r}: about {steps:.3g} time steps; "
                        f"allowed at most {MOST_STEPS:.0e}")
    if any(t < 0 for t in case.output.figure_times):
        raise CaseError(f"{src}: output.figure_times = {list(case.output.figure_times)!r}: "
                        "allowed times >= 0")
    if n.fixed_dt > acoustic_dt(case) * (1 + 1e-12) and not n.allow_unstable_dt:
        raise CaseError(f"{src}: numerics.fixed_dt = {n.fixed_dt!r}: above the acoustic "
                        f"stability limit courant h / c0 = {acoustic_dt(case):.4g} s; allowed "
                        "at most that, or set allow_unstable_dt = true to watch it blow up")
    if n.fixed_dt > n.t_end:
        raise CaseError(f"{src}: numerics.fixed_dt = {n.fixed_dt!r}: allowed at most "
                        f"numerics.t_end = {n.t_end!r}")
    first = n.fixed_dt if n.fixed_dt > 0 else acoustic_dt(case)  # the CFL step is at most this
    if not n.dt_floor < first:
        which = "fixed_dt" if n.fixed_dt > 0 else "the acoustic limit courant h / c0"
        raise CaseError(f"{src}: numerics.dt_floor = {n.dt_floor!r}: the run's time step is at "
                        f"most {first:.4g} s ({which}), so a floor there stops it before its "
                        f"first step; allowed dt_floor < {first:.4g} s")
    if g.column_width > g.tank_width:
        raise CaseError(f"{src}: geometry.column_width = {g.column_width!r}: allowed at most "
                        f"geometry.tank_width = {g.tank_width!r}")
    if g.column_height > g.tank_height:
        raise CaseError(f"{src}: geometry.column_height = {g.column_height!r}: allowed at most "
                        f"geometry.tank_height = {g.tank_height!r}")
    for key in ("column_width", "column_height"):
        cells = getattr(g, key) / g.dx
        if cells < 4:
            raise CaseError(f"{src}: geometry.dx = {g.dx!r}: allowed at most {key} / 4 = "
                            f"{getattr(g, key) / 4:.4g} m (at least 4 particles across)")
        if abs(cells - round(cells)) > 1e-6 * cells:
            raise CaseError(f"{src}: geometry.dx = {g.dx!r}: {key} = {getattr(g, key)!r} must be "
                            f"a whole number of spacings (it is {cells:.4f})")
    n_fluid = round(g.column_width / g.dx) * round(g.column_height / g.dx)
    if n_fluid > 2_000_000:
        raise CaseError(f"{src}: geometry.dx = {g.dx!r}: {n_fluid} fluid particles; allowed at "
                        "most 2,000,000")
    layers = math.ceil(support_factor(n.kernel) * h_factor(n))  # type II: what the support reaches
    n_wall = layers * (2 * g.tank_height + g.tank_width) / g.dx + 4 * layers**2
    if n_wall > 2_000_000:
        raise CaseError(f"{src}: geometry.dx = {g.dx!r}: walls of {g.tank_width!r} x "
                        f"{g.tank_height!r} m would hold about {n_wall:.3g} particles; allowed at "
                        "most 2,000,000")
    # Section 3 (Liu & Liu 2003): at least 21 particles in a 2D support, itself included

    def in_support(support_radius: float) -> int:
        radius2 = support_radius ** 2
        return sum(1 for i in range(-25, 26) for j in range(-25, 26) if i * i + j * j < radius2)

    if in_support(n.support_radius) < 21:
        smallest = next(f / 100 for f in range(100, 1001) if in_support(f / 100) >= 21)
        raise CaseError(f"{src}: numerics.support_radius = {n.support_radius!r}: the support "
                        f"holds {in_support(n.support_radius)} particles of the initial "
                        f"lattice; the paper asks for at least 21 in 2D: allowed support_radius "
                        f">= {smallest:.2f} (in dx)")
    if case.routines.density_diffusion and n.density != "continuity":
        raise CaseError(f"{src}: routines.density_diffusion = true with numerics.density = "
                        f"{n.density!r}: the diffusion term is part of the continuity equation; "
                        "allowed: numerics.density = 'continuity'")


def check_own_walls(case: Case, why: str) -> None:
    """The rule of a problem built on the tank that makes its own walls (a channel's type II
    layers, a periodic box's none) and has no gravity: the defaults boundary = 'type2',
    contour = false and pressure = 'full', or one line that says ``why``."""
    n = case.numerics
    if n.boundary != "type2" or n.contour or n.pressure != "full":
        raise CaseError(f"{case.source}: numerics.boundary = {n.boundary!r}, contour = "
                        f"{n.contour}, pressure = {n.pressure!r}: {why}; allowed: boundary = "
                        "'type2', contour = false, pressure = 'full'")


CHECK_EVERY = 10
"""Steps between two full blow-up checks of every field (the time step is checked always)."""

RECORD_EVERY = 10
"""Steps between two rows of the histories (front, height, kinetic energy, ...)."""

