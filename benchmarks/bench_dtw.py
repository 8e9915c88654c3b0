"""Time ``parametric_hmm.evaluation.dtw`` against dtaidistance's C implementation.

Cases: the paper's synthesis error (two 100-frame movements of 7 markers,
21-D) and a LASA-sized pair (1000 samples, 2-D). For each, the median of
repeated calls for our active backend, our NumPy fallback, and dtaidistance
(``dtw_ndim.warping_path(..., use_c=True)``: cost and path, as ours), with
the ratio of our time to the peer's. Run by hand:

    .venv/bin/python benchmarks/bench_dtw.py
"""

from __future__ import annotations

import math
import timeit

import numpy as np

from parametric_hmm._core.jit import BACKEND
from parametric_hmm.evaluation import warping

CASES = {"paper 100x100x21": (100, 100, 21), "LASA 1000x1000x2": (1000, 1000, 2)}


def _median_seconds(function, repeat=15):
    function()  # warm-up: compilation, caches
    number = max(1, int(0.05 / max(timeit.timeit(function, number=1), 1e-6)))
    return float(np.median(timeit.repeat(function, number=number, repeat=repeat)) / number)


def _numpy_fallback(a, b):
    accumulate, backtrack = warping.IMPLEMENTATIONS["numpy"]
    acc = accumulate(a, b, max(len(a), len(b)))
    return math.sqrt(acc[-1, -1]), backtrack(acc)


def main():
    from dtaidistance import dtw_ndim

    rng = np.random.default_rng(0)
    print(f"backend: {BACKEND}")
    print(f"{'case':<20}{'ours':>12}{'numpy':>12}{'dtaidist.':>12}{'ours/peer':>11}")
    for name, (n, m, n_dims) in CASES.items():
        a = np.cumsum(rng.normal(size=(n, n_dims)), axis=0)
        b = np.cumsum(rng.normal(size=(m, n_dims)), axis=0)
        ours = warping.dtw(a, b)
        peer_path, peer_cost = dtw_ndim.warping_path(a, b, include_distance=True, use_c=True)
        if not (
            math.isclose(ours.cost, peer_cost, rel_tol=1e-9)
            and np.array_equal(ours.path, np.array(peer_path))
        ):
            raise RuntimeError(f"{name}: our DTW and dtaidistance disagree")
        t_ours = _median_seconds(lambda a=a, b=b: warping.dtw(a, b))
        t_numpy = _median_seconds(lambda a=a, b=b: _numpy_fallback(a, b), repeat=5)
        t_peer = _median_seconds(
            lambda a=a, b=b: dtw_ndim.warping_path(a, b, include_distance=True, use_c=True)
        )
        print(
            f"{name:<20}{t_ours * 1e3:>10.3f}ms{t_numpy * 1e3:>10.3f}ms"
            f"{t_peer * 1e3:>10.3f}ms{t_ours / t_peer:>11.2f}"
        )


if __name__ == "__main__":
    main()
