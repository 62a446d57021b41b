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
# # Switching routines on and off
#
# A case file names the routines of the flowchart (Fig. 8) it switches on, in `[routines]`.
# Flip one and run again: the result moves, and the comparison with the reference says by
# how much. Two examples: the plate with the CSPM correction of the kernel's truncation
# (Section 4), and the dam break without its artificial viscosity.

# %%
# %matplotlib inline
import os
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

import pysph_edu
from pysph_edu import explain

QUICK = os.environ.get("PYSPH_EDU_QUICK") == "1"  # make test-full: smaller runs
out = Path(os.environ.get("PYSPH_EDU_OUT") or tempfile.mkdtemp(prefix="pysph_edu_toggles_"))

# %% [markdown]
# ## 1. The plate, with and without CSPM
#
# A case is a TOML file; `load_case` reads it, and `with_` changes one key.

# %%
case = pysph_edu.load_case("heat_plate", {"particles_per_side": 20})
print("routines switched on (Fig. 10):", ", ".join(pysph_edu.case.enabled(case.routines)))
plain = pysph_edu.run(case, out_dir=out / "plain")
corrected = pysph_edu.run(case.with_(cspm=True), out_dir=out / "cspm")
for name, r in (("paper's setting", plain), ("with CSPM", corrected)):
    print(f"{name:>16}: stops at t = {r.summary['t_end']:.3f} s, mean error "
          f"{r.summary['mean_abs_error']:.3f} degC")

# %% [markdown]
# What CSPM does, read from its Fortran source:

# %%
display(Markdown(explain.routine_markdown("cspm_laplacian_weights")))

# %% [markdown]
# A run is kept in its folder: read it back, as a notebook would a day later, and plot what
# the correction changed along the row next to the hot side.

# %%
again = pysph_edu.load(out / "plain")
assert np.array_equal(again.final["temperature"], plain.temperature)
n = case.geometry.particles_per_side
row = slice(n * (n - 1), n * n)
fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(plain.x_real[row, 0], plain.error[row], "o-", label="paper's setting")
ax.plot(plain.x_real[row, 0], corrected.error[row], "s-", label="with CSPM")
ax.axhline(0, color="k", lw=0.5)
ax.set_xlabel("x (m), along the row next to the hot side")
ax.set_ylabel("T_SPH - T_series (degC)")
ax.legend()
plt.show()

# %% [markdown]
# ## 2. The dam break without its artificial viscosity

# %%
size = {"dx": 0.146 / 16, "t_end": 0.3} if QUICK else {"dx": 0.146 / 16, "t_end": 1.0}
base = pysph_edu.load_case("dam_break", size)
runs = {}
for label, changed in (("as the case file has it", base),
                       ("artificial viscosity off", base.with_(artificial_viscosity=False))):
    runs[label] = pysph_edu.run(changed)
    s = runs[label].summary
    print(f"{label:>24}: {s['steps']} steps, front error "
          f"{100 * s.get('front_error_mean', float('nan')):.1f} % (mean, no shift)")

# %%
fig, ax = plt.subplots(figsize=(6, 4))
for label, r in runs.items():
    ax.plot(r.history["t"], r.history["kinetic_energy"], label=label)
ax.set_xlabel("t (s)")
ax.set_ylabel("kinetic energy (J/m)")
ax.legend()
plt.show()
