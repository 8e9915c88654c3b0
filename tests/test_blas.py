"""serial_blas: one BLAS thread inside, nested calls included; the pool restored after."""

import pytest
from threadpoolctl import threadpool_info, threadpool_limits

from parametric_hmm._core.blas import serial_blas


def blas_threads():
    return [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]


def test_nested_serial_calls_run_on_one_thread_and_the_pool_is_restored():
    seen = []

    @serial_blas
    def inner():
        seen.append(blas_threads())

    @serial_blas
    def outer():
        seen.append(blas_threads())
        inner()
        seen.append(blas_threads())

    @serial_blas
    def failing():
        raise RuntimeError("boom")

    with threadpool_limits(limits=2, user_api="blas"):
        before = blas_threads()
        outer()
        assert blas_threads() == before
        with pytest.raises(RuntimeError, match="boom"):
            failing()
        assert blas_threads() == before
        inner()  # not nested any more after the failure: limits again
    assert seen and all(threads == [1] * len(before) for threads in seen)
