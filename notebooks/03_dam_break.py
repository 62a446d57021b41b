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
# # Section 5.3: the dam break
#
# The paper's third problem (Section 5.3, Fig. 15): a water column a = 0.146 m wide and 2a
# high let go at t = 0 in a tank 4a wide, against the experiments of Martin & Moyce (1952)
# and Koshizuka & Oka (1996). The case file's resolution is a/32 (2,048 particles).

# %%
# %matplotlib inline
import os

from IPython.display import Markdown, display

import pysph_edu
from pysph_edu import explain

QUICK = os.environ.get("PYSPH_EDU_QUICK") == "1"  # make test-full: a/16 to t = 0.4 s

# %% [markdown]
# ## Eq. (6), the pressure gradient, one pair at a time

# %%
display(Markdown(explain.routine_markdown("pressure_pair")))

# %%
case = pysph_edu.load_case("dam_break", {"dx": 0.146 / 16, "t_end": 0.4} if QUICK else {})
result = pysph_edu.run(case)
s = result.summary
print(f"{s['particles']} fluid particles, t = {s['t_end']:.2f} s after {s['steps']} steps")

# %% [markdown]
# ## Fig. 14, the snapshots, and the front and height against the experiments

# %%
for fig in pysph_edu.plot(result):
    display(fig)

# %% [markdown]
# ## Against the reference
#
# The instant release runs ahead of both experiments, whose gate took time to lift: the
# comparison is given with no time shift, and after the one shift of T that fits Martin &
# Moyce best (a fitted number, printed with it).

# %%
if "front_error_mean" in s:
    print(f"front against Martin & Moyce, no shift: mean {100 * s['front_error_mean']:.1f} %, "
          f"largest {100 * s['front_error_max']:.1f} %")
    print(f"after the shift T - {s['front_best_shift_T']:.3f}: mean "
          f"{100 * s['front_error_mean_after_shift']:.1f} %")
else:
    print("the run ended before the experiments' window T >= 0.5")
