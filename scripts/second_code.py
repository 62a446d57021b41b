"""Two codes on one tank: pysph-edu's dam break at TrixiParticles.jl's settings beside their
published 2D reference runs (pysph_edu/data/trixiparticles_*.csv, MIT licence), then one
setting at a time changed from theirs to dam_break_lobovsky's, each change's effect printed.

    python scripts/second_code.py [--out DIR] [--workers 2] [--quick]

1. ``cases/dam_break_second_code.toml`` at H/40 and H/80 (``--quick``: H/40 alone) against
   their run at the same H/dx: the particle-centre front's t* at Z = x/W = 2.5 and its Z at
   t* = 1 and 2, each sensor's onset (the first p* >= 0.1) and plateau (mean p* over t* in
   [4, 6]). Goals (the free-surface issue's): the front's t* within 0.02, P1's onset within
   0.03 t*, its plateau within 5 % of theirs.
2. At H/40: from their settings, one change at a time to dam_break_lobovsky's (the kernel is
   the same, Wendland C2 at h = 2 dx; so are the walls, Adami's type II): alpha 0.01 -> 0.02,
   c0 = 20 sqrt(gH) -> 10 sqrt(2 g H), the density diffusion's Molteni-Colagrossi form ->
   Fourtakas's (the hydrostatic part taken out), the contour line of type I particles on
   (dam_break_lobovsky has it off: this row is why), the wall backstop on (it has that), the
   EOS exponent 1 -> 7, the integrator leap-frog -> predictor-corrector (theirs, a
   5-stage Runge-Kutta, is in neither), the probe read from the fluid -> from the nearest
   wall particle; then all of ours at once (dam_break_lobovsky's numerics). The table prints
   what each moves: the front's t* at Z = 2.5, P1's onset, P1's plateau.

Writes DIR/second_code.json with every figure; exit status 1 if a goal of step 1 fails.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

VALIDATIONS = [("second_code", [])]
"""The runs `make validate` makes of this script (scripts/validate.py): a folder and its
arguments."""

GOALS = {"front": 0.02, "onset": 0.03, "plateau": 0.05}
"""The free-surface issue's bars against the second code at the same H/dx."""

CHANGES: tuple[tuple[str, dict[str, Any]], ...] = (
    ("theirs (the case file)", {}),
    ("alpha 0.01 -> 0.02", {"av_alpha": 0.02}),
    ("c0 20 sqrt(gH) -> 10 sqrt(2gH)", {"sound_speed_factor": 10.0}),
    ("diffusion Molteni-Colagrossi -> Fourtakas", {"diffusion_form": "fourtakas"}),
    ("contour line on (the Lennard-Jones line)", {"contour": True}),
    ("wall backstop on (reflect what crosses)", {"wall_backstop": True}),
    ("EOS exponent 1 -> 7", {"gamma": 7.0}),
    ("integrator -> predictor-corrector", {"integrator": "predictor_corrector"}),
    ("probes from the wall particles", {"probes": "wall"}),
    ("all of dam_break_lobovsky's", {"av_alpha": 0.02, "sound_speed_factor": 10.0,
                                      "diffusion_form": "fourtakas", "wall_backstop": True,
                                      "gamma": 7.0}),
)
"""One setting at a time from TrixiParticles' to dam_break_lobovsky's (at H/40)."""


def case_with(overrides: dict[str, Any], dx: float | None = None) -> Any:
    """The second code's case with some settings changed (``probes = "wall"``: every probe
    read from the nearest wall particle)."""
    import pysph_edu
    from pysph_edu.case import Probe

    values = {k: v for k, v in overrides.items() if k != "probes"}
    if dx is not None:
        values["dx"] = dx
    case = pysph_edu.load_case("dam_break_second_code", values)
    if overrides.get("probes") == "wall":
        data = case.as_dict()
        data["probes"] = [{"name": q.name, "x": q.x, "y": q.y, "from": "wall"}
                          for q in case.probes]
        from pysph_edu.case import build_case

        case = build_case(data, case.source, case.problem)
        assert all(isinstance(q, Probe) and q.source == "wall" for q in case.probes)
    return case


def figures(summary: dict[str, Any]) -> dict[str, float]:
    """The compared figures of one run (and the second code's, where it has them)."""
    second = summary.get("second_code", {})
    probes = summary.get("probes", {})
    out = {"front": summary.get("front_time_at_2_5_W", math.nan),
           "front_Z_1": summary.get("front_Z_at_t_star_1", math.nan),
           "front_Z_2": summary.get("front_Z_at_t_star_2", math.nan),
           "front_theirs": second.get("front_time_at_2_5_W_second_code", math.nan),
           "front_Z_1_theirs": second.get("front_Z_at_t_star_1_second_code", math.nan),
           "front_Z_2_theirs": second.get("front_Z_at_t_star_2_second_code", math.nan)}
    for name in ("P1", "P2", "P3", "P4"):
        mine, theirs = probes.get(name, {}), second.get(name, {})
        out[f"{name}_onset"] = mine.get("impact_time", math.nan)
        out[f"{name}_plateau"] = mine.get("plateau", math.nan)
        out[f"{name}_onset_theirs"] = theirs.get("onset_second_code", math.nan)
        out[f"{name}_plateau_theirs"] = theirs.get("plateau_second_code", math.nan)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="out/second_code")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--quick", action="store_true", help="H/40 only, no H/80")
    args = parser.parse_args(argv)
    from pysph_edu.sweep import run_cases

    jobs = [("H40", case_with({}))]
    if not args.quick:
        jobs.insert(0, ("H80", case_with({}, dx=0.6 / 80)))
    jobs += [(f"change{k}", case_with(changes)) for k, (_, changes) in enumerate(CHANGES)
             if k > 0]
    print(f"== two codes on one tank: {len(jobs)} runs of dam_break_second_code on "
          f"{args.workers} processes", flush=True)
    rows = run_cases(jobs, args.out, args.workers)
    failed = [label for label, row in rows.items() if row.get("status") != "ok"]
    if failed:
        for label in failed:
            print(f"  {label}: {rows[label].get('status')}: {rows[label].get('message')}")
        return 1
    got = {label: figures(row) for label, row in rows.items()}
    bad = 0

    def check(name: str, ok: bool, detail: str) -> None:
        nonlocal bad
        bad += not ok
        print(f"  [{'PASS' if ok else 'FAIL'}] {name}: {detail}")

    print("\n1. at TrixiParticles' settings, against their run at the same H/dx (t*, p*)")
    print(f"  {'H/dx':>5} {'':>10} {'t* Z=2.5':>9} {'Z(1)':>7} {'Z(2)':>7} "
          + " ".join(f"{n + ' onset':>9} {n + ' plat':>8}" for n in ("P1", "P2", "P3", "P4")))
    for label in [lab for lab in ("H40", "H80") if lab in got]:
        g = got[label]
        for who, suffix in (("pysph-edu", ""), ("Trixi", "_theirs")):
            print(f"  {label[1:]:>5} {who:>10} {g['front' + suffix]:9.4f} "
                  f"{g['front_Z_1' + suffix]:7.4f} {g['front_Z_2' + suffix]:7.4f} "
                  + " ".join(f"{g[f'{n}_onset{suffix}']:9.4f} {g[f'{n}_plateau{suffix}']:8.4f}"
                             for n in ("P1", "P2", "P3", "P4")))
        d_front = g["front"] - g["front_theirs"]
        d_onset = g["P1_onset"] - g["P1_onset_theirs"]
        d_plateau = g["P1_plateau"] / g["P1_plateau_theirs"] - 1.0
        check(f"H/{label[1:]}: the front's t* at Z = 2.5 within {GOALS['front']} of theirs",
              abs(d_front) <= GOALS["front"], f"{d_front:+.4f}")
        check(f"H/{label[1:]}: P1's onset within {GOALS['onset']} t* of theirs",
              abs(d_onset) <= GOALS["onset"], f"{d_onset:+.4f}")
        check(f"H/{label[1:]}: P1's plateau within {100 * GOALS['plateau']:.0f} % of theirs",
              abs(d_plateau) <= GOALS["plateau"], f"{100 * d_plateau:+.2f} %")
    print("\n2. one setting at a time from theirs to dam_break_lobovsky's, at H/40 (each row's "
          "change from theirs; Trixi's run: front "
          f"{got['H40']['front_theirs']:.4f}, P1 onset {got['H40']['P1_onset_theirs']:.4f}, "
          f"plateau {got['H40']['P1_plateau_theirs']:.4f})")
    print(f"  {'change':<44} {'t* Z=2.5':>9} {'moves':>8} {'P1 onset':>9} {'moves':>8} "
          f"{'P1 plat':>8} {'moves':>8}")
    base = got["H40"]
    table = []
    for k, (name, _) in enumerate(CHANGES):
        g = base if k == 0 else got[f"change{k}"]
        row = {"change": name, "front": g["front"], "onset": g["P1_onset"],
               "plateau": g["P1_plateau"]}
        table.append(row)
        print(f"  {name:<44} {g['front']:9.4f} {g['front'] - base['front']:+8.4f} "
              f"{g['P1_onset']:9.4f} {g['P1_onset'] - base['P1_onset']:+8.4f} "
              f"{g['P1_plateau']:8.4f} {100 * (g['P1_plateau'] / base['P1_plateau'] - 1):+7.2f}%")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "second_code.json").write_text(json.dumps({"runs": got, "changes": table,
                                                      "goals": GOALS}, indent=1) + "\n")
    print(f"\nfigures: {out / 'second_code.json'}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
