"""Poiseuille flow: a body force drives water between two walls at rest.

The setting of Morris, Fox & Zhu (1997, sect. 5.1): L = 1e-3 m, nu = 1e-6 m^2/s,
rho0 = 1000 kg/m^3, F = 1e-4 m/s^2, so that the steady centre speed is
v0 = F L^2 / (8 nu) = 1.25e-5 m/s and Re = v0 L / nu = 1.25e-2. The start-up from rest
is compared with its series (:func:`pysph_edu.reference.channel_velocity`) at the case's
figure times. Everything else is the channel's (:mod:`.channel`).
"""

from __future__ import annotations

from ..case import Case, CaseError
from .channel import ChannelProblem


class Poiseuille(ChannelProblem):
    """Body-force-driven flow between two no-slip walls, against its start-up series."""

    name = "poiseuille"
    golden = {"poiseuille": {"particles_across": 10, "t_end": 0.01}}
    """The bundled case at the size the numbers guard runs it (scripts/golden.py)."""

    def check(self, case: Case) -> None:
        super().check(case)
        if case.physics.wall_speed != 0 or case.physics.body_force == 0:
            raise CaseError(f"{case.source}: physics.wall_speed = {case.physics.wall_speed!r}, "
                            f"body_force = {case.physics.body_force!r}: Poiseuille flow is "
                            "driven by the body force between walls at rest; allowed: "
                            "wall_speed = 0 and body_force nonzero (a moving wall is the "
                            "Couette problem)")


PROBLEM = Poiseuille()
"""Poiseuille flow, as the registry (:mod:`pysph_edu.problems`) finds it."""
