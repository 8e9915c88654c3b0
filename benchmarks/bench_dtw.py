"""Time ``parametric_hmm.evaluation.dtw`` against dtaidistance's C implementation.

Cases: the paper's synthesis error (two 100-frame movements of 7 markers,
21-D) and a LASA-sized pair (1000 samples, 2-D). For each, the median of
repeated calls for our active backend, our NumPy fallback, and dtaidistance
(``dtw_ndim.warping_path(..., use_c=True)``: cost and path, as ours), with
the ratio of our time to the peer's. Target: comparable to the C peer, that is
at most twice its time on each case. Run by hand (``--out FILE`` also writes the
figures as JSON for the manual):

    .venv/bin/python benchmarks/bench_dtw.py [--out FILE]
"""

from __future__ import annotations

import argparse
import math
import timeit
from pathlib import Path

import numpy as np

from _results import write_results
from parametric_hmm._core.jit import BACKEND
from parametric_hmm.evaluation import warping

CASES = {"paper 100x100x21": (100, 100, 21), "LASA 1000x1000x2": (1000, 1000, 2)}
REPEATS = {"ours": 15, "numpy": 5, "peer": 15}
TARGET_RATIO = 2.0  # our time / dtaidistance's, at most


def _median_seconds(function, repeat):
    function()  # warm-up: compilation, caches
    number = max(1, int(0.05 / max(timeit.timeit(function, number=1), 1e-6)))
    return float(np.median(timeit.repeat(function, number=number, repeat=repeat)) / number)


def _numpy_fallback(a, b):
    accumulate, backtrack = warping.IMPLEMENTATIONS["numpy"]
    acc = accumulate(a, b, max(len(a), len(b)))
    return math.sqrt(acc[-1, -1]), backtrack(acc)


def main(argv=None):
    from dtaidistance import dtw_ndim

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="also write the figures to this JSON file")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    cases = {}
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
        t_ours = _median_seconds(lambda a=a, b=b: warping.dtw(a, b), REPEATS["ours"])
        t_numpy = _median_seconds(lambda a=a, b=b: _numpy_fallback(a, b), REPEATS["numpy"])
        t_peer = _median_seconds(
            lambda a=a, b=b: dtw_ndim.warping_path(a, b, include_distance=True, use_c=True),
            REPEATS["peer"],
        )
        print(
            f"{name:<20}{t_ours * 1e3:>10.3f}ms{t_numpy * 1e3:>10.3f}ms"
            f"{t_peer * 1e3:>10.3f}ms{t_ours / t_peer:>11.2f}"
        )
        cases[name] = {
            "shape": [n, m, n_dims],
            "ours_ms": t_ours * 1e3,
            "numpy_ms": t_numpy * 1e3,
            "peer_ms": t_peer * 1e3,
            "ours_over_peer": t_ours / t_peer,
            "met": t_ours / t_peer <= TARGET_RATIO,
        }
    if args.out:
        figures = {
            "benchmark": "bench_dtw",
            "peer": "dtaidistance dtw_ndim.warping_path (C)",
            "settings": {"backend": BACKEND, "repeats": REPEATS},
            "target_ours_over_peer": TARGET_RATIO,
            "cases": cases,
        }
        write_results(args.out, figures, quick=False, packages=("numba", "dtaidistance"))


if __name__ == "__main__":
    main()
