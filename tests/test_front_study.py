"""scripts/front_study.py: its variants are the settings it says, and the case accepts them."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from pysph_edu.case import load_case

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
front_study = pytest.importorskip("front_study")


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


def test_three_resolutions_coarse_to_fine_and_every_run_in_its_own_folder() -> None:
    labels = [front_study.label(v, n) for n in front_study.RESOLUTIONS
              for v in front_study.VARIANTS]
    assert len(set(labels)) == len(labels)
    assert len(front_study.RESOLUTIONS) == 3
    assert list(front_study.RESOLUTIONS) == sorted(set(front_study.RESOLUTIONS))
