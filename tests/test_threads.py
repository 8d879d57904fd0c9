"""The filter sets the process's BLAS pools to ``FilterConfig.blas_threads`` when it is built."""

from __future__ import annotations

import pytest
from threadpoolctl import threadpool_info, threadpool_limits

from safety_filter import FilterConfig, SafetyFilter


def blas_threads() -> list[int]:
    """The thread count of every BLAS library loaded in this process."""
    return [info["num_threads"] for info in threadpool_info() if info["user_api"] == "blas"]


@pytest.fixture
def two_blas_threads():
    """Every BLAS pool at two threads for the test (restored after it)."""
    with threadpool_limits(limits=2, user_api="blas"):
        if not blas_threads() or set(blas_threads()) != {2}:
            pytest.skip("no BLAS pool threadpoolctl can set to two threads here")
        yield


def test_building_a_filter_sets_every_blas_pool_to_one_thread(two_blas_threads):
    SafetyFilter(FilterConfig(native="off"))
    assert set(blas_threads()) == {1}


def test_blas_threads_zero_leaves_the_pools_alone(two_blas_threads):
    SafetyFilter(FilterConfig(native="off", blas_threads=0))
    assert set(blas_threads()) == {2}


def test_another_count_is_set_as_given(two_blas_threads):
    with threadpool_limits(limits=1, user_api="blas"):
        SafetyFilter(FilterConfig(native="off", blas_threads=2))
        assert set(blas_threads()) == {2}
