# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # A free surface with an exact solution: the elliptical drop
#
# A circle of water with no walls and no gravity starts with the velocity u = -A0 x,
# v = A0 y (Monaghan 1994). An incompressible inviscid fluid stays an ellipse, its semi-axes
# R a along x and R/a along y, with A' = A^2 (a^4 - 1)/(a^4 + 1), a' = -a A: the whole surface
# is free, and its exact place is known at every instant. The drop runs the dam break's own
# fluid scheme, so that what it verifies is what the dam break's surge relies on.

# %%
# %matplotlib inline
import math
import os

from IPython.display import Markdown, display

import pysph_edu
from pysph_edu import explain

QUICK = os.environ.get("PYSPH_EDU_QUICK") == "1"  # make test-full: R/dx = 8 and 12, to 0.004 s

# %% [markdown]
# ## The force at the surface: Eq. (6), as the Fortran computes it, pair by pair
#
# At a free surface the particles' supports are cut, and the missing neighbours count as
# fluid at zero pressure: exactly the free surface's condition, p = 0 beyond it.

# %%
display(Markdown(explain.routine_markdown("pressure_pair")))

# %%
sizes = (8, 12) if QUICK else (20, 40)
extra = {"t_end": 0.004} if QUICK else {}
results = {n: pysph_edu.run(pysph_edu.load_case(
    "elliptical_drop", {"particles_per_radius": n, **extra})) for n in sizes}

# %% [markdown]
# ## The drop beside its exact ellipse, at two resolutions

# %%
for n, r in results.items():
    print(f"R/dx = {n}")
    for fig in pysph_edu.plot(r):
        display(fig)

# %% [markdown]
# ## How far from the exact ellipse, and how fast that falls
#
# The semi-major axis is measured where the outermost particle's far edge is: its centre
# plus half its first spacing, stretched as its own distance from the centre has been.

# %%
for n, r in results.items():
    s = r.summary
    print(f"R/dx = {n:>3}: semi-major {100 * s['semi_major_error_rel']:.3f} %, semi-minor "
          f"{100 * s['semi_minor_error_rel']:.3f} %, centre pressure "
          f"{100 * s['centre_pressure_error_rel']:.2f} %, kinetic energy "
          f"{100 * s['kinetic_energy_error_rel']:.2f} % off at t = {s['t_end']:.4g} s")
errors = [results[n].summary["semi_major_error_rel"] for n in sizes]
order = math.log(errors[0] / errors[1]) / math.log(sizes[1] / sizes[0])
print(f"observed order of the semi-major error from R/dx = {sizes[0]} to {sizes[1]}: "
      f"{order:.2f}")
# three or more levels give the order by least squares and the numerical uncertainty
# (Eca & Hoekstra 2014, pysph_edu.uncertainty.estimate): scripts/validate_free_surface.py
# runs R/dx = 20, 40, 80
