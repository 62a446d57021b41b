"""scripts/front_study.py: its variants are the settings it says, and the case accepts them."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pytest

from pysph_edu import load_case

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
import front_study  # noqa: E402  (a script, not part of the package)


@pytest.mark.parametrize("variant", sorted(front_study.VARIANTS))
def test_each_variant_loads_with_the_settings_it_names(variant: str) -> None:
    case = load_case("dam_break", front_study.VARIANTS[variant])
    base = load_case("dam_break")
    if variant == "case":
        assert case == base
        return
    # the other choice: the laminar viscosity with no-slip walls and no alpha
    assert case.numerics.wall == "no_slip"
    assert case.numerics.av_alpha == 0.0
    assert case.routines.morris_viscosity
    assert case.physics.viscosity == {"water, no slip": 1.0e-6,
                                      "nu = 1e-3, no slip": 1.0e-3}[variant]


def test_every_run_has_its_own_folder() -> None:
    labels = [front_study.label(v, n) for n in front_study.RESOLUTIONS
              for v in front_study.VARIANTS]
    assert len(set(labels)) == len(labels)


def test_resolutions_are_three_increasing_counts() -> None:
    assert front_study.resolutions("8,16,32") == (8, 16, 32)
    for bad in ("32,64", "64,32,128", "0,16,32", "a,b,c", "8,16,32,64"):
        with pytest.raises(argparse.ArgumentTypeError):
            front_study.resolutions(bad)
