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
# # Section 5.2: still water in a tank
#
# The paper's second problem (Section 5.2, Fig. 13): water at rest in a tank, which should
# stay at rest with the hydrostatic pressure P = ρ0 g (H − y). Here with the full Tait
# equation of state (Eq. 8) and gravity, from a hydrostatic start, type II walls
# (`cases/still_tank_eos.toml`), at dx = 0.02 m (the demo's size) for 2 s.

# %%
# %matplotlib inline
import os

from IPython.display import Markdown, display

import pysph_edu
from pysph_edu import explain

QUICK = os.environ.get("PYSPH_EDU_QUICK") == "1"  # make test-full: a coarser, shorter run

# %% [markdown]
# ## Eq. (8), the equation of state, as the Fortran computes it

# %%
display(Markdown(explain.routine_markdown("tait_pressure")))

# %%
case = pysph_edu.load_case("still_tank_eos", {"dx": 0.05, "t_end": 0.3} if QUICK
                           else {"dx": 0.02, "t_end": 2.0})
result = pysph_edu.run(case)
s = result.summary
print(f"{s['particles']} fluid particles, t = {s['t_end']:.2f} s after {s['steps']} steps")

# %% [markdown]
# ## Fig. 12: the pressure field and the pressure against depth

# %%
for fig in pysph_edu.plot(result):
    display(fig)

# %% [markdown]
# ## Against the reference: the hydrostatic pressure, particle by particle
#
# In % of ρ0 g H. The largest error sits in the top row, where the free surface cuts the
# kernel's support; the kinetic energy says how still the water stayed.

# %%
print(f"rms pressure error {100 * s['pressure_rms_error']:.2f} %, largest "
      f"{100 * s['pressure_max_error']:.2f} % of rho0 g H; largest displacement "
      f"{s['max_displacement_dx']:.2f} dx; kinetic energy at the end "
      f"{s['kinetic_energy_final']:.2g} J/m")
