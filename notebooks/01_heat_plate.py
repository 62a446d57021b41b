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
# # Section 5.1: heat diffusion in a flat plate
#
# The paper's first problem (Fraga Filho 2016, Section 5.1, Fig. 10): a square plate at 0 °C
# whose top side is held at 100 °C, solved with the SPH Laplacian of Eq. (13) and the
# explicit Euler step until the temperatures stop changing. The reference is the plate's
# series solution (Pletcher, Tannehill & Anderson 1997).
#
# Run top to bottom; `make test-full` runs this notebook small (`PYSPH_EDU_QUICK=1`).

# %%
# %matplotlib inline
import os

from IPython.display import Markdown, display

import pysph_edu
from pysph_edu import explain

QUICK = os.environ.get("PYSPH_EDU_QUICK") == "1"  # make test-full: a smaller plate

# %% [markdown]
# ## The equation and the routine that computes it
#
# Eq. (13) of the paper is the SPH Laplacian. Here is the Fortran routine that evaluates it,
# read from `fortran/sph_heat.f90` as it is: its comment block states the formula.

# %%
display(Markdown(explain.routine_markdown("laplacian")))

# %% [markdown]
# ## The paper's setting: 50 particles per side, the cubic spline, type I virtual particles

# %%
case = pysph_edu.load_case("heat_plate", {"particles_per_side": 20} if QUICK else {})
result = pysph_edu.run(case)
s = result.summary
print(f"{case.geometry.particles_per_side} particles per side: steady state at t = "
      f"{s['t_end']:.4f} s after {s['steps']} steps (the paper: 0.431 s)")

# %% [markdown]
# ## Fig. 9: the temperature field, and the error map against the series

# %%
for fig in pysph_edu.plot(result):
    display(fig)

# %% [markdown]
# ## Against the reference
#
# The series solution at the particles' positions: the mean and the largest difference.
# The largest sits next to a hot corner, where the plate's boundary condition jumps from
# 100 °C to 0 °C (the series itself converges slowly there).

# %%
print(f"mean |T_SPH - T_series| = {s['mean_abs_error']:.3f} degC, "
      f"largest {s['max_abs_error']:.2f} degC")
