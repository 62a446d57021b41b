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
# # Couette flow: a moving wall drags the water
#
# The upper wall is set moving at V0 at t = 0 (Morris, Fox & Zhu 1997); its particles keep
# their places and carry the wall's velocity, which the no-slip condition mirrors. The
# start-up has a series solution.

# %%
# %matplotlib inline
import os

from IPython.display import Markdown, display

import pysph_edu
from pysph_edu import explain

QUICK = os.environ.get("PYSPH_EDU_QUICK") == "1"  # make test-full: 10 particles across

# %% [markdown]
# ## The pairs across the periodic seam: the nearest image

# %%
display(Markdown(explain.routine_markdown("periodic_image")))

# %%
case = pysph_edu.load_case("couette", {"particles_across": 10} if QUICK else {})
result = pysph_edu.run(case)
s = result.summary
for fig in pysph_edu.plot(result):
    display(fig)

# %% [markdown]
# ## Against the series
#
# The impulsive start is the hardest moment: the largest error is at the first compared
# time, near the moving wall.

# %%
for t, e in zip(s["compared_times"], s["velocity_errors_rel"], strict=True):
    print(f"t = {t:g} s: {100 * e:.2f} % of V0")
print(f"largest: {100 * s['max_velocity_error_rel']:.2f} %")
