"""The fluid's loop keeps its pair list from one call of ``sph_loops::fluid_time_steps`` to
the next (a Verlet list in the caller's arrays, ``fluid.run.KeptPairs``): the skin decides
when it is searched again, not how many steps a call takes."""

from __future__ import annotations

import numpy as np
import pytest

from pysph_edu import load_case
from pysph_edu._fortran import core
from pysph_edu.fluid import TankRun, packed

SMALL = {"dx": 0.146 / 8, "t_end": 1.0, "output": False}


def _stepped(steps_per_call: int, steps: int, **settings: object) -> TankRun:
    run = TankRun(load_case("dam_break", {**SMALL, **settings}))
    run.record_every, run.check_every = steps_per_call, 0
    run.start()
    while run.step < steps:
        run.advance(run.clock)
    return run


@pytest.mark.parametrize("settings", [{}, {"boundary": "type1", "contour": True},
                                      {"integrator": "predictor_corrector"}])
def test_the_steps_do_not_depend_on_how_many_a_call_takes(settings: dict) -> None:
    """One step per call and ten per call: the same searches at the same steps, and the
    same state to the last bit (before, every call searched anew)."""
    one, ten = _stepped(1, 60, **settings), _stepped(10, 60, **settings)
    assert one.step == ten.step == 60
    assert one.tally["searches"] == ten.tally["searches"]
    assert 1 <= ten.tally["searches"] < 60 / 4  # kept over several calls of ten steps
    for name in ("x", "v", "rho", "p"):
        assert np.array_equal(getattr(one.tank, name), getattr(ten.tank, name)), name


def test_a_list_that_outgrows_the_arrays_is_searched_again_and_grown() -> None:
    run = TankRun(load_case("dam_break", SMALL))
    run.start()
    run.pairs.i = run.pairs.i[:10].copy()  # far too small for the list
    run.pairs.j = run.pairs.j[:10].copy()
    run.advance(run.clock)
    assert run.pairs.counts[0] == 0 and run.pairs.counts[5] > 10   # not kept; its size
    assert run.pairs.i.size >= run.pairs.counts[5]                   # grown for the next
    run.advance(run.clock)
    assert run.pairs.counts[0] == 1 and run.pairs.counts[1] > 10


def test_a_list_with_counts_beyond_its_arrays_is_refused() -> None:
    run = TankRun(load_case("dam_break", SMALL))
    run.start()
    run.advance(run.clock)
    tank = run.tank
    normals, offsets = tank.planes
    settings, constants = packed(run.case, run.cst, tank, {"n_steps": 1},
                                 {"t_end": 1.0, "t_output": 1.0, "courant": 0.2})
    counts = run.pairs.counts.copy()
    counts[1] = run.pairs.i.size + 1   # more SPH pairs than the arrays hold
    x = tank.x.copy()
    status = core.fluid_time_steps(
        n_fluid=tank.n_fluid, settings=settings, constants=constants,
        planes=np.asfortranarray(np.vstack([normals, offsets[None, :]])), x=x.T,
        v=tank.v.copy().T, m=tank.m.copy(), rho=tank.rho.copy(), p=tank.p.copy(),
        dvdt=run.dvdt.copy().T, drhodt=run.drhodt.copy(), stepper=run.integrator.stepper.copy(),
        tally=run.tally.array.copy(), list_i=run.pairs.i, list_j=run.pairs.j,
        x_listed=run.pairs.x_listed, list_counts=counts)
    assert status != 0
    assert np.array_equal(x, tank.x)  # nothing stepped


def test_the_summary_says_how_often_the_list_was_searched(tmp_path) -> None:
    import pysph_edu

    summary = pysph_edu.run(load_case("dam_break", {**SMALL, "t_end": 0.05}),
                            out_dir=tmp_path).summary
    assert 0.0 < summary["searches_per_step"] < 0.5
