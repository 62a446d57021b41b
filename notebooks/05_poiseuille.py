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
# # Poiseuille flow: Eq. (14) against its series
#
# Not in the paper: the flow with which Morris, Fox & Zhu (1997) verified the laminar
# viscosity of Eq. (14). A body force drives water from rest between two walls; the channel
# is periodic along the flow. The start-up has a series solution, compared at five times.

# %%
# %matplotlib inline
import os

from IPython.display import Markdown, display

import pysph_edu
from pysph_edu import explain

QUICK = os.environ.get("PYSPH_EDU_QUICK") == "1"  # make test-full: 10 particles across

# %% [markdown]
# ## Eq. (14), one pair, and the walls' no-slip velocity

# %%
display(Markdown(explain.routine_markdown("morris_pair")))
display(Markdown(explain.routine_markdown("wall_state")))

# %%
case = pysph_edu.load_case("poiseuille", {"particles_across": 10} if QUICK else {})
result = pysph_edu.run(case)
s = result.summary

# %%
for fig in pysph_edu.plot(result):
    display(fig)

# %% [markdown]
# ## Against the series
#
# The largest |v − v_series| over the particles, in v0 = F L² / (8ν), at each compared time.
# `scripts/validate_channels.py` runs 10, 20 and 40 particles across and prints the order.

# %%
for t, e in zip(s["compared_times"], s["velocity_errors_rel"], strict=True):
    print(f"t = {t:g} s: {100 * e:.2f} % of v0")
print(f"largest: {100 * s['max_velocity_error_rel']:.2f} %")
