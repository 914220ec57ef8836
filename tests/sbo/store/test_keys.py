"""The key scheme of a run (:mod:`sbo.store.keys`): formats, kinds, sources, iterations."""

import pytest

from sbo.store import keys
from sbo.store.keys import (
    NOMINAL,
    SOURCES,
    baseline_key,
    initial_key,
    is_initial_data,
    is_loop_key,
    iteration_key,
    iteration_of,
    kind_of,
    source_of,
)


def test_formats_are_zero_padded_so_key_order_is_numeric_order():
    assert (NOMINAL, initial_key(17), iteration_key(5)) == (
        "nominal",
        "initial/000017",
        "iter/000005",
    )
    assert baseline_key("cmaes", 3) == "baseline/cmaes/000003"
    assert sorted(iteration_key(i) for i in (10, 2, 1)) == [iteration_key(i) for i in (1, 2, 10)]


@pytest.mark.parametrize(
    ("key", "kind", "source", "iteration", "loop", "initial"),
    [
        (NOMINAL, "nominal", "baseline", -1, True, True),
        (initial_key(3), "initial", "initial", -1, True, True),
        (iteration_key(7), "iteration", "surrogate", 7, True, False),
        (baseline_key("sobol", 2), "baseline", "baseline", None, False, False),
        ("other/1", None, None, None, False, False),
    ],
)
def test_classification(key, kind, source, iteration, loop, initial):
    assert kind_of(key) == kind and source_of(key) == source
    assert is_loop_key(key) is loop and is_initial_data(key) is initial
    assert source is None or source in SOURCES
    if iteration is None:
        with pytest.raises(ValueError, match="not a key of the loop"):
            iteration_of(key)
    else:
        assert iteration_of(key) == iteration


def test_meta_keys():
    assert keys.proposal_meta_key(4) == "proposal/iter/000004"
    assert keys.hyper_meta_key(2) == "hyper/000002" and keys.LATEST_HYPER == "hyper/latest"
