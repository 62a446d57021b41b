"""One run of a fluid, a step at a time, for :func:`pysph_edu.driver.run`: the loop of
Figs. 13 and 15, each pass of it one call of ``sph_loops::fluid_time_steps``.

:class:`TankRun` holds the particles (a :class:`~pysph_edu.fluid.state.Tank`), the
integrator's state and the loop's tally (sph_setup's counters, by name), and gives the
driver what it records: the histories, the checks of step 13, the summary.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._fortran import check, core, note
from ..case import Case
from ..errors import BlowUp
from ..integrators import IntegratorState
from ..progress import StageClock
from .calls import SEARCH_FAILED, evaluate, note_terms, packed
from .measures import bulk_edge, hydrostatic_errors, particles_outside, probe_pressures
from .result import FluidResult
from .schema import CHECK_EVERY, RECORD_EVERY, acoustic_dt
from .state import absolute_pressure, absolute_pressure_all, displacements, pressure
from .tables import Packed, tables

NON_FINITE = ("position", "velocity", "acceleration", "density", "density_rate", "pressure")
"""What sph_accuracy::check_fluid_state finds not finite (the names of its codes)."""


class KeptPairs:
    """The pair list ``sph_loops::fluid_time_steps`` keeps from one call to the next, in
    arrays of this side (no state lives in the compiled core between calls): the pairs,
    the fluid's positions at the search and the gate's lift then, and the counts
    (``counts[0]`` 1 while the list is valid). A list that outgrew the arrays comes back
    invalid, with the size it needs: :meth:`grow` makes them that large and a quarter more,
    and the next call searches again."""

    def __init__(self, n: int, n_fluid: int, dim: int) -> None:
        self.i = np.zeros(24 * n, dtype=np.int32)      # about twice a 2D tank's pairs
        self.j = np.zeros_like(self.i)
        self.x_listed = np.zeros((dim, n_fluid + 1), order="F")
        self.counts = np.zeros(6, dtype=np.int32)

    def grow(self, needed: int | None = None) -> None:
        needed = int(self.counts[5]) if needed is None else needed
        if needed > self.i.size:
            self.i = np.zeros(needed + needed // 4 + 64, dtype=np.int32)
            self.j = np.zeros_like(self.i)

    def arrays(self) -> dict[str, NDArray]:
        """The pairs of a valid list as a checkpoint keeps them (none of an invalid one): the
        SPH pairs, then the contour's (their sizes are in ``counts``)."""
        n_near, n_far = (int(c) for c in self.counts[1:3]) if self.counts[0] else (0, 0)
        top = self.i.size
        return {"kept_i": np.concatenate([self.i[:n_near], self.i[top - n_far:]]),
                "kept_j": np.concatenate([self.j[:n_near], self.j[top - n_far:]])}

    def restore(self, read: Callable[..., NDArray], n: int) -> None:
        """The pairs of :meth:`arrays` back, with ``counts`` already read: ``read(name,
        shape=..., kind=...)`` reads one array of a checkpoint, of the size the counts give
        (at most 64 pairs a particle, or the checkpoint is refused)."""
        n_near, n_far = (int(c) for c in self.counts[1:3]) if self.counts[0] else (0, 0)
        if n_near < 0 or n_far < 0 or n_near + n_far > 64 * n:
            raise ValueError("the checkpoint's pair list has an impossible size")
        self.grow(n_near + n_far)
        top = self.i.size
        for mine, name in ((self.i, "kept_i"), (self.j, "kept_j")):
            pairs = read(name, shape=(n_near + n_far,), kind="i")
            mine[:n_near], mine[top - n_far:] = pairs[:n_near], pairs[n_near:]


class TankRun:
    """One run of a tank, a step at a time, for :func:`pysph_edu.driver.run`.

    ``advance`` is one pass of the flowchart: the time step (11), steps 2 to 10
    evaluated by the integrator where its scheme needs them, and the step itself
    (11). ``check`` is step 13; output (12) is the driver's. What the loop carries from
    call to call is :attr:`tally` (sph_setup's slots, by name).
    """

    stop_reason = "t_end"

    def __init__(self, case: Case) -> None:
        self.case, num = case, case.numerics
        self.tank = case.problem.build(case)                  # 1 initial, 2 boundary conditions
        self.cst = case.problem.constants(case, self.tank.dx)
        nf, tank = self.tank.n_fluid, self.tank
        self.x0 = tank.x[:nf].copy()  # the initial positions (the displacement's origin)
        self.dvdt, self.drhodt = np.zeros_like(tank.x), np.zeros(tank.n)
        self.integrator = IntegratorState(num.integrator, nf, tank.x.shape[1])
        self.reflecting = case.routines.boundary_conditions and (
            num.boundary == "reflection" or num.wall_backstop)
        self.tally: Packed = tables().tally.new()   # t, step, bounces, work, ... by name
        self.tally["dt_range"] = [math.inf, 0.0]
        self.tally["started"] = int(self.integrator.started)
        self.pair_steps_start = self.searches_start = 0.0
        self.pairs = KeptPairs(tank.n, nf, tank.x.shape[1])  # the loop's list, call to call
        self._loop_arrays: tuple[NDArray, NDArray, NDArray] | None = None  # advance's
        self.energy0 = math.nan  # the fluid's energy at t = 0 (kinetic + potential + elastic)
        self.next_output = 0.0
        self.stopped_by = self.stop_reason
        self.clock = StageClock()
        self.record_at_ends = True
        self.t_stop, self.record_every = num.t_end, RECORD_EVERY
        self.check_every = CHECK_EVERY if case.routines.accuracy else 0

    # ------------------------------------------------------------ the tally, by name

    @property
    def t(self) -> float:
        return self.tally["t"]

    @property
    def step(self) -> int:
        return self.tally["step"]

    @property
    def dt(self) -> float:
        """The last step taken."""
        return self.tally["dt_taken"]

    @property
    def n_pairs(self) -> int:
        return self.tally["n_pairs"]

    @property
    def bounces(self) -> int:
        return self.tally["bounces"]

    @property
    def penetration(self) -> float:
        """How deep any fluid particle has been behind a wall plane so far, m."""
        return self.tally["penetration"]

    @property
    def lifted(self) -> float:
        """How far a gate has lifted, m."""
        return self.tally["lifted"]

    @property
    def n_surface(self) -> int:
        """Particles the last shifting left alone as free-surface ones."""
        return self.tally["n_surface"]

    @property
    def work(self) -> NDArray:
        """The energy budget's work so far, J per metre (its entries: tables().budget)."""
        return self.tally["work"]

    # ------------------------------------------------------------ the state carried

    @property
    def kind(self) -> NDArray:
        return self.tank.kind

    def carried(self) -> dict[str, NDArray]:
        """The arrays that carry the run from one step to the next (checkpoint, last good)."""
        tank = self.tank
        return {"x": tank.x, "v": tank.v, "rho": tank.rho, "p": tank.p, "m": tank.m,
                "dvdt": self.dvdt, "drhodt": self.drhodt, "x0": self.x0,
                **self.integrator.state(), "list_counts": self.pairs.counts,
                "x_listed": self.pairs.x_listed}

    def kept_arrays(self) -> dict[str, NDArray]:
        """The pair list the loop keeps, for a checkpoint: a resumed run steps on the same
        list, bit for bit (its size is the state's, so not among :meth:`carried`)."""
        return self.pairs.arrays()

    def restore_kept(self, read: Callable[..., NDArray]) -> None:
        """The pair list of :meth:`kept_arrays` from a checkpoint (after :meth:`carried`)."""
        self.pairs.restore(read, self.tank.n)

    def scalars(self) -> dict[str, Any]:
        """The tally by name (what the loop carries), the next snapshot's time and the
        energy at t = 0."""
        return {**self.tally.as_dict(), "next_output": self.next_output,
                "energy0": self.energy0}

    def restore(self, scalars: dict[str, Any]) -> None:
        """The scalars of :meth:`scalars`, as a checkpoint holds them (checked by the driver's
        schema: no other name is set)."""
        for name in self.tally:
            self.tally[name] = scalars[name]
        self.next_output, self.energy0 = scalars["next_output"], scalars["energy0"]
        self.pair_steps_start = self.tally["pair_steps"]
        self.searches_start = self.tally["searches"]
        self.integrator.started = True
        self.tally["started"] = 1

    # ------------------------------------------------------------ the loop

    def start(self) -> None:
        """Steps 2 to 10 at t = 0: the rates the first step needs."""
        self.tally["n_pairs"] = evaluate(self.case, self.cst, self.tank, self.dvdt, self.drhodt)
        self.energy0 = sum(self.energy())

    def done(self) -> bool:
        return not self.t < self.case.numerics.t_end - 1e-12

    def advance(self, clock: StageClock) -> None:
        """The steps up to the next record, check or snapshot (at most 10), in one call of
        ``sph_loops::fluid_time_steps``: each one 11 the time step, 2-10 (the search and the
        rates) and 11 the integrator, as the loop takes them one at a time."""
        num, r, tank = self.case.numerics, self.case.routines, self.tank
        self.clock = clock
        n = self.record_every - self.step % self.record_every
        if self.check_every:
            n = min(n, self.check_every - self.step % self.check_every)
        if self._loop_arrays is None:  # what stays the same from call to call, once
            normals, offsets = tank.planes
            self._loop_arrays = (*packed(self.case, self.cst, tank, {
                "leapfrog": int(self.integrator.leapfrog),
                "integrate_density": int(num.density == "continuity"),
                "check": int(bool(self.check_every)), "reflecting": int(self.reflecting),
                "n_steps": n, **self.gate_settings()}, {
                "nu_cfl": self.case.physics.viscosity if r.morris_viscosity else 0.0,
                "skin": num.skin * tank.dx, "courant": num.courant, "fixed_dt": num.fixed_dt,
                "dt_floor": num.dt_floor, "t_end": self.stop_time(),
                "t_output": self.next_output, "restitution": num.restitution,
                "shift": num.shifting_coefficient, **self.gate_constants()}),
                np.asfortranarray(np.vstack([normals, offsets[None, :]])))
        settings, constants, planes = self._loop_arrays
        t = tables()  # what changes: the steps of this call, the times it stops at
        Packed(t.settings, settings)["n_steps"] = n
        timing = Packed(t.constants, constants)
        timing["t_end"], timing["t_output"] = self.stop_time(), self.next_output
        status = core.fluid_time_steps(
            n_fluid=tank.n_fluid, settings=settings, constants=constants,
            planes=planes, x=tank.x.T,
            v=tank.v.T, m=tank.m, rho=tank.rho, p=tank.p, dvdt=self.dvdt.T, drhodt=self.drhodt,
            stepper=self.integrator.stepper, tally=self.tally.array, list_i=self.pairs.i,
            list_j=self.pairs.j, x_listed=self.pairs.x_listed, list_counts=self.pairs.counts)
        self.pairs.grow()
        self.integrator.started = bool(self.tally["started"])
        seconds = self.tally["seconds"]
        clock.lap("integration")
        clock.seconds["search"] += seconds[0]
        clock.seconds["forces"] += seconds[1]
        clock.seconds["integration"] -= seconds[0] + seconds[1]
        self._note_loop()
        # the steps taken are counted first: a search that met a non-finite position says
        # so here, and the driver's step 13 then names the particle, at the right step
        check("fluid_time_steps", status, SEARCH_FAILED)
        if self.tally["stopped"] == tables().stops["bad_dt"]:
            self.check(self.dt)  # 13: name what went bad (a NaN dt stops the run in any case)

    def gate_settings(self) -> dict[str, Any]:
        """The settings of a gate that is lifted (``gate``, ``gate_law``): none in a tank (a
        dam break's run, which lifts one, gives them)."""
        return {}

    def gate_constants(self) -> dict[str, Any]:
        """The constants of a gate that is lifted (``gate_scale``, ``gate_top``)."""
        return {}

    def energy(self) -> tuple[float, float, float]:
        """The fluid's kinetic, potential and elastic energy now, J per metre of depth
        (``sph_budget::fluid_energy``; the potential in the body force the run applies)."""
        tank, nf, phys, cst = self.tank, self.tank.n_fluid, self.case.physics, self.cst
        g = cst.g_body if cst.switches["body_force"] else np.zeros(2)
        kinetic, potential, elastic, status = core.fluid_energy(
            n_fluid=nf, g=g, x=tank.x.T, v=tank.v.T, m=tank.m, rho=tank.rho, rho0=phys.rho0,
            b=cst.b, gamma=phys.gamma, omega2=cst.omega2)
        check("fluid_energy", status)
        note("tait_elastic_energy", "")
        return float(kinetic), float(potential), float(elastic)

    def stop_time(self) -> float:
        """The time the next call of the loop must not step past: the run's end (a problem
        that compares at given times stops at each of them too)."""
        return float(self.case.numerics.t_end)

    def _note_loop(self) -> None:
        """The routines the Fortran loop called, noted in the run's record by their names:
        the loop's own, then each term's (its tally's ``ran``)."""
        num = self.case.numerics
        for name in (*self.integrator.ROUTINES[num.integrator], "explicit_euler",
                     "search_pairs", f"{num.search}_search", "fluid_rates"):
            note(name, "")
        if self.case.routines.boundary_conditions:  # the walls' penetration (a drop has no
            note("plane_depth", "")                  # walls: a plane out of reach stands in)
        if num.fixed_dt <= 0:
            note("cfl_time_step", "")
        if self.reflecting:
            note("reflect_planes", "")
        if self.tank.gate != (0, 0):
            note("gate_lift", "")
        note_terms(self.case, self.tally)

    def time_step(self) -> tuple[float, int]:
        """Step 11's time step from the CFL condition at this state (or ``fixed_dt``), and
        which limit set it (0 fixed, 1 acoustic, 2 viscous, 3 force)."""
        num, nf = self.case.numerics, self.tank.n_fluid
        if num.fixed_dt > 0:
            return num.fixed_dt, 0
        nu = self.case.physics.viscosity if self.case.routines.morris_viscosity else 0.0
        dt, limit, status = core.cfl_time_step(courant=num.courant, h=self.cst.h,
                                               c0=self.cst.c0, nu=nu, v=self.tank.v[:nf].T,
                                               dvdt=self.dvdt[:nf].T)
        check("cfl_time_step", status, "the step is not a finite positive number")
        return float(dt), int(limit)

    def check(self, dt: float | None = None) -> None:
        """Step 13 (``sph_accuracy::check_fluid_state``): stop on a non-finite value, a
        particle far outside the tank, a density far from rho0 or a collapsing time step,
        naming the step, time, particle and quantity."""
        tank, nf, num = self.tank, self.tank.n_fluid, self.case.numerics
        where = f"at step {self.step}, t = {self.t:.6g} s"
        box = self.box()
        found, particle = core.check_fluid_state(
            x=tank.x[:nf].T, v=tank.v[:nf].T, dvdt=self.dvdt[:nf].T, rho=tank.rho[:nf],
            drhodt=self.drhodt[:nf], p=tank.p[:nf], box=box, rho0=self.case.physics.rho0,
            max_deviation=num.max_density_deviation)
        a = int(particle) - 1
        codes = tables().found
        what = {code: name for name, code in codes.items()}.get(int(found), "")
        if what in NON_FINITE:
            raise BlowUp(f"non-finite {what.replace('_', ' ')} of fluid particle {a} {where}",
                         self.step, self.t)
        if found == codes["left_domain"]:
            raise BlowUp(f"fluid particle {a} left the domain {where}: at "
                         f"({tank.x[a, 0]:.4g}, {tank.x[a, 1]:.4g}) m", self.step, self.t)
        if found == codes["density_deviation"]:
            deviation = abs(tank.rho[a] / self.case.physics.rho0 - 1.0)
            raise BlowUp(f"density of fluid particle {a} is {tank.rho[a]:.6g} kg/m^3, "
                         f"{100 * deviation:.1f} % from rho0 (allowed "
                         f"{100 * num.max_density_deviation:.0f} %) {where}", self.step, self.t)
        if dt is not None and not dt >= num.dt_floor:  # NaN too: no field to blame, the step
            raise BlowUp(f"time step {dt:.3g} s below the floor {num.dt_floor:.3g} s {where}",
                         self.step, self.t)

    def box(self) -> NDArray:
        """Where a fluid particle may be (x_min, x_max, y_min, y_max) before step 13 says it
        left the domain: four spacings beyond the tank's walls, ten heights up."""
        geo, margin = self.case.geometry, 4.0 * self.tank.dx
        return np.array([-margin, geo.tank_width + margin, -margin, 10.0 * geo.tank_height])

    def finish(self) -> None:
        """The saved state at one time: the pressure from the final density."""
        if self.case.routines.pressure:
            nf = self.tank.n_fluid
            self.tank.p[:nf] = pressure(self.case, self.cst, self.tank.rho[:nf])

    # ------------------------------------------------------------ what the driver records

    def history_row(self) -> dict[str, float]:
        tank, nf, dx = self.tank, self.tank.n_fluid, self.tank.dx
        xf = tank.x[:nf]
        rms, worst = hydrostatic_errors(self.case, self.cst, tank) \
            if self.case.problem.hydrostatic else (math.nan, math.nan)
        near_wall = xf[:, 0] < 2.0 * dx
        kinetic, potential, elastic = self.energy()
        budget = {f"work_{name}": float(w)
                  for name, w in zip(tables().budget, self.work, strict=True)}
        return {
            "t": self.t,
            # the front as the experiments saw it: the far edge of the outermost particle of
            # the connected layer (a particle is dx wide), so that Z(0) = 1 at the column's edge
            "front": bulk_edge(xf[:, 0], 2.0 * dx) + 0.5 * dx,
            "height": bulk_edge(xf[near_wall, 1], 2.0 * dx) + 0.5 * dx,
            "kinetic_energy": kinetic, "potential_energy": potential,
            "elastic_energy": elastic, **budget,
            # what the budget leaves unexplained: E - E0 less the work of the terms that
            # are not conservative (0 up to the time integration's error)
            "energy_residual": kinetic + potential + elastic - self.energy0 - float(
                self.work.sum()),
            "gate_lift": self.lifted, **self.probe_pressures(),
            "pressure_rms": rms, "pressure_max": worst,
            "displacement": float(displacements(tank, self.x0).max()),
        }

    def probe_pressures(self) -> dict[str, float]:
        """The pressure at each probe of ``[[probes]]`` (:func:`.measures.probe_pressures`)."""
        return probe_pressures(self.case, self.cst, self.tank)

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
                "p": absolute_pressure_all(self.case, tank), "kind": tank.kind}

    def frame(self) -> dict[str, Any]:
        """What a frame of Fig. 14 needs."""
        self.finish()
        tank = self.tank
        return {"t": self.t, "x": tank.x.copy(), "p": absolute_pressure(self.case, tank),
                "speed": np.linalg.norm(tank.v[: tank.n_fluid], axis=1)}

    def summary(self, loop_time: float, steps_run: int) -> dict[str, Any]:
        num, r, tank, nf = self.case.numerics, self.case.routines, self.tank, self.tank.n_fluid
        pair_steps = self.tally["pair_steps"] - self.pair_steps_start
        limits, dt_range = self.tally["dt_limits"], self.tally["dt_range"]
        return {
            "kernel": num.kernel, "boundary": num.boundary, "integrator": num.integrator,
            "density": num.density, "pressure": num.pressure, "cspm": r.cspm,
            "particles": nf, "virtual_particles": tank.n - nf, "dx": tank.dx, "h": self.cst.h,
            "c0": self.cst.c0,
            "particle_steps_per_s": nf * steps_run / loop_time if loop_time > 0 else 0.0,
            "ns_per_pair": 1e9 * loop_time / max(pair_steps, 1),
            "pairs_per_step": pair_steps / max(steps_run, 1),
            "searches_per_step": (self.tally["searches"] - self.searches_start) / max(steps_run, 1),
            "dt_limited_by": {name: int(limits[k]) for k, name in (
                (1, "acoustic"), (2, "viscous"), (3, "force"), (0, "fixed"))},
            "dt_min": float(dt_range[0]), "dt_max": float(dt_range[1]),
            "wall_bounces": self.bounces,
            "particles_outside": particles_outside(self.case, tank),
            "wall_penetration_max_dx": self.penetration / tank.dx,
            "max_displacement_dx": float(displacements(tank, self.x0).max() / tank.dx),
        }

    def final_arrays(self, history: dict[str, NDArray]) -> dict[str, NDArray]:
        tank = self.tank
        return {"x": tank.x, "v": tank.v, "rho": tank.rho, "p": tank.p, "kind": tank.kind,
                "x0": self.x0, **{f"history_{k}": v for k, v in history.items()}}

    def compare(self, history: dict[str, NDArray]) -> tuple[dict[str, Any], dict[str, NDArray]]:
        return self.case.problem.reference(self.case, self.tank, history), {}

    def about(self) -> str:
        tank, cst = self.tank, self.cst
        dt, _ = self.time_step()
        return (f"{tank.n_fluid} fluid + {tank.n - tank.n_fluid} virtual particles, h = "
                f"{cst.h:.4g} m, c0 = {cst.c0:.4g} m/s, B = {cst.b:.4g} Pa, first dt {dt:.3g} s "
                f"(acoustic limit {acoustic_dt(self.case):.3g} s), about "
                f"{self.case.numerics.t_end / dt:,.0f} steps")

    def result(self, summary: dict[str, Any], history: dict[str, NDArray],
               frames: list[dict[str, Any]], out: Path | None) -> FluidResult:
        return FluidResult(case=self.case, tank=self.tank, x0=self.x0, summary=summary,
                           history=history, frames=frames, out_dir=out)

