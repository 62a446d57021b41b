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
# # The Taylor-Green vortex, and why particle shifting exists
#
# Vortices in a box periodic in both directions decay by viscosity alone, with an exact
# solution (Taylor & Green 1937; PySPH's setting, Re = 100). The paper's scheme as it is
# (continuity, Tait, Eq. 14, no artificial viscosity) lets the particles line up along the
# stretching directions until the lattice tears and the flow dies; the particle shifting of
# Lind et al. (2012) keeps them evenly spread.

# %%
# %matplotlib inline
import os

from IPython.display import Markdown, display

import pysph_edu
from pysph_edu import explain

QUICK = os.environ.get("PYSPH_EDU_QUICK") == "1"  # make test-full: nx = 16 to t = 0.5 s

# %% [markdown]
# ## The shifting, as the Fortran computes it

# %%
display(Markdown(explain.routine_markdown("particle_shifting")))

# %%
size = {"nx": 16, "t_end": 0.5} if QUICK else {"nx": 25}
results = {}
for label, shifting in (("the paper's scheme", False), ("with particle shifting", True)):
    results[label] = pysph_edu.run(pysph_edu.load_case(
        "taylor_green", {**size, "particle_shifting": shifting}))

# %%
for label, r in results.items():
    print(label)
    for fig in pysph_edu.plot(r):
        display(fig)

# %% [markdown]
# ## Against the exact vortex (PySPH's errors)

# %%
for label, r in results.items():
    s = r.summary
    print(f"{label:>24}: L1 of the speed {s['l1_velocity_error']:.4f}, largest speed against "
          f"the exact decay {s['max_speed_decay_error']:.4f}")
