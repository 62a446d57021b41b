"""Step 11 of the flowchart (Fig. 8) for a fluid: what each time integrator keeps.

The steps are Fortran, beside the equations they implement
(``fortran/sph_integration.f90``): ``leapfrog`` (Liu & Liu's leap-frog) and
``predictor`` with ``predictor_corrector`` (Monaghan 1989), each line one
``explicit_euler``, called by ``fluid_time_steps`` with steps 2 to 10 between
them. This module holds the arrays those routines update in place from step to
step, under the names a checkpoint gives them, so that a resumed run goes on
from the same half-step values.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


class IntegratorState:
    """The state one of the integrators keeps between steps, for ``n_fluid`` particles in
    ``dim`` dimensions: the leap-frog's half-step velocity and density and its last step,
    or the predictor-corrector's values at the start of the step."""

    ROUTINES = {"leapfrog": ("leapfrog",),
                "predictor_corrector": ("predictor", "predictor_corrector")}
    """The Fortran routines (sph_integration) that take a step of each integrator."""

    def __init__(self, name: str, n_fluid: int, dim: int) -> None:
        if name not in self.ROUTINES:
            raise ValueError(f"unknown integrator {name!r}; allowed: {', '.join(self.ROUTINES)}")
        self.name, self.n_fluid, self.dim = name, n_fluid, dim
        self.started = name != "leapfrog"  # the leap-frog sets its half step at the first one
        self.v_half, self.rho_half = np.zeros(dim * n_fluid), np.zeros(n_fluid)
        self.dt_prev = np.zeros(1)  # an array, so that a checkpoint holds it
        self.x_step_start, self.v_step_start = np.zeros(dim * n_fluid), np.zeros(dim * n_fluid)
        self.rho_step_start = np.zeros(n_fluid)

    @property
    def leapfrog(self) -> bool:
        return self.name == "leapfrog"

    def state(self) -> dict[str, NDArray]:
        """The arrays of this integrator that a checkpoint keeps (the tank's own x0, its
        initial positions, is named apart from the corrector's x_step_start)."""
        if self.leapfrog:
            return {"v_half": self.v_half, "rho_half": self.rho_half, "dt_prev": self.dt_prev}
        return {"x_step_start": self.x_step_start, "v_step_start": self.v_step_start,
                "rho_step_start": self.rho_step_start}

    def columns(self, flat: NDArray) -> NDArray:
        """A flat (dim * n_fluid) array as the (dim, n_fluid) columns Fortran reads: a view."""
        return flat.reshape(self.n_fluid, self.dim).T
