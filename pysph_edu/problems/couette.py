"""Couette flow: the upper wall set moving at t = 0 drags the water between two walls.

The setting of Morris, Fox & Zhu (1997, sect. 5.2): L = 1e-3 m, nu = 1e-6 m^2/s,
rho0 = 1000 kg/m^3, the upper wall at V0 = 1.25e-5 m/s (Re = 1.25e-2), no body force.
The start-up from rest is compared with its series
(:func:`pysph_edu.reference.channel_velocity`) at the case's figure times. Everything
else is the channel's (:mod:`.channel`).
"""

from __future__ import annotations

from ..case import Case, CaseError
from .channel import ChannelProblem


class Couette(ChannelProblem):
    """Flow dragged by a moving wall, against its start-up series."""

    name = "couette"
    golden = {"couette": {"particles_across": 8, "t_end": 0.05}}
    """The bundled case at the size the numbers guard runs it (scripts/golden.py)."""

    def check(self, case: Case) -> None:
        super().check(case)
        if case.physics.body_force != 0 or case.physics.wall_speed == 0:
            raise CaseError(f"{case.source}: physics.body_force = {case.physics.body_force!r}, "
                            f"wall_speed = {case.physics.wall_speed!r}: Couette flow is dragged "
                            "by the upper wall alone; allowed: body_force = 0 and wall_speed "
                            "nonzero (a body force is the Poiseuille problem)")


PROBLEM = Couette()
"""Couette flow, as the registry (:mod:`pysph_edu.problems`) finds it."""
