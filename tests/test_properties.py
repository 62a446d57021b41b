"""Property-based tests (hypothesis): the search on awkward clouds, the loader on random TOML."""

from __future__ import annotations

import string
import tomllib

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pysph_edu import CaseError, find_pairs, load_case
from pysph_edu.kernels import KERNEL_IDS, pair_kernels


def brute(x: np.ndarray, r_cut: float) -> set[tuple[int, int]]:
    d2 = ((x[:, None, :] - x[None, :, :]) ** 2).sum(-1)
    i, j = np.nonzero(np.triu(d2 < r_cut**2, k=1))
    return set(zip(i.tolist(), j.tolist(), strict=True))


# clouds on a coarse grid of values, so that duplicates, coincident particles, points on
# cell borders and pairs exactly at the support radius are common
coordinate = st.integers(min_value=0, max_value=12).map(lambda k: 0.25 * k)
clouds = st.lists(st.tuples(coordinate, coordinate), min_size=2, max_size=60)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(points=clouds, r_cut=st.sampled_from([0.25, 0.5, 0.75, 1.0, 0.3]))
def test_direct_and_grid_agree_with_brute_force(points, r_cut) -> None:
    x = np.array(points, dtype=np.float64)
    expected = brute(x, r_cut)
    for method in ("direct", "grid"):
        i, j = find_pairs(x, r_cut, method, capacity=1)
        got = set(zip(i.tolist(), j.tolist(), strict=True))
        assert got == expected and len(got) == i.size


@settings(max_examples=60, deadline=None)
@given(points=clouds, name=st.sampled_from(list(KERNEL_IDS)))
def test_coincident_particles_give_no_nan(points, name) -> None:
    x = np.ascontiguousarray(np.array(points, dtype=np.float64))
    i, j = find_pairs(x, 0.6, "grid")
    w, f = pair_kernels(KERNEL_IDS[name], x.T, 0.3, (i + 1).astype(np.int32),
                        (j + 1).astype(np.int32))
    assert w.size == i.size
    assert np.isfinite(w).all() and np.isfinite(f).all()


toml_value = st.one_of(st.integers(-10**6, 10**6), st.floats(allow_nan=False, width=32),
                       st.booleans(), st.text(string.ascii_letters, max_size=8),
                       st.lists(st.integers(0, 5), max_size=3))
keys = st.sampled_from(["dt", "kernel", "particles_per_side", "boundary", "cspm", "t_end",
                        "support_radius", "diffusivity", "every", "nonsense", "series_terms",
                        "steady_tolerance", "pressure", "output"])


@settings(max_examples=200, deadline=None)
@given(overrides=st.dictionaries(keys, toml_value, max_size=4))
def test_loader_on_random_overrides_gives_a_case_or_a_case_error(overrides) -> None:
    try:
        case = load_case("heat_plate", overrides)
    except CaseError as err:
        assert str(err)
    else:
        assert case.geometry.particles_per_side >= 4


@settings(max_examples=150, deadline=None)
@given(text=st.text(alphabet=string.printable, max_size=200))
def test_loader_on_malformed_files(tmp_path_factory, text) -> None:
    path = tmp_path_factory.mktemp("toml") / "case.toml"
    path.write_text(text)
    try:
        tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        pass
    try:
        load_case(path)
    except CaseError as err:
        assert str(path) in str(err)
