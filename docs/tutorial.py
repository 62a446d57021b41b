"""Tutorial: run a small case, switch a routine off, and plot the difference.

    python docs/tutorial.py [OUT_DIR]

Read it top to bottom beside the paper: each step is one line of the Python API.
The test suite runs this file, so it stays true.
"""

import sys
from pathlib import Path

import matplotlib.pyplot as plt  # in a notebook: your backend, which pysph_edu leaves alone
import numpy as np

import pysph_edu

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/tutorial")

# 1. A case is a TOML file; load the paper's plate (Section 5.1) at a small size.
case = pysph_edu.load_case("heat_plate", {"particles_per_side": 20})
print("routines switched on (Fig. 10):", ", ".join(pysph_edu.case.enabled(case.routines)))

# 2. Run it. The result carries the fields and the figures of summary.json.
plain = pysph_edu.run(case, out_dir=out / "plain", overwrite=True)  # again and again
print(f"paper's setting: stops at t = {plain.summary['t_end']:.3f} s, mean error "
      f"{plain.summary['mean_abs_error']:.3f} degC")

# 3. Switch one routine on (CSPM, the kernel-truncation correction) and run again.
corrected = pysph_edu.run(case.with_(cspm=True), out_dir=out / "cspm", overwrite=True)
print(f"with CSPM:       stops at t = {corrected.summary['t_end']:.3f} s, mean error "
      f"{corrected.summary['mean_abs_error']:.3f} degC")

# 4. Read a run back from its folder, as a notebook would a day later.
again = pysph_edu.load(out / "plain")
assert np.array_equal(again.final["temperature"], plain.temperature)

# 5. Plot what the correction changed: the error of each run along the hot side.
n = case.geometry.particles_per_side
row = slice(n * (n - 1), n * n)  # the row of particles next to the hot side
x = plain.x_real[row, 0]
fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(x, plain.error[row], "o-", label="paper's setting (type I, no correction)")
ax.plot(x, corrected.error[row], "s-", label="with CSPM")
ax.axhline(0, color="k", lw=0.5)
ax.set_xlabel("x (m), along the row next to the hot side")
ax.set_ylabel("T_SPH - T_series (degC)")
ax.legend()
out.mkdir(parents=True, exist_ok=True)
fig.savefig(out / "tutorial_difference.png", dpi=110, bbox_inches="tight")
print(f"figure: {out / 'tutorial_difference.png'}")

# 6. The paper's figures for a run, drawn with matplotlib's object-oriented API from its folder
# alone (a fresh session draws them the same way): files in the run's folder, and the backend
# of this session (a notebook's inline one) is left as it was.
print("the paper's figures:", ", ".join(p.name for p in again.figures()))
print(again)  # one line: the folder, its case, its snapshots
