"""Steps 1 and 2 for a fluid: the particles of a tank (:class:`Tank`), the numbers derived
once from its case (:class:`Constants`, with the switches of sph_terms by name), and the
pressure of Eq. (8) as the figures and the references read it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from .._fortran import KERNEL_IDS, KIND_REAL, KIND_VIRTUAL_I, KIND_VIRTUAL_II, core, note
from ..case import Case
from ..kernels import kernel, support_factor
from .schema import h_factor, sound_speed
from .tables import tables

KIND_FLUID = KIND_REAL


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
    period: NDArray = field(default_factory=lambda: np.zeros(2))
    """The box [0, L) of each periodic direction (0: not periodic; a tank has none)."""
    gate: tuple[int, int] = (0, 0)
    """The first and last particle (counted from 1) of a gate that is lifted (a dam break's
    ``geometry.gate``): type II wall particles; (0, 0) when there is none."""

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
    g: NDArray           # gravity in the walls' state (Adami et al.) and the diffusion
    g_body: NDArray      # the body force the fluid feels (with the switch body_force)
    switches: Mapping[str, bool]  # sph_terms' switches, by name (:func:`switches`)
    w_self: float        # W(0, h), the particle's own term of Eq. (4)
    kernel_id: int
    lj_d: float
    lj_r0: float
    omega2: float = 0.0  # Omega^2 of a central body force -Omega^2 X (0: none; the drops')

    def with_switches(self, **changed: bool) -> Constants:
        """The same constants with some switches set otherwise (a problem that has no wall
        particles, or another body force), each by its name."""
        unknown = set(changed) - set(self.switches)
        if unknown:
            raise KeyError(f"no such switch: {', '.join(sorted(unknown))}")
        return dataclasses.replace(self, switches={**self.switches, **changed})


def switches(case: Case, force: NDArray | None = None) -> tuple[dict[str, bool], NDArray]:
    """The switches of sph_terms (every one, by its name) from the case's [routines] and
    numerics, and the body force that ``body_force`` adds: g with the full pressure, or,
    with the modified pressure and external forces off, the hydrostatic part taken out
    again (-g). A problem with another body force (a channel's driving force) gives it as
    ``force``: it is added with routines.external_forces."""
    num, r = case.numerics, case.routines
    full, modified = num.pressure == "full", num.pressure == "modified"
    gravity = np.array([0.0, -case.physics.gravity]) if force is None else force
    body = gravity if (r.external_forces and full) or force is not None else -gravity
    on = {
        "summation": num.density == "summation",
        "mass_conservation": r.mass_conservation,
        "density_diffusion": r.density_diffusion,
        "fourtakas": num.diffusion_form == "fourtakas",
        "pressure": r.pressure,
        "type2_walls": num.boundary == "type2" and r.boundary_conditions,
        "no_slip": num.wall == "no_slip",
        "surface_forces": r.surface_forces,
        "artificial_viscosity": r.artificial_viscosity,
        "morris_viscosity": r.morris_viscosity,
        "cspm": r.cspm,
        "body_force": (r.external_forces and full) or (
            not r.external_forces and modified and force is None),
        "momentum_equation": r.momentum_equation,
        "particle_shifting": r.particle_shifting,
    }
    names = tables().switches
    if set(on) != set(names):
        raise RuntimeError(f"the core's switches are {', '.join(names)}; this package sets "
                           f"{', '.join(on)}")
    return {name: bool(on[name]) for name in names}, body


def constants(case: Case, dx: float) -> Constants:
    """Smoothing length, sound speed, Tait stiffness (Eq. 8) and the rest."""
    g, p, n = case.geometry, case.physics, case.numerics
    h = h_factor(n) * dx
    c0 = sound_speed(case)
    b = float(core.tait_b(rho0=p.rho0, c0=c0, gamma=p.gamma))
    # with the modified pressure the hydrostatic part, and gravity with it, is taken out;
    # with routines.external_forces off there is no gravity
    gravity = np.array([0.0, -p.gravity])
    acting = gravity if n.pressure == "full" and case.routines.external_forces else np.zeros(2)
    w0, _ = kernel(n.kernel, np.zeros(1), h, 2)
    on, body = switches(case)
    return Constants(h=h, r_cut=support_factor(n.kernel) * h, c0=c0, b=b, g=acting,
                     g_body=body, switches=on, w_self=float(w0[0]),
                     kernel_id=KERNEL_IDS[n.kernel],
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
                n_fluid=n_fluid, dx=dx, planes=(normals, offsets))


def pressure(case: Case, cst: Constants, rho: NDArray) -> NDArray:
    """Step 4: the pressure of Eq. (8) (with the modified pressure, its dynamic part)."""
    phys = case.physics
    return core.tait_pressure(rho=rho, rho0=phys.rho0, b=cst.b, gamma=phys.gamma)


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


def displacements(tank: Tank, x0: NDArray) -> NDArray:
    """How far each fluid particle is from where it started, in m (in a periodic direction
    to the nearest image of its start: a particle that came back through the opposite side
    has moved by what it travelled)."""
    d = tank.x[: tank.n_fluid] - x0
    period = tank.period
    if np.any(period > 0):
        d -= period * np.round(np.divide(d, period, out=np.zeros_like(d), where=period > 0))
    return np.sqrt(np.einsum("ij,ij->i", d, d))

