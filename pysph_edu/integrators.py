"""Step 11 of the flowchart (Fig. 8) for a fluid: the two time integrators.

Each one owns the state it keeps between steps (the half-step values), advances
the fluid particles by one step ``dt`` and calls ``evaluate`` (steps 2 to 10,
which fill the accelerations and density rates) where its scheme needs them.
The arrays are flat views of the fluid rows (x and v as dim*n values), updated
in place by ``sph_integration::explicit_euler``; ``reflect`` (walls as planes)
is called after each drift.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ._fortran import core, note


@dataclass
class FluidArrays:
    """Flat views of the fluid rows: positions, velocities, accelerations, densities and
    density rates; ``continuity`` says whether the density is integrated (Eq. 9)."""

    x: NDArray
    v: NDArray
    a: NDArray
    rho: NDArray
    drho: NDArray
    continuity: bool


def _euler(dt: float, rate: NDArray, q: NDArray) -> None:
    core.explicit_euler(dt=dt, rate=rate, q=q)


class LeapFrog:
    """Liu & Liu's leap-frog: v and rho live at half steps, x at whole steps.

    Steps 2 to 10 are evaluated at x(n) with v(n) and rho(n) predicted; then
    v(n+1/2) = v(n-1/2) + (dt(n-1) + dt(n))/2 a(n) (v(-1/2) = v(0), dt(-1) = 0),
    x(n+1) = x(n) + dt(n) v(n+1/2), and the prediction for the next step with the
    step just taken: v(n+1) = v(n+1/2) + dt(n)/2 a(n); rho likewise.
    """

    def __init__(self, s: FluidArrays) -> None:
        self.s = s
        self.v_half, self.rho_half = np.empty_like(s.v), np.empty_like(s.rho)
        self.dt_prev = np.zeros(1)  # the step before; an array, so that a checkpoint holds it
        self.started = False

    def state(self) -> dict[str, NDArray]:
        return {"v_half": self.v_half, "rho_half": self.rho_half, "dt_prev": self.dt_prev}

    def step(self, dt: float, evaluate: Callable[[], None], reflect: Callable[[], None]) -> None:
        s = self.s
        note("leapfrog", "time_integration")
        if not self.started:  # the first step (a resumed run restores the half-step state)
            np.copyto(self.v_half, s.v)
            np.copyto(self.rho_half, s.rho)
            self.dt_prev[0] = 0.0
            self.started = True
        evaluate()                                    # a(n), drho(n): steps 2 to 10 at x(n)
        kick = 0.5 * (self.dt_prev[0] + dt)
        _euler(kick, s.a, self.v_half)                # v(n+1/2) = v(n-1/2) + kick a(n)
        if s.continuity:
            _euler(kick, s.drho, self.rho_half)       # rho(n+1/2) = rho(n-1/2) + kick drho(n)
        _euler(dt, self.v_half, s.x)                  # x(n+1) = x(n) + dt v(n+1/2)
        np.copyto(s.v, self.v_half)  # the walls as planes reflect the half-step velocity
        reflect()
        np.copyto(self.v_half, s.v)
        _euler(0.5 * dt, s.a, s.v)                    # v(n+1) ~ v(n+1/2) + dt/2 a(n)
        if s.continuity:
            np.copyto(s.rho, self.rho_half)
            _euler(0.5 * dt, s.drho, s.rho)           # rho(n+1) ~ rho(n+1/2) + dt/2 drho(n)
        self.dt_prev[0] = dt


class PredictorCorrector:
    """The predictor-corrector of Monaghan (1989): a half step with the last rates, steps 2
    to 10 there, then the whole step with the rates at the half step:
    v1 = v0 + dt a(1/2), x1 = x0 + dt (v0 + dt/2 a(1/2)), rho1 = rho0 + dt drho(1/2)."""

    def __init__(self, s: FluidArrays) -> None:
        self.s = s
        self.x0, self.v0, self.rho0 = np.empty_like(s.x), np.empty_like(s.v), np.empty_like(s.rho)
        self.started = True

    def state(self) -> dict[str, NDArray]:
        # named apart from the tank's own x0 (the initial positions), which a checkpoint holds too
        return {"x_step_start": self.x0, "v_step_start": self.v0, "rho_step_start": self.rho0}

    def step(self, dt: float, evaluate: Callable[[], None], reflect: Callable[[], None]) -> None:
        s = self.s
        note("predictor_corrector", "time_integration")
        np.copyto(self.x0, s.x)
        np.copyto(self.v0, s.v)
        np.copyto(self.rho0, s.rho)
        _euler(0.5 * dt, s.v, s.x)                    # predictor: x(1/2) = x0 + dt/2 v0
        _euler(0.5 * dt, s.a, s.v)                    #            v(1/2) = v0 + dt/2 a0
        if s.continuity:
            _euler(0.5 * dt, s.drho, s.rho)           #            rho(1/2) = rho0 + dt/2 drho0
        reflect()
        evaluate()                                    # a(1/2), drho(1/2): steps 2 to 10 there
        np.copyto(s.v, self.v0)
        _euler(0.5 * dt, s.a, s.v)                    # corrector: v0 + dt/2 a(1/2) ...
        np.copyto(s.x, self.x0)
        _euler(dt, s.v, s.x)                          #   x1 = x0 + dt (v0 + dt/2 a(1/2))
        _euler(0.5 * dt, s.a, s.v)                    #   v1 = v0 + dt a(1/2)
        if s.continuity:
            np.copyto(s.rho, self.rho0)
            _euler(dt, s.drho, s.rho)                 #   rho1 = rho0 + dt drho(1/2)
        reflect()


INTEGRATORS: dict[str, type[LeapFrog] | type[PredictorCorrector]] = {
    "leapfrog": LeapFrog, "predictor_corrector": PredictorCorrector}
"""The integrators by the names ``numerics.integrator`` takes."""
